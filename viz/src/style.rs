//! Colours and line patterns: the one place where tones become pixels.

use acoss_analyses::plot::{Dash, Tone};

/// An sRGB colour with alpha.
pub type Rgba = [u8; 4];

/// Result curves: σ₁ blue, σ₂ orange, σ₃ green, then more (matplotlib's tab10 order).
const PALETTE: [[u8; 3]; 8] = [
    [31, 119, 180],
    [230, 110, 20],
    [44, 160, 44],
    [148, 103, 189],
    [214, 39, 40],
    [140, 86, 75],
    [23, 190, 207],
    [188, 189, 34],
];

/// Reference lines: dark and distinct from the curve palette.
const REFERENCE: [[u8; 3]; 4] = [[20, 20, 20], [200, 0, 120], [90, 90, 90], [0, 120, 120]];

/// Text and frame ink on the white background.
pub const INK: Rgba = [30, 30, 30, 255];
/// Major grid lines.
pub const GRID_MAJOR: Rgba = [195, 195, 195, 255];
/// Minor grid lines.
pub const GRID_MINOR: Rgba = [230, 230, 230, 255];
/// Text of labels drawn by the viewer (on its own dark label box).
pub const LABEL_TEXT: Rgba = [250, 250, 250, 255];
/// Plot background.
pub const PAPER: [u8; 3] = [255, 255, 255];

fn opaque(c: [u8; 3]) -> Rgba {
    [c[0], c[1], c[2], 255]
}

/// The colour of a tone.
pub fn color(t: Tone) -> Rgba {
    match t {
        Tone::Series(k) => opaque(PALETTE[k % PALETTE.len()]),
        Tone::Reference(k) => opaque(REFERENCE[k % REFERENCE.len()]),
        Tone::Muted => [165, 165, 165, 255],
        Tone::Ink => [0, 0, 0, 255],
        Tone::Alert => [214, 39, 40, 255],
    }
}

/// Line width in frame units (UI points) of a tone.
pub fn width(t: Tone) -> f32 {
    match t {
        Tone::Series(_) => 1.6,
        Tone::Reference(_) => 1.6,
        Tone::Muted => 1.0,
        Tone::Ink | Tone::Alert => 1.6,
    }
}

/// On/off lengths of a pattern in frame units (`None`: solid).
pub fn dash_lengths(d: Dash) -> Option<(f32, f32)> {
    match d {
        Dash::Solid => None,
        Dash::Dashed => Some((12.0, 7.0)),
        Dash::Dotted => Some((2.5, 4.5)),
        Dash::DashDot => Some((20.0, 6.0)),
    }
}

/// The fill of shaded bands: opaque and pale (the viewer does not blend images with the
/// view's background colour), drawn under the grid and the curves.
pub fn band_fill() -> Rgba {
    [250, 218, 218, 255]
}

/// Viridis, the colour map of heat maps (matplotlib's, 9 stops).
pub fn viridis(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 9] = [
        [68.0, 1.0, 84.0],
        [71.0, 44.0, 122.0],
        [59.0, 81.0, 139.0],
        [44.0, 113.0, 142.0],
        [33.0, 144.0, 141.0],
        [39.0, 173.0, 129.0],
        [92.0, 200.0, 99.0],
        [170.0, 220.0, 50.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 1.0 };
    let s = t * (STOPS.len() - 1) as f64;
    let k = (s.floor() as usize).min(STOPS.len() - 2);
    let f = s - k as f64;
    std::array::from_fn(|i| (STOPS[k][i] + f * (STOPS[k + 1][i] - STOPS[k][i])).round() as u8)
}

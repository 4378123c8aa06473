//! Text sizes and number formatting shared by the two renderers.
//!
//! Both renderers draw labels at the same size in *frame units* (one frame unit is one UI
//! point of the viewer at the reference window, one pixel of the PNG before scaling): the
//! viewer's labels are Inter Medium at 12 px in a box padded by about 4 px (measured on
//! `rrd-look` screenshots of Rerun 0.36.3), the PNG draws DejaVu Sans at 11.5 px, about as
//! wide. The label placer ([`crate::place`]) reserves [`label_box`] for every label.

/// Advance widths of ASCII 32..=126 in Inter Medium, per mille of the em (from the font's
/// `hmtx` table).
const INTER_ASCII: [u16; 95] = [
    265, 294, 400, 637, 643, 828, 651, 217, 378, 378, 522, 666, 288, 463, 283, 368, 646, 473, 613, 644, 654, 620, 636,
    579, 631, 636, 283, 288, 666, 666, 666, 526, 968, 700, 654, 735, 722, 603, 586, 749, 742, 270, 552, 664, 564, 898,
    747, 768, 639, 768, 645, 643, 651, 738, 700, 978, 666, 685, 639, 378, 368, 378, 475, 460, 497, 569, 626, 568, 626,
    587, 369, 617, 602, 249, 249, 556, 249, 884, 597, 602, 617, 617, 384, 536, 372, 594, 566, 825, 551, 566, 551, 378,
    342, 378, 666,
];

/// Font size of labels in frame units.
pub const LABEL_PX: f32 = 12.0;
/// Height of a label box in frame units.
pub const LABEL_H: f32 = 20.0;
/// Horizontal padding of a label box (both sides together).
const LABEL_PAD: f32 = 9.0;

/// Width of `s` in frame units at [`LABEL_PX`].
pub fn text_width(s: &str) -> f32 {
    let mut per_mille = 0u32;
    for c in s.chars() {
        let u = c as u32;
        per_mille += if (32..=126).contains(&u) {
            INTER_ASCII[(u - 32) as usize] as u32
        } else if ('\u{2080}'..='\u{209F}').contains(&c) || ('\u{2070}'..='\u{207F}').contains(&c) {
            // Sub- and superscripts are narrow.
            420
        } else {
            640
        };
    }
    per_mille as f32 * LABEL_PX / 1000.0
}

/// Size `(width, height)` of the box a label occupies, in frame units.
pub fn label_box(s: &str) -> (f32, f32) {
    let lines: Vec<&str> = s.lines().collect();
    let w = lines.iter().map(|l| text_width(l)).fold(0.0, f32::max);
    (w + LABEL_PAD, LABEL_H * lines.len().max(1) as f32)
}

pub use acoss_analyses::fmt::short;

/// A linear tick label with as many decimals as the step needs (`1.4`, not
/// `1.4000000000000001`), `−` for minus, no `−0`.
pub fn tick_linear(v: f64, step: f64) -> String {
    let decimals = if step > 0.0 && step < 1.0 {
        let d = (-step.log10()).ceil().max(0.0) as usize;
        // 0.25 needs two decimals, 0.2 one.
        if ((step * 10f64.powi(d as i32)).round() - step * 10f64.powi(d as i32)).abs() > 1e-9 {
            d + 1
        } else {
            d
        }
    } else {
        0
    };
    if step >= 1e5 || (step > 0.0 && step < 1e-4) {
        return short(v, 3);
    }
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" || s.chars().all(|c| c == '0' || c == '.' || c == '-') {
        "0".into()
    } else {
        s.replacen('-', "−", 1)
    }
}

/// A tick label of a log axis at `10^e`: `0.01`, `0.1`, `1`, `10`, `100`, `1000`, `1e4` …
pub fn tick_decade(e: i32) -> String {
    match e {
        -2..=3 => {
            let v = 10f64.powi(e);
            let s = format!("{v:.2}");
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        }
        _ => format!("1e{e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels() {
        assert_eq!(tick_linear(1.4000000000000001, 0.2), "1.4");
        assert_eq!(tick_linear(-120.0, 20.0), "−120");
        assert_eq!(tick_linear(0.25, 0.25), "0.25");
        assert_eq!(tick_linear(-1e-12, 0.5), "0");
        assert_eq!(tick_decade(-1), "0.1");
        assert_eq!(tick_decade(3), "1000");
        assert_eq!(tick_decade(4), "1e4");
    }

    #[test]
    fn widths_match_the_viewer() {
        // Measured in an rrd-look screenshot: this legend label's box is 236 points wide.
        let (w, h) = label_box("sqrt(R/U), Test Signal 1 (position meas.)");
        assert!((w - 236.0).abs() < 8.0, "{w}");
        assert_eq!(h, LABEL_H);
    }
}

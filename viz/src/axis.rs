//! Axis ranges and ticks: "nice" steps, dB ranges, decade ticks.

/// A "nice" step: 1, 2 or 5 times a power of ten, not below `x` (`x` > 0).
pub fn nice_step(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let e = 10f64.powf(x.log10().floor());
    let m = x / e;
    let k = if m <= 1.0 + 1e-9 {
        1.0
    } else if m <= 2.0 + 1e-9 {
        2.0
    } else if m <= 5.0 + 1e-9 {
        5.0
    } else {
        10.0
    };
    k * e
}

/// Multiples of `step` inside `range` (inclusive, with a little slack for rounding).
pub fn linear_ticks(range: (f64, f64), step: f64) -> Vec<f64> {
    if !(step > 0.0 && step.is_finite() && range.0.is_finite() && range.1.is_finite()) {
        return vec![];
    }
    let first = (range.0 / step - 1e-9).ceil() as i64;
    let last = (range.1 / step + 1e-9).floor() as i64;
    if last < first || last - first > 200 {
        return vec![];
    }
    (first..=last).map(|k| k as f64 * step).collect()
}

/// The finite extent of values, or `None`.
pub fn extent<'a>(values: impl IntoIterator<Item = &'a f64>) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for &v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// A range for a dB axis in 20-dB steps: from 10 dB above the top of the data down to the
/// lowest value, at most 200 dB of span (deeper notches are clipped).
pub fn db_range(lo: f64, hi: f64) -> (f64, f64) {
    let top = ((hi + 10.0) / 20.0).ceil() * 20.0;
    let bottom = ((lo - 5.0) / 20.0).floor() * 20.0;
    (bottom.max(top - 200.0), top)
}

/// A padded range in multiples of a nice step (about `n` steps), never empty.
pub fn nice_range(lo: f64, hi: f64, n: usize) -> (f64, f64, f64) {
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - d, hi + d)
    };
    let step = nice_step((hi - lo) / n.max(1) as f64);
    let a = (lo / step).floor() * step;
    let b = (hi / step).ceil() * step;
    (a, if b > a { b } else { a + step }, step)
}

/// Decade exponents covering `[lo, hi]` of a log axis (values, not exponents), and the
/// minor lines 2..9 × 10^e inside.
pub fn decades(lo: f64, hi: f64) -> (Vec<i32>, Vec<f64>) {
    if !(lo > 0.0 && hi > lo && lo.is_finite() && hi.is_finite()) {
        return (vec![], vec![]);
    }
    let a = lo.log10().floor() as i32;
    let b = hi.log10().ceil() as i32;
    if b - a > 60 {
        return (vec![], vec![]);
    }
    let mut major = Vec::new();
    let mut minor = Vec::new();
    for e in a..=b {
        let d = 10f64.powi(e);
        if d >= lo * (1.0 - 1e-9) && d <= hi * (1.0 + 1e-9) {
            major.push(e);
        }
        for k in 2..10 {
            let v = k as f64 * d;
            if v > lo && v < hi {
                minor.push(v);
            }
        }
    }
    (major, minor)
}

/// A tick step for a linear axis of `len` frame units so that labels `label_w` wide do not
/// touch: the smallest nice step giving at least `label_w + 12` units between ticks.
pub fn step_for(range: (f64, f64), len: f32, label_w: f32, wish: Option<f64>) -> f64 {
    let span = range.1 - range.0;
    if !(span > 0.0 && span.is_finite()) {
        return 1.0;
    }
    let min_gap = (label_w + 12.0).max(24.0) as f64;
    let mut step = wish.unwrap_or_else(|| nice_step(span / 6.0));
    for _ in 0..40 {
        if step / span * len as f64 >= min_gap {
            break;
        }
        step = nice_step(step * 1.01);
    }
    step
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_and_ticks() {
        assert_eq!(nice_step(0.3), 0.5);
        assert_eq!(nice_step(20.0), 20.0);
        assert_eq!(nice_step(21.0), 50.0);
        assert_eq!(linear_ticks((-1.0, 1.0), 0.5), vec![-1.0, -0.5, 0.0, 0.5, 1.0]);
        let (major, minor) = decades(0.1, 1000.0);
        assert_eq!(major, vec![-1, 0, 1, 2, 3]);
        assert_eq!(minor.len(), 4 * 8);
        assert_eq!(db_range(-257.0, -63.0), (-240.0, -40.0));
    }

    #[test]
    fn degenerate_ranges_stay_usable() {
        let (a, b, s) = nice_range(3.0, 3.0, 5);
        assert!(a < 3.0 && b > 3.0 && s > 0.0);
        assert!(linear_ticks((0.0, 1.0), f64::NAN).is_empty());
        assert_eq!(decades(0.0, 1.0), (vec![], vec![]));
    }

    #[test]
    fn ticks_do_not_crowd() {
        // 1000 units for 0..1: labels 40 wide need >= 52 units per step, 0.1 is enough.
        assert_eq!(step_for((0.0, 1.0), 1000.0, 40.0, None), 0.2);
        assert!(step_for((0.0, 1.0), 100.0, 40.0, None) >= 0.5);
    }
}

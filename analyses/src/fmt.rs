//! Numbers for people: short forms for messages, hover texts and prose.

/// A number in short form for messages, prose and hover texts: `sig` significant digits,
/// scientific outside [1e-3, 1e5), `−` for minus.
pub fn short(x: f64, sig: usize) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "NaN".into()
        } else if x > 0.0 {
            "∞".into()
        } else {
            "−∞".into()
        };
    }
    if x == 0.0 {
        return "0".into();
    }
    let sig = sig.max(1);
    let a = x.abs();
    let s = if !(1e-3..1e5).contains(&a) {
        let s = format!("{:.*e}", sig - 1, x);
        match s.split_once('e') {
            Some((m, e)) => {
                let m = if m.contains('.') {
                    m.trim_end_matches('0').trim_end_matches('.')
                } else {
                    m
                };
                format!("{m}e{e}")
            }
            None => s,
        }
    } else {
        let digits = (sig as i32 - 1 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    // A typographic minus for the sign only; the exponent keeps its ASCII hyphen.
    match s.strip_prefix('-') {
        Some(rest) => format!("−{rest}"),
        None => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_numbers() {
        assert_eq!(short(1.9936, 4), "1.994");
        assert_eq!(short(-0.0100, 3), "−0.01");
        assert_eq!(short(3.2e-7, 3), "3.2e-7");
        assert_eq!(short(1e9, 3), "1e9");
        assert_eq!(short(5e-324, 3), "4.94e-324");
        assert_eq!(short(123456.0, 3), "1.23e5");
        assert_eq!(short(0.0, 3), "0");
        assert_eq!(short(2.58e-4, 3), "2.58e-4");
        assert_eq!(short(-2.58e-4, 3), "−2.58e-4");
        assert_eq!(short(f64::INFINITY, 3), "∞");
    }
}

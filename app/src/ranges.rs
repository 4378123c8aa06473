//! The documented range of every numeric option, checked when the command line is parsed
//! (clap exits 2 with the option, the value and the range before anything runs). The
//! ranges keep every analysis inside f64 and inside what the analysis means: an
//! identification time of a millisecond to four months, intensities of 1e-30 .. 1e30,
//! the recovery parameter q in [1, 1e14] (Section 6's sweep; beyond, the LTR Riccati
//! equation loses every digit), loop bandwidths of 1e-4 .. 1e4 rad/s.

use acoss_analyses::fmt::short;

fn parse(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("`{s}` is not a number"))?;
    if !v.is_finite() {
        return Err(format!("{s} is not finite"));
    }
    // −0 is 0.
    Ok(v + 0.0)
}

fn within(s: &str, lo: f64, hi: f64, zero_ok: bool, unit: &str) -> Result<f64, String> {
    let v = parse(s)?;
    if (zero_ok && v == 0.0) || (lo..=hi).contains(&v) {
        return Ok(v);
    }
    let u = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    Err(format!(
        "{} is outside the range {}{} .. {}{u}",
        short(v, 6),
        if zero_ok { "0 or " } else { "" },
        short(lo, 3),
        short(hi, 3)
    ))
}

/// `--t-id` (s): 1e-3 .. 1e7.
pub fn t_id(s: &str) -> Result<f64, String> {
    within(s, 1e-3, 1e7, false, "s")
}

/// `--u0`, `--r0`: 1e-30 .. 1e30.
pub fn intensity(s: &str) -> Result<f64, String> {
    within(s, 1e-30, 1e30, false, "")
}

/// `--w0`, `--w0-filter`: 0 or 1e-30 .. 1e30.
pub fn intensity_or_zero(s: &str) -> Result<f64, String> {
    within(s, 1e-30, 1e30, true, "")
}

/// `--sample-rate` (Hz): 1e-2 .. 1e6.
pub fn sample_rate(s: &str) -> Result<f64, String> {
    within(s, 1e-2, 1e6, false, "Hz")
}

/// `--bandwidth` (rad/s): 1e-4 .. 1e4.
pub fn bandwidth(s: &str) -> Result<f64, String> {
    within(s, 1e-4, 1e4, false, "rad/s")
}

/// `--q`: 1 .. 1e14.
pub fn q(s: &str) -> Result<f64, String> {
    within(s, 1.0, 1e14, false, "")
}

/// `--rom-cutoff`, grid and synthetic frequencies (rad/s): 1e-9 .. 1e9, the range a
/// model's frequencies may have.
pub fn omega(s: &str) -> Result<f64, String> {
    within(s, 1e-9, 1e9, false, "rad/s")
}

/// `--rom-tol`: 0 .. 0.5 (a fraction of the largest peak gain).
pub fn fraction(s: &str) -> Result<f64, String> {
    within(s, 0.0, 0.5, true, "")
}

/// `--rate-gain`: 1e-6 .. 1e12.
pub fn gain(s: &str) -> Result<f64, String> {
    within(s, 1e-6, 1e12, false, "")
}

/// `--gain-scale`: magnitude 1e-6 .. 1e6, either sign (a negative factor flips the
/// feedback sign on purpose).
pub fn gain_scale(s: &str) -> Result<f64, String> {
    let v = parse(s)?;
    within(&v.abs().to_string(), 1e-6, 1e6, false, "in magnitude").map(|_| v)
}

/// `--lqr-weight`: 1e-12 .. 1e6.
pub fn lqr_weight(s: &str) -> Result<f64, String> {
    within(s, 1e-12, 1e6, false, "")
}

/// `--record` of `acoss ocm simulate`: 10 .. 10000 s.
pub fn record_s(s: &str) -> Result<f64, String> {
    within(s, 10.0, 1e4, false, "s")
}

/// `--dt` of `acoss ocm simulate`: 1e-5 .. 0.05 s.
pub fn sim_dt(s: &str) -> Result<f64, String> {
    within(s, 1e-5, 0.05, false, "s")
}

/// `--dt` (s): 1e-9 .. 1e6.
pub fn dt(s: &str) -> Result<f64, String> {
    within(s, 1e-9, 1e6, false, "s")
}

/// Damping ratios (`--damping`, `--zeta`): 1e-12 .. 0.99, the range a model's ζ may
/// have (ζ < 1: underdamped modes).
pub fn zeta(s: &str) -> Result<f64, String> {
    within(s, 1e-12, 0.99, false, "")
}

/// `--omega-span`: 1e-6 .. 0.5 (a fraction of the truth's ω).
pub fn span(s: &str) -> Result<f64, String> {
    within(s, 1e-6, 0.5, false, "")
}

/// `--zeta-min`, `--zeta-max`: factors 1e-3 .. 1e3 of the truth's ζ.
pub fn factor(s: &str) -> Result<f64, String> {
    within(s, 1e-3, 1e3, false, "")
}

/// `--duration` (s): 1e-3 .. 1e6.
pub fn duration(s: &str) -> Result<f64, String> {
    within(s, 1e-3, 1e6, false, "s")
}

/// `--actuator-error`: 0 .. 1 (an rms fraction of the test signal).
pub fn unit_fraction(s: &str) -> Result<f64, String> {
    within(s, 0.0, 1.0, true, "")
}

/// `--scan` (a frequency factor): 1.001 .. 100.
pub fn scan_factor(s: &str) -> Result<f64, String> {
    within(s, 1.001, 100.0, false, "")
}

/// `--add-together`: 0 .. 1000.
pub fn add_together(s: &str) -> Result<f64, String> {
    within(s, 0.0, 1000.0, false, "")
}

#[cfg(test)]
mod tests {
    #[test]
    fn ranges() {
        assert_eq!(super::q("1e14"), Ok(1e14));
        assert!(super::q("1e15").unwrap_err().contains("1 .. 1e14"));
        assert!(super::t_id("5e-324").unwrap_err().contains("4.94066e-324"));
        assert_eq!(super::intensity_or_zero("-0"), Ok(0.0));
        assert!(super::intensity("0").is_err());
        assert_eq!(super::gain_scale("-2"), Ok(-2.0));
        assert!(super::gain_scale("1e308").is_err());
        assert!(super::bandwidth("nan").is_err());
    }
}

//! SISO loop transmissions and their margins: the baseline (ILAS) designs of ACOSS-16
//! Section 6, Fig. 6-1a..c.
//!
//! # Purpose
//! "Angular rate feedback was assumed here with a control gain of $k = 1\times10^5$ in each
//! axis. Damping for isolator modes was assumed to [be] 0.005 for this design." With
//! collocated torque actuators and rotation sensors (ILAS, $c_i = b_i$) the rate loop
//! $kG_\text{rate}(s) = k\sum_i b_i^2 s/(s^2 + 2\zeta_i\omega_i s + \omega_i^2)$ is positive
//! real: its phase stays within ±90°, hence "±∞ dB gain margin and ±90 deg phase margin".
//! The same loop with attitude measurements and the lead–lag compensator
//! $K(s) = 10^7(s+1)/(s+100)$ gives "substantially the same results".
//!
//! # Method
//! $L(j\omega) = K(j\omega)G(j\omega)$ on the grid; gain crossovers ($|L| = 1$) and phase
//! crossovers ($\angle L = \pm180°$, i.e. $\operatorname{Im}L = 0$ with $\operatorname{Re}L<0$)
//! are bracketed on the grid and refined by bisection in $\ln\omega$ to $10^{-10}$
//! relative. The phase margin is $\min(180° - |\angle L|)$ over the gain crossovers, the
//! gain margin $\min(-20\log_{10}|L|)$ over the phase crossovers (none: infinite).

use super::ControlError;
use super::transfer::Transfer;
use crate::linalg::c64;
use crate::lti::ss::StateSpace;
use faer::Mat;
use serde::Serialize;

/// A gain or phase crossover.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Crossover {
    /// Frequency (rad/s).
    pub omega_rad_per_s: f64,
    /// $|L|$ there (dB).
    pub magnitude_db: f64,
    /// $\angle L$ there, wrapped to (−180°, 180°].
    pub phase_deg: f64,
}

/// Bode data and margins of a SISO loop transmission $L = KG$.
#[derive(Debug, Clone, Serialize)]
pub struct LoopBode {
    /// Frequencies (rad/s).
    pub omega_rad_per_s: Vec<f64>,
    /// $20\log_{10}|L|$.
    pub magnitude_db: Vec<f64>,
    /// $\angle L$ (deg), unwrapped along the grid starting in (−180°, 180°].
    pub phase_deg: Vec<f64>,
    /// Gain crossovers $|L| = 1$.
    pub gain_crossovers: Vec<Crossover>,
    /// Phase crossovers $\angle L = \pm180°$.
    pub phase_crossovers: Vec<Crossover>,
    /// $\min(180° - |\angle L|)$ over the gain crossovers (`None`: no crossover).
    pub phase_margin_deg: Option<f64>,
    /// $\min(-|L|_\text{dB})$ over the phase crossovers (`None`: infinite).
    pub gain_margin_db: Option<f64>,
    /// Range of the wrapped phase over the grid (deg).
    pub phase_range_deg: (f64, f64),
}

fn check_siso(name: &str, t: &dyn Transfer) -> Result<(), ControlError> {
    if t.n_inputs() != 1 || t.n_outputs() != 1 {
        return Err(ControlError::InvalidModel(format!(
            "{name} must be SISO for a loop transmission, got {}×{}",
            t.n_outputs(),
            t.n_inputs()
        )));
    }
    Ok(())
}

fn bisect(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    // Root of f in ln ω between a and b (f(a), f(b) of opposite signs).
    let (mut fa, _) = (f(a), f(b));
    for _ in 0..200 {
        let m = (a * b).sqrt();
        if (b / a - 1.0).abs() < 1e-10 {
            break;
        }
        let fm = f(m);
        if (fm < 0.0) == (fa < 0.0) {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    (a * b).sqrt()
}

/// $L(j\omega) = K(j\omega)G(j\omega)$ of SISO `plant` and `comp` on `omega` with margins.
pub fn siso_loop(plant: &dyn Transfer, comp: &dyn Transfer, omega: &[f64]) -> Result<LoopBode, ControlError> {
    check_siso("the plant", plant)?;
    check_siso("the compensator", comp)?;
    if omega.len() < 2 || omega.iter().any(|w| w.is_nan() || *w <= 0.0) || omega.windows(2).any(|w| w[1] <= w[0]) {
        return Err(ControlError::InvalidOption {
            field: "frequency grid",
            value: format!("{} points", omega.len()),
            reason: "needs ≥ 2 increasing positive frequencies".into(),
        });
    }
    let l = |w: f64| comp.eval(c64::new(0.0, w))[0] * plant.eval(c64::new(0.0, w))[0];
    let vals: Vec<c64> = omega.iter().map(|&w| l(w)).collect();
    let magnitude_db: Vec<f64> = vals.iter().map(|z| 20.0 * z.norm().log10()).collect();
    let wrapped: Vec<f64> = vals.iter().map(|z| z.arg().to_degrees()).collect();
    let phase_deg = crate::freq::unwrap_deg(&wrapped);
    let mut gain_crossovers = Vec::new();
    let mut phase_crossovers = Vec::new();
    let lm = |w: f64| 20.0 * l(w).norm().log10();
    let im = |w: f64| l(w).im;
    for k in 0..omega.len() - 1 {
        let (a, b) = (omega[k], omega[k + 1]);
        if magnitude_db[k].is_finite()
            && magnitude_db[k + 1].is_finite()
            && (magnitude_db[k] < 0.0) != (magnitude_db[k + 1] < 0.0)
        {
            let w = bisect(&lm, a, b);
            let z = l(w);
            gain_crossovers.push(Crossover {
                omega_rad_per_s: w,
                magnitude_db: 20.0 * z.norm().log10(),
                phase_deg: z.arg().to_degrees(),
            });
        }
        let (za, zb) = (vals[k], vals[k + 1]);
        if (za.im < 0.0) != (zb.im < 0.0) && (za.re < 0.0 || zb.re < 0.0) {
            let w = bisect(&im, a, b);
            let z = l(w);
            if z.re < 0.0 {
                phase_crossovers.push(Crossover {
                    omega_rad_per_s: w,
                    magnitude_db: 20.0 * z.norm().log10(),
                    phase_deg: z.arg().to_degrees(),
                });
            }
        }
    }
    let phase_margin_deg = gain_crossovers
        .iter()
        .map(|c| 180.0 - c.phase_deg.abs())
        .reduce(f64::min);
    let gain_margin_db = phase_crossovers.iter().map(|c| -c.magnitude_db).reduce(f64::min);
    let lo = wrapped.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = wrapped.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    Ok(LoopBode {
        omega_rad_per_s: omega.to_vec(),
        magnitude_db,
        phase_deg,
        gain_crossovers,
        phase_crossovers,
        phase_margin_deg,
        gain_margin_db,
        phase_range_deg: (lo, hi),
    })
}

/// A static gain $K = kI$ ($n$ channels) as a state space without states.
pub fn static_gain(k: f64, n: usize) -> StateSpace {
    StateSpace {
        a: Mat::zeros(0, 0),
        b: Mat::zeros(0, n),
        c: Mat::zeros(n, 0),
        d: Mat::<f64>::identity(n, n) * k,
    }
}

/// The lead–lag compensator $K(s) = k(s+z)/(s+p)\,I$ on $n$ channels:
/// $K = kI + k(z-p)I/(s+p)$.
pub fn lead_lag(k: f64, zero_rad_per_s: f64, pole_rad_per_s: f64, n: usize) -> Result<StateSpace, ControlError> {
    for (field, v) in [
        ("lead-lag gain", k),
        ("lead-lag zero", zero_rad_per_s),
        ("lead-lag pole", pole_rad_per_s),
    ] {
        if !v.is_finite() || v <= 0.0 {
            return Err(ControlError::InvalidOption {
                field: if field == "lead-lag gain" {
                    "lead_lag_gain"
                } else {
                    "lead-lag"
                },
                value: format!("{v}"),
                reason: format!("{field} must be finite and > 0"),
            });
        }
    }
    Ok(StateSpace::new(
        Mat::<f64>::identity(n, n) * -pole_rad_per_s,
        Mat::<f64>::identity(n, n),
        Mat::<f64>::identity(n, n) * (k * (zero_rad_per_s - pole_rad_per_s)),
        Mat::<f64>::identity(n, n) * k,
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::transfer::SsTransfer;

    /// L = 1/(s(s+1)) · k: crossover where ω²(ω²+1) = k², PM = 180° − 90° − atan ω_c.
    #[test]
    fn margins_of_a_textbook_loop() {
        // G = 1/(s(s+1)) realised in state space; K = 2.
        let g = StateSpace::new(
            Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [0.0, -1.0]][i][j]),
            Mat::from_fn(2, 1, |i, _| if i == 1 { 1.0 } else { 0.0 }),
            Mat::from_fn(1, 2, |_, j| if j == 0 { 1.0 } else { 0.0 }),
            Mat::zeros(1, 1),
        )
        .unwrap();
        let (gt, kt) = (
            SsTransfer::new(&g).unwrap(),
            SsTransfer::new(&static_gain(2.0, 1)).unwrap(),
        );
        let omega = crate::freq::log_grid(0.01, 100.0, 400);
        let lb = siso_loop(&gt, &kt, &omega).unwrap();
        let wc = ((-1.0 + (1.0f64 + 16.0).sqrt()) / 2.0).sqrt();
        assert_eq!(lb.gain_crossovers.len(), 1);
        assert!((lb.gain_crossovers[0].omega_rad_per_s / wc - 1.0).abs() < 1e-9);
        let pm = 90.0 - wc.atan().to_degrees();
        assert!((lb.phase_margin_deg.unwrap() - pm).abs() < 1e-6);
        // Second-order type-1 loop: the phase never reaches −180°: infinite gain margin.
        assert!(lb.gain_margin_db.is_none());
        // With a lag 1/(s+1)² more the phase crosses −180° at ω = 1/√3·… : finite margin.
        let lag = lead_lag(1.0, 10.0, 0.5, 1).unwrap();
        let series = crate::lti::ss::series(&lag, &g).unwrap();
        let lb2 = siso_loop(&SsTransfer::new(&series).unwrap(), &kt, &omega).unwrap();
        assert!(lb2.gain_margin_db.is_some() && !lb2.phase_crossovers.is_empty());
    }

    #[test]
    fn lead_lag_realises_its_transfer_function() {
        let k = SsTransfer::new(&lead_lag(1e7, 1.0, 100.0, 1).unwrap()).unwrap();
        for w in [0.1, 1.0, 10.0, 1000.0] {
            let s = c64::new(0.0, w);
            let want = (s + 1.0) / (s + 100.0) * 1e7;
            assert!((k.eval(s)[0] - want).norm() < 1e-9 * want.norm());
        }
        assert!(lead_lag(-1.0, 1.0, 100.0, 1).is_err());
    }
}

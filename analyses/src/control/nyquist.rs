//! The multivariable Nyquist test on $\det[I + K(s)G(s)]$ with a certified encirclement
//! count (ACOSS-16 Section 6, "Verification of Stability of Closed-Loop System",
//! Fig. 6-16).
//!
//! # Purpose
//! "The closed-loop system is stable if and only if the number of counterclockwise
//! encirclements of the origin obtained by mapping the Nyquist D contour by $\det[I + KG]$
//! is equal to the number of unstable poles of $G$" (and of $K$). The truth is evaluated as
//! its sum of modes and the compensator from its state space; no closed-loop matrix is
//! formed. [`closed_loop_eigen`] forms it anyway, to cross-check the verdict.
//!
//! # Method
//! The D contour runs up the imaginary axis and closes through the right half-plane on
//! $|s| = R$; poles on the axis (rigid-body modes at $s = 0$, undamped modes at $\pm j\omega_p$)
//! are excluded by semicircular indentations of radius $\varepsilon$ into the right
//! half-plane. For real systems $\det[I + KG](\bar s) = \overline{\det[I + KG](s)}$, so the
//! lower half contributes the same change of argument as the upper half: the path
//! $\varepsilon \to j\varepsilon \to jR \to R$ (origin quarter-indentation, axis with
//! indentations, quarter arc) is traversed, and the counterclockwise encirclements of the
//! whole contour are $N = \Delta\arg/\pi$. With $P$ open-loop poles of $K$ and $G$ in the
//! open right half-plane, the closed loop has $Z = P - N$ there.
//!
//! *Certification.* Each piece is sampled on an initial grid (uniform in
//! $\operatorname{asinh}(\omega/\omega_\text{ref})$ on the axis, with extra points at every
//! pole's $\operatorname{Im}\lambda + k|\operatorname{Re}\lambda|$), then every interval is
//! bisected until the argument of det changes by less than `max_phase_step` (π/8) over
//! each half of it. Accepted increments are therefore unambiguous and their sum is the
//! winding. An interval that shrinks below $10^{-13}$ of its parameter without meeting the
//! condition means $|\det|$ vanishes there (a closed-loop pole on the contour): the count is
//! then refused, not guessed. $R$ is doubled until $\bar\sigma[KG] \le 1/2$ on the arc, so by
//! the maximum-modulus principle $I + KG$ is invertible outside the contour when $KG$ is
//! strictly proper. The smallest $|\det|$ met and where it occurred are reported.

use super::ControlError;
use super::transfer::{Transfer, det, matmul, plus_identity};
use crate::linalg::c64;
use crate::linalg::svd_small::singular_values;
use crate::lti::ss::{StateSpace, feedback_loop};
use crate::lti::zeros::poles;
use serde::Serialize;
use std::f64::consts::{FRAC_PI_2, PI};

/// Options of the Nyquist count.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct NyquistOptions {
    /// Largest accepted change of $\arg\det$ between neighbouring samples (rad).
    pub max_phase_step_rad: f64,
    /// Initial samples per unit of asinh(ω/ω_ref) on the axis (≈ per factor e of ω).
    pub points_per_unit: usize,
    /// Give up after this many evaluations.
    pub max_samples: usize,
    /// Indentation radius relative to the pole's distance scale: $\varepsilon = $ this
    /// $\times\,\omega_p$ (or $\times$ the smallest nonzero pole magnitude for $s = 0$). A
    /// closed-loop pole within ε of an open-loop axis pole lies inside the indentation and
    /// is not counted; smaller ε is not better: near a rigid-body pole $G \sim cb^\mathsf{T}/s^2$
    /// and $\det$ loses $\sim\varepsilon^{-2}u$ to cancellation. Default $10^{-3}$.
    pub indentation_rel: f64,
}

impl Default for NyquistOptions {
    fn default() -> Self {
        NyquistOptions {
            max_phase_step_rad: PI / 8.0,
            points_per_unit: 16,
            max_samples: 2_000_000,
            indentation_rel: 1e-3,
        }
    }
}

/// Which part of the D contour a sample is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Piece {
    /// An indentation around a pole on the imaginary axis.
    Indentation,
    /// The imaginary axis.
    Axis,
    /// The large arc $|s| = R$.
    Arc,
}

/// One sample of the upper half of the contour.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ContourSample {
    /// $s$.
    #[serde(skip)]
    pub s: c64,
    /// $\det[I + K(s)G(s)]$.
    #[serde(skip)]
    pub det: c64,
    /// The piece.
    pub piece: Piece,
    /// Cumulative change of $\arg\det$ along the upper half, in turns ($\Delta\arg/2\pi$).
    pub winding_turns: f64,
}

/// The verdict of the Nyquist test.
#[derive(Debug, Clone, Serialize)]
pub struct NyquistResult {
    /// Counterclockwise encirclements of the origin by the image of the whole D contour.
    pub encirclements: i64,
    /// Open-loop poles of $K$ and $G$ in the open right half-plane ($P$).
    pub open_loop_unstable_poles: usize,
    /// Closed-loop poles in the right half-plane, $Z = P - N$.
    pub closed_loop_unstable_poles: i64,
    /// $Z = 0$.
    pub stable: bool,
    /// Contributions (counterclockwise turns of the whole contour) of the axis, the
    /// indentations and the arc.
    pub turns_axis: f64,
    /// See `turns_axis`.
    pub turns_indentations: f64,
    /// See `turns_axis`.
    pub turns_arc: f64,
    /// Smallest $|\det|$ on the contour.
    pub min_abs_det: f64,
    /// Where it occurred: $s$ (real, imaginary parts).
    pub min_abs_det_s: (f64, f64),
    /// Frequency of that point, $|\operatorname{Im}s|$ (rad/s).
    pub min_abs_det_omega_rad_per_s: f64,
    /// Evaluations of det the certification needed.
    pub samples: usize,
    /// Radius of the arc.
    pub radius: f64,
    /// Imaginary-axis poles indented around: (ω_p, ε).
    pub indentations: Vec<(f64, f64)>,
    /// The upper half of the contour, in order.
    #[serde(skip)]
    pub upper: Vec<ContourSample>,
}

struct Loop<'a> {
    plant: &'a dyn Transfer,
    comp: &'a dyn Transfer,
    m: usize,
    p: usize,
}

impl Loop<'_> {
    fn kg(&self, s: c64) -> Vec<c64> {
        matmul(&self.comp.eval(s), &self.plant.eval(s), self.m, self.p, self.m)
    }
    /// $\det[I_m + KG] = \det[I_p + GK]$ (Sylvester), on the smaller side: with $p < m$ the
    /// $m\times m$ matrix $KG$ has rank $\le p$ and its LU would cancel catastrophically.
    fn f(&self, s: c64) -> c64 {
        let (k, g) = (self.comp.eval(s), self.plant.eval(s));
        if self.p < self.m {
            det(&plus_identity(&matmul(&g, &k, self.p, self.m, self.p), self.p), self.p)
        } else {
            det(&plus_identity(&matmul(&k, &g, self.m, self.p, self.m), self.m), self.m)
        }
    }
}

/// A piece of the upper path, parameterised by $t \in [t_0, t_1]$.
struct PathPiece {
    kind: Piece,
    t0: f64,
    t1: f64,
    s_of: Box<dyn Fn(f64) -> c64>,
    /// Extra initial parameters (inside [t0, t1]).
    extra: Vec<f64>,
    n_initial: usize,
}

fn wrap(a: f64) -> f64 {
    // (−π, π]
    let mut x = a % (2.0 * PI);
    if x <= -PI {
        x += 2.0 * PI;
    } else if x > PI {
        x -= 2.0 * PI;
    }
    x
}

/// Certified Nyquist count for the loop $u = -K(s)y$ around `plant` $G$ ($p\times m$) with
/// `comp` $K$ ($m\times p$).
pub fn nyquist(
    plant: &dyn Transfer,
    comp: &dyn Transfer,
    opts: &NyquistOptions,
) -> Result<NyquistResult, ControlError> {
    let (p, m) = (plant.n_outputs(), plant.n_inputs());
    if comp.n_inputs() != p || comp.n_outputs() != m {
        return Err(ControlError::InvalidModel(format!(
            "the compensator must be {m}×{p} (inputs × outputs of the plant), got {}×{}",
            comp.n_outputs(),
            comp.n_inputs()
        )));
    }
    let lp = Loop { plant, comp, m, p };
    let all: Vec<c64> = plant.poles().iter().chain(comp.poles()).copied().collect();
    let scale = all.iter().map(|l| l.norm()).fold(0.0, f64::max).max(1e-300);
    let on_axis = |l: &c64| l.re.abs() <= 1e-12 * l.norm().max(1e-12 * scale);
    let open_loop_unstable_poles = all.iter().filter(|l| l.re > 0.0 && !on_axis(l)).count();
    // Distinct imaginary-axis poles in the upper half (ω_p ≥ 0).
    let mut axis_w: Vec<f64> = all
        .iter()
        .filter(|l| on_axis(l) && l.im >= -1e-12 * scale)
        .map(|l| l.im.max(0.0))
        .collect();
    axis_w.sort_by(|a, b| a.total_cmp(b));
    axis_w.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * scale.max(1.0));
    let nonzero_min = all
        .iter()
        .map(|l| l.norm())
        .filter(|&r| r > 1e-12 * scale)
        .fold(f64::INFINITY, f64::min);
    let w_ref = if nonzero_min.is_finite() { nonzero_min } else { 1.0 };
    // Indentation radii: relative to ω_p (or to the smallest pole for the origin), and below
    // a tenth of the distance to neighbouring axis poles.
    let mut indentations: Vec<(f64, f64)> = Vec::new();
    for (k, &w) in axis_w.iter().enumerate() {
        let mut eps = opts.indentation_rel * if w > 0.0 { w } else { w_ref };
        if k + 1 < axis_w.len() {
            eps = eps.min(0.1 * (axis_w[k + 1] - w));
        }
        if k > 0 {
            eps = eps.min(0.1 * (w - axis_w[k - 1]));
        }
        indentations.push((w, eps));
    }
    // Radius of the arc.
    let mut radius = 10.0 * scale.max(1.0);
    let arc_ok = |r: f64| {
        (0..=16).all(|k| {
            let th = FRAC_PI_2 * k as f64 / 16.0;
            let s = c64::new(r * th.cos(), r * th.sin());
            singular_values(&lp.kg(s), m, m)[0] <= 0.5
        })
    };
    let mut tries = 0;
    while !arc_ok(radius) {
        radius *= 2.0;
        tries += 1;
        if tries > 200 {
            return Err(ControlError::NotCertified(format!(
                "σ_max[K(s)G(s)] does not fall below 1/2 on any arc |s| = R up to {radius:.3e}: the loop is not strictly proper"
            )));
        }
    }
    // The pieces of the upper path.
    let asinh_t = move |w: f64| (w / w_ref).asinh();
    let w_of = move |t: f64| w_ref * t.sinh();
    let mut pieces: Vec<PathPiece> = Vec::new();
    let mut w_start = 0.0;
    if let Some(&(0.0, eps)) = indentations.first() {
        pieces.push(PathPiece {
            kind: Piece::Indentation,
            t0: 0.0,
            t1: FRAC_PI_2,
            s_of: Box::new(move |th| c64::new(eps * th.cos(), eps * th.sin())),
            extra: vec![],
            n_initial: 33,
        });
        w_start = eps;
    }
    let extra_w: Vec<f64> = all
        .iter()
        .filter(|l| l.im > 0.0)
        .flat_map(|l| [-4.0, -2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0, 4.0].map(|k| l.im + k * l.re.abs()))
        .collect();
    let axis_segment = |a: f64, b: f64, pieces: &mut Vec<PathPiece>| {
        let (t0, t1) = (asinh_t(a), asinh_t(b));
        let extra = extra_w
            .iter()
            .map(|&w| asinh_t(w))
            .filter(|&t| t > t0 && t < t1)
            .collect();
        let n_initial = ((t1 - t0) * opts.points_per_unit as f64).ceil().max(2.0) as usize + 1;
        pieces.push(PathPiece {
            kind: Piece::Axis,
            t0,
            t1,
            s_of: Box::new(move |t| c64::new(0.0, w_of(t))),
            extra,
            n_initial,
        });
    };
    for &(w, eps) in indentations.iter().filter(|(w, _)| *w > 0.0) {
        axis_segment(w_start, w - eps, &mut pieces);
        pieces.push(PathPiece {
            kind: Piece::Indentation,
            t0: -FRAC_PI_2,
            t1: FRAC_PI_2,
            s_of: Box::new(move |th| c64::new(eps * th.cos(), w + eps * th.sin())),
            extra: vec![],
            n_initial: 65,
        });
        w_start = w + eps;
    }
    axis_segment(w_start, radius, &mut pieces);
    pieces.push(PathPiece {
        kind: Piece::Arc,
        t0: FRAC_PI_2,
        t1: 0.0,
        s_of: Box::new(move |th| c64::new(radius * th.cos(), radius * th.sin())),
        extra: vec![],
        n_initial: 33,
    });
    // Certified traversal.
    let mut samples = 0usize;
    let mut total = 0.0f64;
    let mut by_piece = [0.0f64; 3];
    let mut min_abs = (f64::INFINITY, c64::new(0.0, 0.0));
    let mut upper: Vec<ContourSample> = Vec::new();
    let eval = |s: c64, samples: &mut usize, min_abs: &mut (f64, c64)| -> c64 {
        *samples += 1;
        let f = lp.f(s);
        if f.norm() < min_abs.0 {
            *min_abs = (f.norm(), s);
        }
        f
    };
    for piece in &pieces {
        let mut ts: Vec<f64> = (0..piece.n_initial)
            .map(|k| piece.t0 + (piece.t1 - piece.t0) * k as f64 / (piece.n_initial - 1) as f64)
            .collect();
        ts.extend(piece.extra.iter().copied());
        if piece.t1 >= piece.t0 {
            ts.sort_by(|a, b| a.total_cmp(b));
        } else {
            ts.sort_by(|a, b| b.total_cmp(a));
        }
        ts.dedup();
        let mut vals: Vec<(f64, c64)> = Vec::with_capacity(ts.len());
        for &t in &ts {
            let f = eval((piece.s_of)(t), &mut samples, &mut min_abs);
            vals.push((t, f));
        }
        let idx = match piece.kind {
            Piece::Indentation => 1,
            Piece::Axis => 0,
            Piece::Arc => 2,
        };
        // Refine each interval with an explicit stack (left-to-right order preserved).
        if upper.is_empty() {
            let (t, f) = vals[0];
            upper.push(ContourSample {
                s: (piece.s_of)(t),
                det: f,
                piece: piece.kind,
                winding_turns: 0.0,
            });
        }
        for w in vals.windows(2) {
            let mut stack = vec![(w[0], w[1])];
            while let Some(((ta, fa), (tb, fb))) = stack.pop() {
                if samples > opts.max_samples {
                    return Err(ControlError::NotCertified(format!(
                        "more than {} evaluations of det were needed",
                        opts.max_samples
                    )));
                }
                let tm = 0.5 * (ta + tb);
                let fm = eval((piece.s_of)(tm), &mut samples, &mut min_abs);
                let (d1, d2) = (wrap((fm / fa).arg()), wrap((fb / fm).arg()));
                let bad = |z: c64| !(z.norm() > 0.0 && z.norm().is_finite());
                if bad(fa) || bad(fb) || bad(fm) {
                    let s = (piece.s_of)(tm);
                    return Err(ControlError::NotCertified(format!(
                        "det[I + KG] is zero or not finite near s = {:.6e} {:+.6e}j",
                        s.re, s.im
                    )));
                }
                if d1.abs() <= opts.max_phase_step_rad && d2.abs() <= opts.max_phase_step_rad {
                    for (t, f, d) in [(tm, fm, d1), (tb, fb, d2)] {
                        total += d;
                        by_piece[idx] += d;
                        upper.push(ContourSample {
                            s: (piece.s_of)(t),
                            det: f,
                            piece: piece.kind,
                            winding_turns: total / (2.0 * PI),
                        });
                    }
                } else {
                    if (tb - ta).abs() <= 1e-13 * ta.abs().max(tb.abs()).max(1.0) {
                        let s = (piece.s_of)(tm);
                        return Err(ControlError::NotCertified(format!(
                            "|det[I + KG]| = {:.3e} changes argument faster than the parameter can resolve near s = {:.6e} {:+.6e}j (a closed-loop pole on the contour)",
                            fm.norm(),
                            s.re,
                            s.im
                        )));
                    }
                    // Right half first on the stack so the left half is processed next.
                    stack.push(((tm, fm), (tb, fb)));
                    stack.push(((ta, fa), (tm, fm)));
                }
            }
        }
    }
    let n_real = total / PI;
    let encirclements = n_real.round();
    if (n_real - encirclements).abs() > 1e-6 {
        return Err(ControlError::NotCertified(format!(
            "the change of argument over the upper half, {n_real} π, is not a multiple of π"
        )));
    }
    let encirclements = encirclements as i64;
    let z = open_loop_unstable_poles as i64 - encirclements;
    if z < 0 {
        return Err(ControlError::NotCertified(format!(
            "N = {encirclements} counterclockwise encirclements exceed P = {open_loop_unstable_poles} open-loop unstable poles"
        )));
    }
    Ok(NyquistResult {
        encirclements,
        open_loop_unstable_poles,
        closed_loop_unstable_poles: z,
        stable: z == 0,
        turns_axis: by_piece[0] / PI,
        turns_indentations: by_piece[1] / PI,
        turns_arc: by_piece[2] / PI,
        min_abs_det: min_abs.0,
        min_abs_det_s: (min_abs.1.re, min_abs.1.im),
        min_abs_det_omega_rad_per_s: min_abs.1.im.abs(),
        samples,
        radius,
        indentations,
        upper,
    })
}

/// The closed-loop eigenvalue check.
#[derive(Debug, Clone, Serialize)]
pub struct EigenCheck {
    /// Closed-loop states (plant + compensator).
    pub n_states: usize,
    /// $\max\operatorname{Re}\lambda$.
    pub max_real_part: f64,
    /// Eigenvalues with $\operatorname{Re}\lambda > \tau$.
    pub unstable: usize,
    /// Eigenvalues with $|\operatorname{Re}\lambda| \le \tau$, $\tau = 10^{-10}\max(1, |\lambda|)$
    /// (on the imaginary axis to rounding: e.g. a rigid-body position that rate feedback
    /// leaves unobservable; no transfer-function test, Nyquist included, can see it).
    pub marginal: usize,
    /// Every eigenvalue has $\operatorname{Re}\lambda < -\tau$.
    pub stable: bool,
    /// The eigenvalues.
    #[serde(skip)]
    pub eigenvalues: Vec<c64>,
}

/// Eigenvalues of the closed-loop state matrix of $u = -Ky$ around $G$.
pub fn closed_loop_eigen(plant: &StateSpace, comp: &StateSpace) -> Result<EigenCheck, ControlError> {
    let cl = feedback_loop(plant, comp)?;
    let eigenvalues = poles(&cl.a)?;
    let max_real_part = eigenvalues.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
    let tau = |l: &c64| 1e-10 * l.norm().max(1.0);
    let unstable = eigenvalues.iter().filter(|l| l.re > tau(l)).count();
    let marginal = eigenvalues.iter().filter(|l| l.re.abs() <= tau(l)).count();
    Ok(EigenCheck {
        n_states: cl.a.nrows(),
        max_real_part,
        unstable,
        marginal,
        stable: unstable == 0 && marginal == 0,
        eigenvalues,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::ilas::static_gain;
    use crate::control::transfer::SsTransfer;
    use faer::Mat;

    fn ss(a: &[&[f64]], b: &[&[f64]], c: &[&[f64]]) -> StateSpace {
        let n = a.len();
        StateSpace::new(
            Mat::from_fn(n, n, |i, j| a[i][j]),
            Mat::from_fn(n, b[0].len(), |i, j| b[i][j]),
            Mat::from_fn(c.len(), n, |i, j| c[i][j]),
            Mat::zeros(c.len(), b[0].len()),
        )
        .unwrap()
    }

    /// G = 1/(s − 1) (one unstable pole) with K = k: closed-loop pole at 1 − k.
    #[test]
    fn unstable_first_order_plant() {
        let g = ss(&[&[1.0]], &[&[1.0]], &[&[1.0]]);
        let gt = SsTransfer::new(&g).unwrap();
        for (k, stable) in [(0.5, false), (3.0, true)] {
            let kt = SsTransfer::new(&static_gain(k, 1)).unwrap();
            let r = nyquist(&gt, &kt, &NyquistOptions::default()).unwrap();
            assert_eq!(r.open_loop_unstable_poles, 1);
            assert_eq!(r.stable, stable, "k = {k}: {r:?}");
            assert_eq!(r.encirclements, if stable { 1 } else { 0 });
            let e = closed_loop_eigen(&g, &static_gain(k, 1)).unwrap();
            assert_eq!(e.stable, stable);
            assert!((e.max_real_part - (1.0 - k)).abs() < 1e-12);
        }
    }

    /// A double integrator 1/s² with a lead compensator: indentation at the origin; the
    /// pieces' turns add up to the total.
    #[test]
    fn rigid_body_indentation() {
        let g = ss(&[&[0.0, 1.0], &[0.0, 0.0]], &[&[0.0], &[1.0]], &[&[1.0, 0.0]]);
        // K = 4(s + 1)/(s + 10): stable closed loop (s³ + 10s² + 4s + 4 is Hurwitz).
        let k = crate::control::ilas::lead_lag(4.0, 1.0, 10.0, 1).unwrap();
        let (gt, kt) = (SsTransfer::new(&g).unwrap(), SsTransfer::new(&k).unwrap());
        let r = nyquist(&gt, &kt, &NyquistOptions::default()).unwrap();
        assert_eq!(r.indentations.len(), 1);
        assert!(r.stable, "{r:?}");
        assert!((r.turns_axis + r.turns_indentations + r.turns_arc - r.encirclements as f64).abs() < 1e-9);
        // The indentation carries the two clockwise half-turns of the double pole… and
        // the axis undoes them (the report's "one counterclockwise … two clockwise").
        assert!(r.turns_indentations < -0.9, "{r:?}");
        assert!(closed_loop_eigen(&g, &k).unwrap().stable);
        // Negative gain: unstable, both ways.
        let kneg = crate::lti::ss::StateSpace {
            d: &k.d * -1.0,
            c: &k.c * -1.0,
            ..k.clone()
        };
        let r2 = nyquist(&gt, &SsTransfer::new(&kneg).unwrap(), &NyquistOptions::default()).unwrap();
        assert!(!r2.stable);
        assert!(!closed_loop_eigen(&g, &kneg).unwrap().stable);
    }
}

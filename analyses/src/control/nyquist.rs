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
use crate::fmt::short;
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
    /// The clusters of near-axis open-loop poles behind the indentations, each proved
    /// free of closed-loop poles.
    pub axis_clusters: Vec<AxisCluster>,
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

/// A cluster of open-loop poles on (or within rounding of) the imaginary axis, indented
/// around by one disc.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxisCluster {
    /// Centre on the axis, $j\omega_c$ (rad/s, ≥ 0).
    pub omega_rad_per_s: f64,
    /// Indentation radius ε.
    pub radius: f64,
    /// Open-loop poles (of K and G, with multiplicity) inside the disc $|s - j\omega_c| < ε$.
    pub poles: usize,
    /// Largest distance of a member from the centre (the rounding spread).
    pub spread: f64,
    /// Poles of the realisations at the centre that $\det[I + KG]$ does not have (hidden
    /// modes, closed-loop eigenvalues at the centre: no transfer-function test sees them).
    pub hidden: usize,
}

/// Certified change of $\arg\det[I + KG]$ along one piece of a contour: the samples are
/// bisected until the argument changes by at most `max_phase_step` over each half of an
/// interval (see the module documentation). Accepted samples go to `out` when given.
#[allow(clippy::too_many_arguments)]
fn certified_arg(
    lp: &Loop<'_>,
    piece: &PathPiece,
    opts: &NyquistOptions,
    samples: &mut usize,
    min_abs: &mut (f64, c64),
    mut out: Option<&mut Vec<ContourSample>>,
    total_before: f64,
) -> Result<f64, ControlError> {
    let mut eval = |s: c64, samples: &mut usize| -> c64 {
        *samples += 1;
        let f = lp.f(s);
        if f.norm() < min_abs.0 {
            *min_abs = (f.norm(), s);
        }
        f
    };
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
        let f = eval((piece.s_of)(t), samples);
        vals.push((t, f));
    }
    let mut total = 0.0;
    if let Some(o) = out.as_deref_mut()
        && o.is_empty()
    {
        let (t, f) = vals[0];
        o.push(ContourSample {
            s: (piece.s_of)(t),
            det: f,
            piece: piece.kind,
            winding_turns: total_before / (2.0 * PI),
        });
    }
    let bad = |z: c64| !(z.norm() > 0.0 && z.norm().is_finite());
    for w in vals.windows(2) {
        let mut stack = vec![(w[0], w[1])];
        while let Some(((ta, fa), (tb, fb))) = stack.pop() {
            if *samples > opts.max_samples {
                return Err(ControlError::NotCertified(format!(
                    "more than {} evaluations of det were needed",
                    opts.max_samples
                )));
            }
            let tm = 0.5 * (ta + tb);
            let fm = eval((piece.s_of)(tm), samples);
            if bad(fa) || bad(fb) || bad(fm) {
                let s = (piece.s_of)(tm);
                return Err(ControlError::NotCertified(format!(
                    "det[I + KG] is zero or not finite near s = {} {}j",
                    short(s.re, 6),
                    signed(s.im)
                )));
            }
            let (d1, d2) = (wrap((fm / fa).arg()), wrap((fb / fm).arg()));
            if d1.abs() <= opts.max_phase_step_rad && d2.abs() <= opts.max_phase_step_rad {
                for (t, f, d) in [(tm, fm, d1), (tb, fb, d2)] {
                    total += d;
                    if let Some(o) = out.as_deref_mut() {
                        o.push(ContourSample {
                            s: (piece.s_of)(t),
                            det: f,
                            piece: piece.kind,
                            winding_turns: (total_before + total) / (2.0 * PI),
                        });
                    }
                }
            } else {
                if (tb - ta).abs() <= 1e-13 * ta.abs().max(tb.abs()).max(1.0) {
                    let s = (piece.s_of)(tm);
                    return Err(ControlError::NotCertified(format!(
                        "|det[I + KG]| = {} changes argument faster than the parameter can resolve near s = {} {}j (a closed-loop pole on the contour)",
                        short(fm.norm(), 3),
                        short(s.re, 6),
                        signed(s.im)
                    )));
                }
                stack.push(((tm, fm), (tb, fb)));
                stack.push(((ta, fa), (tm, fm)));
            }
        }
    }
    Ok(total)
}

fn signed(x: f64) -> String {
    if x < 0.0 {
        format!("− {}", short(-x, 6))
    } else {
        format!("+ {}", short(x, 6))
    }
}

/// Groups the near-axis poles into clusters and sizes each indentation so that no
/// closed-loop pole lies inside it, verified by the argument principle on the full circle
/// $|s - j\omega_c| = ε$: its winding number is $Z_\text{in} - P_\text{in}$ with $P_\text{in}$
/// the open-loop poles inside, so a winding of $-P_\text{in}$ proves $Z_\text{in} = 0$.
/// Otherwise ε shrinks tenfold (at most three times, never below ten times the cluster's
/// rounding spread); if a closed-loop pole is still inside, the count is refused.
#[allow(clippy::too_many_arguments)]
fn axis_clusters(
    lp: &Loop<'_>,
    all: &[c64],
    delta: f64,
    w_ref: f64,
    opts: &NyquistOptions,
    samples: &mut usize,
    min_abs: &mut (f64, c64),
    hidden_at: &dyn Fn(c64, f64) -> usize,
) -> Result<Vec<AxisCluster>, ControlError> {
    // Near-axis poles in the closed upper half plane (the lower half mirrors them).
    let mut near: Vec<c64> = all
        .iter()
        .filter(|l| l.re.abs() <= delta && l.im >= -delta)
        .copied()
        .collect();
    near.sort_by(|a, b| a.im.total_cmp(&b.im));
    let mut groups: Vec<Vec<c64>> = Vec::new();
    for l in near {
        let join = groups.last().is_some_and(|g| {
            let last = g.last().map_or(0.0, |x| x.im);
            l.im - last <= (100.0 * delta).max(1e-7 * l.im.abs())
        });
        if join {
            groups.last_mut().expect("non-empty").push(l);
        } else {
            groups.push(vec![l]);
        }
    }
    // A cluster within reach of the origin is centred at the origin.
    let centre = |g: &[c64]| {
        let lo = g.first().map_or(0.0, |x| x.im);
        if lo <= 100.0 * delta {
            0.0
        } else {
            g.iter().map(|x| x.im).sum::<f64>() / g.len() as f64
        }
    };
    let centres: Vec<f64> = groups.iter().map(|g| centre(g)).collect();
    let mut out = Vec::new();
    for (k, g) in groups.iter().enumerate() {
        let wc = centres[k];
        let c = c64::new(0.0, wc);
        // Members: the group, plus (for the origin) the mirrored lower-half poles.
        let spread = all
            .iter()
            .filter(|l| {
                (**l - c).norm() <= (100.0 * delta).max(2.0 * g.iter().map(|x| (*x - c).norm()).fold(0.0, f64::max))
            })
            .map(|l| (*l - c).norm())
            .fold(0.0, f64::max);
        let members = |r: f64| all.iter().filter(|l| (**l - c).norm() < r).count();
        // The nearest pole that is not a member bounds ε from above.
        let nearest_other = all
            .iter()
            .map(|l| (*l - c).norm())
            .filter(|&d| d > spread * (1.0 + 1e-12) + f64::MIN_POSITIVE)
            .fold(f64::INFINITY, f64::min);
        let mut cap = 0.3 * nearest_other;
        if k + 1 < centres.len() {
            cap = cap.min(0.3 * (centres[k + 1] - wc));
        }
        if k > 0 {
            cap = cap.min(0.3 * (wc - centres[k - 1]));
        }
        let floor = 10.0 * spread;
        let eps = (opts.indentation_rel * if wc > 0.0 { wc } else { w_ref })
            .max(floor)
            .min(cap);
        if eps < floor {
            return Err(ControlError::NotCertified(format!(
                "the open-loop poles near s = {}j spread over {} but another pole lies {} away: no indentation separates them",
                short(wc, 6),
                short(spread, 3),
                short(nearest_other, 3)
            )));
        }
        // Windings of det on circles of radius ε, ε/10, ε/100, ε/1000 (above the floor):
        // W(r) = Z(r) − P_det, with P_det ≤ P(r) the open-loop poles of K and G inside
        // (fewer when a pole of the realisation is cancelled in det: a hidden mode).
        let mut radii = vec![eps];
        while radii.len() < 4 && radii[radii.len() - 1] / 10.0 > floor {
            let r = radii[radii.len() - 1] / 10.0;
            radii.push(r);
        }
        let mut windings: Vec<i64> = Vec::new();
        let mut accepted = None;
        for &r in &radii {
            let circle = PathPiece {
                kind: Piece::Indentation,
                t0: 0.0,
                t1: 2.0 * PI,
                s_of: Box::new(move |th| c64::new(r * th.cos(), wc + r * th.sin())),
                extra: vec![],
                n_initial: 65,
            };
            let turns = certified_arg(lp, &circle, opts, samples, min_abs, None, 0.0)? / (2.0 * PI);
            let w = turns.round();
            if (turns - w).abs() > 1e-6 {
                return Err(ControlError::NotCertified(format!(
                    "the winding around the axis pole at {}j is {} turns, not an integer",
                    short(wc, 6),
                    short(turns, 6)
                )));
            }
            let w = w as i64;
            windings.push(w);
            let p_in = members(r) as i64;
            // Z(r) = W + P_det ≤ W + P(r): W = −P(r) proves Z(r) = 0.
            if w + p_in == 0 {
                accepted = Some((r, members(r), 0));
                break;
            }
            if w + p_in < 0 {
                return Err(ControlError::NotCertified(format!(
                    "around the open-loop axis pole at {}j det[I + KG] winds {w} times with only {p_in} poles of K and G inside",
                    short(wc, 6)
                )));
            }
        }
        if accepted.is_none() {
            // The excess W + P is the same on every circle: no zero of det in the annulus
            // down to the smallest radius, so the excess is either closed-loop poles within
            // that radius of the centre or poles of the realisation that det does not have
            // (a hidden mode, which stays a closed-loop eigenvalue at the centre). Only the
            // closed-loop eigenvalues tell the two apart: accept when as many of them sit
            // at the centre to rounding as the excess.
            let last = radii.len() - 1;
            let excess = windings[last] + members(radii[last]) as i64;
            let constant = windings.len() == radii.len()
                && radii.len() >= 2
                && radii
                    .iter()
                    .zip(&windings)
                    .all(|(r, w)| *w + members(*r) as i64 == excess);
            if constant && hidden_at(c, (100.0 * delta).max(spread * 2.0)) as i64 >= excess {
                accepted = Some((radii[0], members(radii[0]), excess as usize));
            }
        }
        match accepted {
            Some((r, poles, hidden)) => out.push(AxisCluster {
                omega_rad_per_s: wc,
                radius: r,
                poles,
                spread,
                hidden,
            }),
            None => {
                return Err(ControlError::NotCertified(format!(
                    "a closed-loop pole lies within {} of the open-loop axis pole at s = {}j (rounding spread {}): it cannot be placed inside or outside the contour",
                    short(radii[radii.len() - 1], 3),
                    short(wc, 6),
                    short(spread, 3)
                )));
            }
        }
    }
    Ok(out)
}

/// Certified Nyquist count for the loop $u = -K(s)y$ around `plant` $G$ ($p\times m$) with
/// `comp` $K$ ($m\times p$).
///
/// Open-loop poles within $\delta = \sqrt{u}\,\max|\lambda|$ (or $\sqrt{u}\,\lVert A\rVert_F$
/// when every pole is at rounding level) of the imaginary axis (rigid-body poles a realisation gives as
/// $-3\cdot10^{-18}$ or $\pm1.4\cdot10^{-8}j$, undamped modes) are clustered and indented
/// around; [`axis_clusters`] proves that no closed-loop pole lies inside an indentation
/// or refuses the count.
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
    if all.iter().any(|l| !(l.re.is_finite() && l.im.is_finite())) {
        return Err(ControlError::InvalidModel("an open-loop pole is not finite".into()));
    }
    // Rounding of a double eigenvalue is of order √u·‖A‖; the pole magnitudes measure the
    // system unless every pole is at that level (a pure multiple integrator), when ‖A‖
    // itself does.
    let pole_scale = all.iter().map(|l| l.norm()).fold(0.0, f64::max);
    let sqrt_u = f64::EPSILON.sqrt();
    let scale = if pole_scale > 0.0 {
        let a_scale = plant.state_space().a.norm_l2().max(comp.state_space().a.norm_l2());
        if pole_scale > sqrt_u * a_scale {
            pole_scale
        } else {
            a_scale
        }
    } else {
        plant.state_space().a.norm_l2().max(comp.state_space().a.norm_l2())
    }
    .max(f64::MIN_POSITIVE);
    let delta = sqrt_u * scale;
    let nonzero_min = all
        .iter()
        .map(|l| l.norm())
        .filter(|&r| r > 100.0 * delta)
        .fold(f64::INFINITY, f64::min);
    let w_ref = if nonzero_min.is_finite() {
        nonzero_min
    } else {
        scale.max(1.0)
    };
    let mut samples = 0usize;
    let mut min_abs = (f64::INFINITY, c64::new(0.0, 0.0));
    // Closed-loop eigenvalues, only if a cluster needs them to tell a hidden mode from a
    // closed-loop pole next to an axis pole.
    let closed_loop: std::cell::OnceCell<Vec<c64>> = std::cell::OnceCell::new();
    let hidden_at = |c: c64, r: f64| -> usize {
        let ev = closed_loop.get_or_init(|| {
            feedback_loop(&plant.state_space(), &comp.state_space())
                .ok()
                .and_then(|cl| poles(&cl.a).ok())
                .unwrap_or_default()
        });
        ev.iter().filter(|l| (**l - c).norm() <= r).count()
    };
    let clusters = axis_clusters(&lp, &all, delta, w_ref, opts, &mut samples, &mut min_abs, &hidden_at)?;
    let inside = |l: &c64| {
        clusters.iter().any(|c| {
            (*l - c64::new(0.0, c.omega_rad_per_s)).norm() < c.radius
                || (*l - c64::new(0.0, -c.omega_rad_per_s)).norm() < c.radius
        })
    };
    let open_loop_unstable_poles = all.iter().filter(|l| l.re > 0.0 && !inside(l)).count();
    let indentations: Vec<(f64, f64)> = clusters.iter().map(|c| (c.omega_rad_per_s, c.radius)).collect();
    // Radius of the arc.
    let mut radius = 10.0 * pole_scale.max(1.0);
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
                "σ_max[K(s)G(s)] does not fall below 1/2 on any arc |s| = R up to {}: the loop is not strictly proper",
                short(radius, 3)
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
    let mut total = 0.0f64;
    let mut by_piece = [0.0f64; 3];
    let mut upper: Vec<ContourSample> = Vec::new();
    for piece in &pieces {
        let d = certified_arg(&lp, piece, opts, &mut samples, &mut min_abs, Some(&mut upper), total)?;
        total += d;
        by_piece[match piece.kind {
            Piece::Indentation => 1,
            Piece::Axis => 0,
            Piece::Arc => 2,
        }] += d;
    }
    let n_real = total / PI;
    let encirclements = n_real.round();
    if (n_real - encirclements).abs() > 1e-6 {
        return Err(ControlError::NotCertified(format!(
            "the change of argument over the upper half, {} π, is not a multiple of π",
            short(n_real, 6)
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
        axis_clusters: clusters,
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

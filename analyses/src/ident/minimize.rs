//! Minimisation of the expected likelihood: the report's two-step procedure.
//!
//! # Purpose
//! $\hat\alpha_* = \arg\min_\alpha J(\alpha)$ (Step 1 of the exact analysis), the bias
//! $\hat\alpha_* - \alpha_*$ (Step 2) and the covariance $[\nabla^2 J(\hat\alpha_*)]^{-1}/T_{ID}$
//! (Step 3).
//!
//! # Method
//! 1. Each frequency parameter $\omega_i^2$ in turn by the modified gradient method (5-28):
//!    $\alpha^{j+1} = \alpha^j - \varepsilon^j\nabla J$, with $\varepsilon^j = 1.3\varepsilon^{j-1}$
//!    while the gradient keeps its sign and $0.2\varepsilon^{j-1}$ when it changes. The
//!    valleys of $J$ in frequency are narrow (width ≈ $2\zeta\omega^2$, Fig. 5-3), which is
//!    why the report treats them first and separately.
//! 2. All parameters by Newton–Raphson (5-29) with the Jacobi-scaled Hessian. Safeguards
//!    the report does not need from true starting values but a user's model may: a step
//!    that does not decrease $J$ is halved (up to 30 times), and an indefinite Hessian is
//!    regularised by adding $\lambda\,\mathrm{diag}(H)$ (Levenberg), $\lambda$ growing ×10.
//!    A parameter with an open lower bound ([`Criterion::floor`]: a record's
//!    $2\zeta\omega > 0$, whose minimum can lie past the stability boundary) stays on or
//!    above a floor just inside it: a step that would cross the floor is shortened to end
//!    on it, and the parameter is then held there while its gradient points out, the
//!    steps going on over the others (an active-set Newton method). The frequency of a
//!    mode whose damping ends on the boundary is so still minimised.
//!
//! # Tolerances
//! NR stops when every Hessian-scaled step $|\Delta\alpha_p|\sqrt{H_{pp}}$ is below `step_tol`
//! $\sqrt{J_\text{scale}}$ ($J_\text{scale} = \tfrac12\lVert G_*\rVert^2$), when no step along the
//! Newton direction decreases $J$, or when the steps stagnate at the rounding floor of the
//! gradient (scaled step below $10^{-6}\sqrt{J_\text{scale}}$, not shrinking, $J$ unchanged to
//! $10^{-14}J_\text{scale}$), or when the Newton step is below $10^{-12}$ of every parameter.
//! A full step that leaves $J$ unchanged is taken; a shortened one must decrease $J$.
//! Failing within `max_nr` iterations is an [`IdentError::NoConvergence`] (or, with
//! `accept_at_limit`, the last iterate). `J_scale` is the criterion's
//! ([`Criterion::scale`]): $\tfrac12\lVert G_*\rVert^2$ for the expected likelihood, $m/N$ for a
//! record ([`crate::mle::criterion`]).

use super::IdentError;
use super::ParamKind;
use super::exact::{ExpectedLikelihood, spd_inverse};
use faer::Mat;
use serde::Serialize;

/// What [`two_step`] minimises: the expected likelihood of the exact analysis
/// ([`ExpectedLikelihood`]) or the likelihood of a record ([`crate::mle`]).
pub trait Criterion {
    /// Number of parameters.
    fn n_params(&self) -> usize;
    /// Whether parameter `p` is a frequency $\omega_i^2$ (Step 1 treats those).
    fn is_frequency(&self, p: usize) -> bool;
    /// $J(\alpha)$ ($+\infty$ outside the domain).
    fn value(&self, alpha: &[f64]) -> f64;
    /// $J$, $\nabla J$ and (when asked) $\nabla^2 J$.
    fn evaluate(&self, alpha: &[f64], hessian: bool) -> super::exact::Evaluation;
    /// The scale $J_\text{scale}$ of the stopping rules.
    fn scale(&self) -> f64;
    /// The floor of parameter $p$ at $\alpha$, if it has one: a value just inside an open
    /// lower bound ($J = +\infty$ at and below the bound). A record's likelihood has one
    /// for $2\zeta\omega > 0$, as its minimum may lie beyond the stability boundary;
    /// Newton–Raphson then holds the parameter on the floor and goes on minimising over
    /// the others. The floor must be positive where the bound is 0.
    fn floor(&self, _alpha: &[f64], _p: usize) -> Option<f64> {
        None
    }
    /// The half-power half-width of frequency parameter $p$'s valley at $\alpha$, in its
    /// own units ($2\zeta\omega^2 = a_1\sqrt{a_0}$ for $a_0 = \omega^2$), if the criterion
    /// knows it ([`MinimizeOptions::gradient_exit`]).
    fn valley_width(&self, _alpha: &[f64], _p: usize) -> Option<f64> {
        None
    }
    /// $\partial J/\partial\alpha_p$ and $\partial^2J/\partial\alpha_p^2$ alone (Step 1); by default
    /// from the full evaluation.
    fn partial(&self, alpha: &[f64], p: usize, curvature: bool) -> (f64, f64) {
        let ev = self.evaluate(alpha, curvature);
        (ev.gradient[p], ev.hessian.map_or(0.0, |h| h[(p, p)]))
    }
}

impl Criterion for ExpectedLikelihood {
    fn n_params(&self) -> usize {
        self.params().len()
    }
    fn is_frequency(&self, p: usize) -> bool {
        self.params()[p].kind == ParamKind::Omega2
    }
    fn value(&self, alpha: &[f64]) -> f64 {
        ExpectedLikelihood::value(self, alpha)
    }
    fn evaluate(&self, alpha: &[f64], hessian: bool) -> super::exact::Evaluation {
        ExpectedLikelihood::evaluate(self, alpha, hessian)
    }
    fn scale(&self) -> f64 {
        ExpectedLikelihood::scale(self)
    }
}

/// One iterate of [`two_step`], for the iteration timeline of a recording.
#[derive(Debug, Clone, Serialize)]
pub struct Iterate {
    /// `gradient` (Step 1, 5-28) or `newton` (Step 2, 5-29).
    pub stage: &'static str,
    /// $J$ after the iteration.
    pub value: f64,
    /// $\alpha$ after the iteration.
    pub alpha: Vec<f64>,
}

/// Options of [`two_step`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MinimizeOptions {
    /// Modified-gradient iterations per frequency (0 skips Step 1).
    pub gradient_iters: usize,
    /// Maximum Newton–Raphson iterations.
    pub max_nr: usize,
    /// Convergence threshold on the Hessian-scaled step, relative to the parameter's
    /// own 1σ-per-unit-time scale: $|\Delta\alpha_p|\sqrt{H_{pp}} < $ `step_tol`.
    pub step_tol: f64,
    /// Return the last iterate (with `nr_iterations == max_nr`) instead of an error when
    /// Newton–Raphson has not stopped within `max_nr` iterations.
    pub accept_at_limit: bool,
    /// End Step 1 of a frequency once its Newton step is below this fraction of the
    /// frequency's valley width ($H_{pp} > 0$ and $|g_p/H_{pp}| \le f\,w_p$,
    /// [`Criterion::valley_width`]): the frequency is then well inside its valley, where
    /// Newton–Raphson converges in a few steps, and further modified-gradient steps only
    /// refine what Step 2 does anyway. (Measured against the width, not against the
    /// local σ: far from a valley the likelihood is flat, and a small gradient over a
    /// small curvature there is no sign of a minimum.) `None`, or a criterion without
    /// widths: Step 1 runs to its own convergence (the exact analysis's figures).
    pub gradient_exit: Option<f64>,
}

impl Default for MinimizeOptions {
    fn default() -> Self {
        MinimizeOptions {
            gradient_iters: 40,
            max_nr: 60,
            step_tol: 1e-9,
            accept_at_limit: false,
            gradient_exit: None,
        }
    }
}

/// Result of the minimisation.
#[derive(Debug, Clone)]
pub struct Minimum {
    /// $\hat\alpha_*$.
    pub alpha: Vec<f64>,
    /// $J(\hat\alpha_*)$.
    pub value: f64,
    /// $J$ at the start.
    pub value_start: f64,
    /// $\nabla^2 J(\hat\alpha_*)$.
    pub hessian: Mat<f64>,
    /// $[\nabla^2 J(\hat\alpha_*)]^{-1}$ (covariance × $T_{ID}$).
    pub inverse_hessian: Mat<f64>,
    /// Condition number of the Jacobi-scaled Hessian.
    pub condition: f64,
    /// Modified-gradient iterations used (all frequencies).
    pub gradient_iterations: usize,
    /// Newton–Raphson iterations used.
    pub nr_iterations: usize,
    /// Largest final scaled gradient $|g_p|/\sqrt{H_{pp}}$.
    pub scaled_gradient: f64,
    /// Every iterate (the start first).
    pub history: Vec<Iterate>,
}

/// Step 1 + Step 2 from `alpha0`.
pub fn two_step<C: Criterion + ?Sized>(lik: &C, alpha0: &[f64], opts: &MinimizeOptions) -> Result<Minimum, IdentError> {
    let mut alpha = alpha0.to_vec();
    let value_start = lik.value(&alpha);
    let mut history = vec![Iterate {
        stage: "start",
        value: value_start,
        alpha: alpha.clone(),
    }];
    let mut gradient_iterations = 0;
    // Step 1: modified gradient on each ω² separately.
    if opts.gradient_iters > 0 {
        let freq: Vec<usize> = (0..lik.n_params()).filter(|&p| lik.is_frequency(p)).collect();
        for &p in &freq {
            let (mut g_prev, h) = lik.partial(&alpha, p, true);
            if g_prev == 0.0 {
                continue;
            }
            // First step: a Newton step if the curvature is positive, else move by 1 % of
            // the half-power width ζω² (≈ a1·√a0/2) downhill.
            let a0 = alpha[p];
            let width = 0.01 * a0.abs().max(f64::MIN_POSITIVE);
            let mut eps = if h > 0.0 { 1.0 / h } else { width / g_prev.abs() };
            let mut best = (lik.value(&alpha), alpha[p]);
            for _ in 0..opts.gradient_iters {
                gradient_iterations += 1;
                let trial = alpha[p] - eps * g_prev;
                if trial.is_nan() || trial <= 0.0 {
                    eps *= 0.2;
                    continue;
                }
                alpha[p] = trial;
                let v = lik.value(&alpha);
                if v < best.0 {
                    best = (v, trial);
                }
                let exit = opts.gradient_exit.zip(lik.valley_width(&alpha, p));
                let (g, h) = lik.partial(&alpha, p, exit.is_some());
                if let Some((f, w)) = exit
                    && v <= best.0
                    && h > 0.0
                    && (g / h).abs() <= f * w
                {
                    break;
                }
                eps *= if g * g_prev > 0.0 { 1.3 } else { 0.2 };
                g_prev = g;
                if g == 0.0 || (eps * g).abs() <= 1e-14 * alpha[p].abs() {
                    break;
                }
            }
            alpha[p] = best.1;
            history.push(Iterate {
                stage: "gradient",
                value: best.0,
                alpha: alpha.clone(),
            });
        }
    }
    // Step 2: Newton–Raphson on the whole vector.
    let n = alpha.len();
    // Bounded parameters stay on or above their floor; one within twice its floor whose
    // gradient points out of the domain is held there, and the Newton step is taken over
    // the others (active set; Bertsekas 1982, projected Newton).
    let floors = |a: &[f64]| -> Vec<Option<f64>> { (0..n).map(|p| lik.floor(a, p)).collect() };
    let mut value = lik.value(&alpha);
    let mut prev_step = f64::INFINITY;
    let mut last_change = f64::INFINITY;
    for it in 0..opts.max_nr {
        let ev = lik.evaluate(&alpha, true);
        let h = ev.hessian.expect("requested");
        let g = &ev.gradient;
        let floor = floors(&alpha);
        let on_floor = |p: usize| floor[p].is_some_and(|lo| alpha[p] <= 2.0 * lo);
        let scale: Vec<f64> = (0..n).map(|p| h[(p, p)].abs().sqrt().max(f64::MIN_POSITIVE)).collect();
        // Newton direction over the parameters not held, with Levenberg regularisation if
        // needed; a held parameter moves onto its floor.
        let newton = |held: &[bool]| -> Result<Vec<f64>, IdentError> {
            let mut lambda = 0.0;
            loop {
                let hr = Mat::<f64>::from_fn(n, n, |i, j| {
                    if held[i] || held[j] {
                        if i == j { 1.0 } else { 0.0 }
                    } else {
                        h[(i, j)] + if i == j { lambda * h[(i, i)].abs() } else { 0.0 }
                    }
                });
                match spd_inverse(&hr) {
                    Ok((inv, _)) => {
                        return Ok((0..n)
                            .map(|i| match floor[i] {
                                Some(lo) if held[i] => lo - alpha[i],
                                _ => -(0..n).filter(|&j| !held[j]).map(|j| inv[(i, j)] * g[j]).sum::<f64>(),
                            })
                            .collect());
                    }
                    Err(_) if lambda < 1e8 => lambda = if lambda == 0.0 { 1e-6 } else { lambda * 10.0 },
                    Err(e) => return Err(e),
                }
            }
        };
        // Held: on the floor with the gradient pointing out (a positive multiplier), and
        // then any other on its floor that the step would take out (blocking at t = 0).
        let mut held: Vec<bool> = (0..n).map(|p| on_floor(p) && g[p] > 0.0).collect();
        let mut step = newton(&held)?;
        while let Some(p) = (0..n).find(|&p| !held[p] && on_floor(p) && step[p] < 0.0) {
            held[p] = true;
            step = newton(&held)?;
        }
        let scaled_grad = (0..n)
            .filter(|&p| !held[p])
            .map(|p| g[p].abs() / scale[p])
            .fold(0.0, f64::max);
        // Converged when every Hessian-scaled step is below `step_tol` of √J_scale (the step
        // then changes J by less than step_tol²·J_scale; at the minimum the step computed from
        // a rounding-level gradient is O(u)·√J_scale).
        let scaled_step = (0..n).map(|p| step[p].abs() * scale[p]).fold(0.0, f64::max);
        let j_scale = lik.scale();
        // Stagnation at the rounding floor of the gradient: a small step (< 1e-6·√J_scale)
        // that no longer shrinks and no longer changes J.
        let stagnant =
            scaled_step < 1e-6 * j_scale.sqrt() && scaled_step >= 0.5 * prev_step && last_change <= 1e-14 * j_scale;
        // A step below 1e-12 of every parameter moves nothing but rounding.
        let relative_step = (0..n)
            .map(|p| step[p].abs() / alpha[p].abs().max(f64::MIN_POSITIVE))
            .fold(0.0, f64::max);
        if scaled_step < opts.step_tol * j_scale.sqrt() || scaled_grad == 0.0 || stagnant || relative_step < 1e-12 {
            return finish(
                lik,
                alpha,
                value,
                value_start,
                gradient_iterations,
                it,
                scaled_grad,
                history,
            );
        }
        prev_step = scaled_step;
        // Backtracking: accept the first step that decreases J (or the full step at equal J),
        // starting from the full step or, if shorter, the step onto the first floor met
        // (the direction is kept, not bent along the bound).
        let mut t = (0..n)
            .filter_map(|p| match floor[p] {
                Some(lo) if !held[p] && step[p] < 0.0 => Some((lo - alpha[p]) / step[p]),
                _ => None,
            })
            .fold(1.0, f64::min)
            .max(0.0);
        let mut accepted = false;
        for _ in 0..30 {
            let mut trial: Vec<f64> = (0..n).map(|p| alpha[p] + t * step[p]).collect();
            for (x, lo) in trial.iter_mut().zip(&floor) {
                if let Some(lo) = lo {
                    *x = x.max(*lo);
                }
            }
            let v = lik.value(&trial);
            // A full step that leaves J unchanged is taken (the quadratic end game at the
            // rounding level of J); a shortened step must decrease J, or nothing moves but
            // rounding and the search ends below.
            if v.is_finite() && (v < value || (v == value && t == 1.0)) {
                alpha = trial;
                last_change = value - v;
                value = v;
                accepted = true;
                history.push(Iterate {
                    stage: "newton",
                    value,
                    alpha: alpha.clone(),
                });
                break;
            }
            t *= 0.5;
        }
        if !accepted {
            // J cannot be decreased along the Newton direction: at the minimum to rounding.
            return finish(
                lik,
                alpha,
                value,
                value_start,
                gradient_iterations,
                it,
                scaled_grad,
                history,
            );
        }
    }
    if opts.accept_at_limit {
        let g = lik.evaluate(&alpha, false).gradient;
        return finish(
            lik,
            alpha,
            value,
            value_start,
            gradient_iterations,
            opts.max_nr,
            g.iter().map(|x| x.abs()).fold(0.0, f64::max),
            history,
        );
    }
    Err(IdentError::NoConvergence(format!(
        "Newton–Raphson did not converge in {} iterations (J = {value:.6e})",
        opts.max_nr
    )))
}

#[allow(clippy::too_many_arguments)]
fn finish<C: Criterion + ?Sized>(
    lik: &C,
    alpha: Vec<f64>,
    value: f64,
    value_start: f64,
    gradient_iterations: usize,
    nr_iterations: usize,
    scaled_gradient: f64,
    history: Vec<Iterate>,
) -> Result<Minimum, IdentError> {
    let h = lik.evaluate(&alpha, true).hessian.expect("requested");
    let (inv, condition) = spd_inverse(&h)?;
    Ok(Minimum {
        alpha,
        value,
        value_start,
        hessian: h,
        inverse_hessian: inv,
        condition,
        gradient_iterations,
        nr_iterations,
        scaled_gradient,
        history,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ident::exact::Evaluation;

    /// $J = \tfrac12 (\alpha - c)^T H (\alpha - c)$ on $\alpha_1 > 0$, with $c_1 < 0$: the
    /// minimum lies past the bound, as a damping estimate's can.
    struct Quadratic {
        h: [[f64; 2]; 2],
        c: [f64; 2],
        floor: f64,
    }

    impl Criterion for Quadratic {
        fn n_params(&self) -> usize {
            2
        }
        fn is_frequency(&self, _p: usize) -> bool {
            false
        }
        fn value(&self, a: &[f64]) -> f64 {
            self.evaluate(a, false).value
        }
        fn evaluate(&self, a: &[f64], hessian: bool) -> Evaluation {
            if a[1] <= 0.0 {
                return Evaluation {
                    value: f64::INFINITY,
                    gradient: vec![0.0; 2],
                    hessian: hessian.then(|| Mat::identity(2, 2)),
                };
            }
            let d = [a[0] - self.c[0], a[1] - self.c[1]];
            let g: Vec<f64> = (0..2).map(|i| self.h[i][0] * d[0] + self.h[i][1] * d[1]).collect();
            Evaluation {
                value: 0.5 * (d[0] * g[0] + d[1] * g[1]),
                gradient: g,
                hessian: hessian.then(|| Mat::from_fn(2, 2, |i, j| self.h[i][j])),
            }
        }
        fn scale(&self) -> f64 {
            1.0
        }
        fn floor(&self, _a: &[f64], p: usize) -> Option<f64> {
            (p == 1).then_some(self.floor)
        }
    }

    /// The bounded minimum: $\alpha_1$ on its floor $f$ and $\alpha_0 = c_0 - (H_{01}/H_{00})
    /// (f - c_1)$, to rounding ($10\,u$ relative), from starts on either side of the
    /// unconstrained valley (with no floor, the steps are halved towards the bound and stop
    /// short of it: this test then fails).
    #[test]
    fn a_minimum_past_the_bound_is_held_on_the_floor_and_the_rest_minimised() {
        let q = Quadratic {
            h: [[2.0, 1.2], [1.2, 1.0]],
            c: [1.0, -0.5],
            floor: 1e-9,
        };
        let expect = q.c[0] - q.h[0][1] / q.h[0][0] * (q.floor - q.c[1]);
        for start in [[3.0, 2.0], [-2.0, 0.5], [0.2, 1e-6]] {
            let m = two_step(&q, &start, &MinimizeOptions::default()).unwrap();
            assert_eq!(m.alpha[1], q.floor, "start {start:?}");
            assert!(
                (m.alpha[0] - expect).abs() <= 10.0 * f64::EPSILON * expect.abs(),
                "start {start:?}: {} against {expect}",
                m.alpha[0]
            );
            // The multiplier is positive: J rises into the domain.
            assert!(q.evaluate(&m.alpha, false).gradient[1] > 0.0);
        }
    }

    /// Without a binding bound the floor changes nothing: the unconstrained minimum.
    #[test]
    fn an_interior_minimum_is_unaffected_by_the_floor() {
        let q = Quadratic {
            h: [[2.0, 1.2], [1.2, 1.0]],
            c: [1.0, 0.5],
            floor: 1e-9,
        };
        let m = two_step(&q, &[3.0, 2.0], &MinimizeOptions::default()).unwrap();
        for p in 0..2 {
            assert!((m.alpha[p] - q.c[p]).abs() <= 10.0 * f64::EPSILON, "{:?}", m.alpha);
        }
    }
}

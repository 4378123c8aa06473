//! Issue 14 acceptance on seeded data: Monte-Carlo checks of the predictions.
//! Tolerances come from the Monte-Carlo standard errors (stated per test).

use acoss_analyses::ident::ParamKind;
use acoss_analyses::ident::exact::{ExactOptions, ExpectedLikelihood};
use acoss_analyses::ident::minimize::{MinimizeOptions, two_step};
use acoss_analyses::model::ModalModel;
use acoss_analyses::studies::records::{add_one_mode, monte_carlo_advanced, monte_carlo_roll, roll_axis};

fn baseline() -> ModalModel {
    ModalModel::from_toml_str(acoss_assets::ACOSS2_BASELINE.text).unwrap()
}
fn advanced() -> ModalModel {
    ModalModel::from_toml_str(acoss_assets::ACOSS2_ADVANCED.text).unwrap()
}

/// Baseline roll axis (7-mode truth, 1-mode model at mode 9, 200 Hz, W = 0.01 U₁,
/// U₁ = 4e-2, R₁ = 1e-14, 300 s), 50 seeds: the Monte-Carlo mean of ω̂, ζ̂ against the
/// expected-likelihood minimum of Fig. 4-6 (no filter) and Fig. 4-5 (filter), in standard
/// errors of the mean (a correct estimator is within 3 SE with probability 0.997).
///
/// The records start at rest, so the filter is the exact one for them: time-varying from
/// P₀ = 0 until it is the steady-state filter (`Filter::Kalman { from_rest: true }`). For
/// comparison the steady-state filter from the first sample is run too.
///
/// Observed (seeds 1..50), (mean − minimum)/SE for ω, ζ:
/// - no filter, 300 s: −1.02, −0.86 (4 runs at ζ̂ → 0);
/// - filter from rest, 300 s: −1.09, −2.21 (4 at ζ̂ → 0);
/// - steady-state filter, 300 s: −1.28, −3.70 (5 at ζ̂ → 0). It misses 3 SE: the filter's
///   covariance takes the whole 300 s record to grow to its steady state (after 300 s it
///   is still 1.4e-4 relative from it: the mode's 1/ζω is 100 s and the process noise is
///   weak), so the steady-state filter under-weights the start of a record from rest. The
///   boundary runs are the records' own minima (next test): it is the likelihood, not the
///   search;
/// - steady-state filter, 1200 s: −2.03, −0.35 (none at the boundary): on a long record
///   the start matters less (measured −1.87, −0.02 with the filter from rest there).
///
/// The spread (std ζ̂ ≈ 50 % of ζ at 300 s) is far wider than I*'s curvature predicts
/// (the residual holds six unmodelled modes), so the test is on the means. It asserts
/// 3 SE for everything except the steady-state filter's ζ, bounded at 5 SE.
#[test]
fn roll_axis_means_equal_the_expected_likelihood_minima() {
    let (_, checks) = monte_carlo_roll(&baseline(), 50, 1, &|| {}).unwrap();
    assert_eq!(checks.len(), 4);
    let (oe, kf, steady, long) = (&checks[0], &checks[1], &checks[2], &checks[3]);
    assert_eq!((oe.runs, kf.runs, steady.runs, long.runs), (50, 50, 50, 50));
    for (c, bound_zeta) in [(oe, 3.0), (kf, 3.0), (steady, 5.0), (long, 3.0)] {
        eprintln!(
            "{}: {:?}, {} at the boundary",
            c.filter, c.deviation_in_se, c.at_boundary
        );
        assert!(
            c.deviation_in_se.0.abs() <= 3.0,
            "{}: {:?}",
            c.filter,
            c.deviation_in_se
        );
        assert!(
            c.deviation_in_se.1.abs() <= bound_zeta,
            "{}: {:?}",
            c.filter,
            c.deviation_in_se
        );
    }
    assert_eq!(long.at_boundary, 0);
    assert_eq!(long.duration_s, 1200.0);
    // The two minima differ as Figs 4-5/4-6 say: the filter biases ζ low (−7.5 %).
    assert!(kf.el_minimum.1 < oe.el_minimum.1);
}

/// The runs of the roll-axis Monte Carlo whose damping ends on the stability boundary
/// (steady-state filter, 300 s: seeds 3, 23, 25, 37, 40 of 1..50) are the record's own maximum-
/// likelihood estimates, not a failure of the search: on a grid over ω 1.85 … 2.20 rad/s
/// (0.0025 apart) and ζ 0 … 0.03 no point has a lower I (observed: the grid minimum is
/// 0.002 … 0.84 above, N·ΔI), and the truth (ω = 1.9936, ζ = 0.005) is 50–150 above (N·ΔI, a
/// log-likelihood ratio; a correct model and a 2-parameter estimate would make it ≈ 1).
/// The cause of the steady-state filter's low mean is its likelihood, which under-weights
/// the start of a record from rest (above). Also a check of the active-set Newton step: with the damping
/// held on its floor the frequency is still minimised (before it, seed 40 stopped 3.1
/// N·ΔI above the grid minimum).
#[test]
fn boundary_runs_are_the_records_own_minima() {
    use acoss_analyses::ident::exact::FreeKind;
    use acoss_analyses::likelihood::KalmanSetup;
    use acoss_analyses::mle::criterion::{DataCriterion, Filter};
    use acoss_analyses::mle::experiment::{Design, simulate};
    use acoss_analyses::mle::layout::Layout;
    use acoss_analyses::mle::procedure::{IdentifyOptions, identify};
    use acoss_analyses::model::OutputKind;
    use acoss_analyses::section3::TestSignal;
    let truth = roll_axis(&baseline());
    let start = truth.with_modes(&[9]);
    let design = Design::report(TestSignal::Ts1, OutputKind::Position);
    let free = vec![FreeKind::Omega2, FreeKind::TwoZetaOmega];
    let opts = IdentifyOptions {
        filter: Filter::Kalman {
            w0: KalmanSetup::report().w0_filter,
            from_rest: false,
        },
        r0: Some(design.r0),
        free: Some(free.clone()),
        ..IdentifyOptions::output_error()
    };
    for seed in [3, 23, 25, 37, 40] {
        let exp = simulate(&truth, &Design { seed, ..design.clone() }).unwrap();
        let id = identify(&exp, &start, &opts).unwrap();
        let w = id.estimate[0].sqrt();
        let z = id.estimate[1] / (2.0 * w);
        assert!(z < 1e-6, "seed {seed}: ζ = {z}");
        let lay = Layout::new(&start, Some(&free), None).unwrap();
        let crit = DataCriterion::new(lay, &exp, vec![design.r0 / exp.sample_time_s; exp.n_out], opts.filter).unwrap();
        let n = exp.n_samples() as f64;
        let at = |w: f64, z: f64| n * (crit.value_at(&[w * w, 2.0 * z * w]) - id.value);
        let mut lowest = f64::INFINITY;
        for k in 0..=140 {
            let w = 1.85 + 0.0025 * k as f64;
            for z in [1e-9, 5e-4, 1e-3, 2e-3, 3e-3, 5e-3, 8e-3, 0.015, 0.03] {
                lowest = lowest.min(at(w, z));
            }
        }
        let truth_gap = at(1.9936, 0.005);
        eprintln!("seed {seed}: ω {w}, grid {lowest}, truth {truth_gap}");
        assert!(lowest > -0.05, "seed {seed}: a grid point {lowest} below the estimate");
        assert!(truth_gap > 20.0, "seed {seed}: truth only {truth_gap} above");
    }
}

/// `acoss2-advanced`, first 10 modes, TS2 and rate sensors, 300 s, 50 seeds: the empirical
/// standard deviation of every parameter whose predicted relative error is below 10 %
/// against (a) the exact analysis (Table 6-4's method with the Section 5 substitutions),
/// (b) the exact analysis extended to the sampled finite record from rest
/// (`predict_record`, the expected Fisher information E[F]), (c) the same with the
/// record-to-record variation of the information (`information_spread`: E[F⁻¹] over 50
/// test signals drawn apart from the Monte Carlo's, at the truth), and (d) the runs' own
/// (N∇²I)⁻¹ at their estimates (root mean square).
///
/// A standard deviation from 50 runs has a sampling error of 1/√98 ≈ 10 %: [0.8, 1.25]
/// is about ±2 of those, so ~5 % of correctly predicted parameters fall outside by chance.
/// Observed (seeds 1..50, 55 parameters checked): (a) 45 inside, outside mode 9 ω² (2.36),
/// 2ζω (1.50), c₃ (0.75), mode 10 ω² (2.28), 2ζω (1.65), mode 14 ω² (1.63), mode 17 ω²
/// (1.35), 2ζω (1.32), b₁ (1.28), mode 26 ω² (1.26); (b) 47 inside (mode 9 ω² 1.69,
/// mode 10 ω² 1.67: the finite record and the coupling of the close pair 9/10 explain a
/// third of (a)'s excess); (c) all 55 inside (0.82–1.24): modes 9 and 10 have
/// 1/ζω = 100 s, a third of the record, so one record's information about their frequency
/// varies by 0.6–2.5× in σ and the spread is E[F⁻¹] > E[F]⁻¹ (Jensen); (d) 54 inside.
#[test]
fn advanced_monte_carlo_matches_the_exact_analysis() {
    let (_, cmp) = monte_carlo_advanced(&advanced(), 50, 1, &|| {}).unwrap();
    let checked: Vec<_> = cmp.iter().filter(|c| c.checked).collect();
    assert!(checked.len() >= 40, "{} checked", checked.len());
    let inside = |f: &dyn Fn(&&&acoss_analyses::studies::records::Comparison) -> bool| checked.iter().filter(f).count();
    let fisher = inside(&|c| (0.8..=1.25).contains(&c.ratio_fisher));
    let exact = inside(&|c| (0.8..=1.25).contains(&c.ratio));
    let record = inside(&|c| (0.8..=1.25).contains(&c.ratio_record));
    let spread = inside(&|c| (0.8..=1.25).contains(&c.ratio_spread));
    for c in &checked {
        eprintln!(
            "{:<22} exact {:.3} record {:.3} spread {:.3} own {:.3}",
            c.parameter, c.ratio, c.ratio_record, c.ratio_spread, c.ratio_fisher
        );
    }
    eprintln!(
        "exact {exact}, record {record}, spread {spread}, own {fisher} of {}",
        checked.len()
    );
    assert_eq!(
        spread,
        checked.len(),
        "with the record-to-record variation: {spread} of {}",
        checked.len()
    );
    assert!(
        record >= exact,
        "the finite record predicts at least as many as the stationary analysis"
    );
    assert!(
        fisher as f64 >= 0.9 * checked.len() as f64,
        "Fisher: {fisher} of {}",
        checked.len()
    );
    assert!(
        exact as f64 >= 0.75 * checked.len() as f64,
        "exact analysis: {exact} of {}",
        checked.len()
    );
    // Damping and influence parameters follow the exact analysis except near the close pair.
    for c in &checked {
        assert!(c.ratio > 0.5 && c.ratio < 3.0, "{}: {}", c.parameter, c.ratio);
        assert!(c.bias_in_se.abs() < 4.0, "{}: bias {} SE", c.parameter, c.bias_in_se);
    }
}

/// Add one mode at a time (Fig. 6-3) on a TS1/position record of the first 10 advanced
/// modes: I falls with every added group and levels off, the final I equals all modes at
/// once to 1e-4, and every estimate agrees with all at once within one σ of the
/// all-at-once estimate (the report: "essentially the same results"). Modes closer than
/// 10 × (5-40)'s bound are added together (the report's "two or three modes would have to
/// be added at one time"): 9+10 (5 % apart), 14+15 (6 %), 22+23+24 (6 %, 7 %) — observed
/// 70 of 70 within 1 σ, the largest 0.43 σ. Strictly one at a time the close pair fails:
/// observed 55 of 70, up to 270 σ (mode 9's c₃), all in modes 9, 10, 14 — mode 9 is
/// estimated before its neighbour is in the model. The test asserts both.
#[test]
fn add_one_mode_lowers_i_with_every_mode() {
    let (_, chk) = add_one_mode(&advanced()).unwrap();
    let (add, all) = (&chk.add, &chk.all);
    let v: Vec<f64> = add.stages.iter().map(|s| s.value).collect();
    let labels: Vec<&str> = add.stages.iter().map(|s| s.label.as_str()).collect();
    assert_eq!(
        labels,
        [
            "order 2: modes 9, 10 added together",
            "order 4: modes 14, 15 added together",
            "order 5: mode 17 added",
            "order 6: mode 21 added",
            "order 9: modes 22, 23, 24 added together",
            "order 10: mode 26 added"
        ]
    );
    assert!(v.windows(2).all(|w| w[1] < w[0]), "{v:?}");
    assert!(
        (add.value - all.value).abs() <= 1e-4 * all.value.abs(),
        "{} vs {}",
        add.value,
        all.value
    );
    assert_eq!(chk.diffs.len(), 70);
    for (p, d) in chk.diffs.iter().enumerate() {
        assert!(*d <= 1.0, "{:?}: {d} σ", add.ids[p]);
    }
    let within = chk.strict_diffs.iter().filter(|d| **d <= 1.0).count();
    assert!(within >= 50, "strictly one at a time: {within} of 70 within 1 σ");
    for (p, d) in chk.strict_diffs.iter().enumerate() {
        if *d > 1.0 {
            assert!([9, 10, 14].contains(&add.ids[p].mode), "{:?}: {d} σ", add.ids[p]);
        }
    }
}

/// The report's claim after (5-29): the two-step procedure converges from ½ to 2 times
/// the true frequency. The report made it for the exact analysis ("numerical results
/// obtained using the exact identification analysis software"), so this is on the expected
/// likelihood I* of the roll axis.
///
/// (a) The roll-axis case of the Monte-Carlo check above (1-mode model at mode 9 against
/// the 7-mode truth, ω² and 2ζω identified, output error; uncorrelated process noise only
/// adds a constant to I* there, (5-34) with ε = 0): from every start 0.5 … 2.0 it ends on
/// the I* minimum ω = 1.99364 rad/s, ζ = 0.005 (to 1e-8). Observed path: Step 1 alone ends
/// in the falling tail beyond the valley (4.8–6.8 rad/s from 0.5, 0.6, 0.8 … 2.0, as
/// (5-32b) predicts for a start more than 4ζ^{2/3} above it), and Newton–Raphson with the
/// damping free widens the mode (ζ up to 0.027, five times the truth) until the valley is
/// reached, then narrows it again: 6–50 iterations.
///
/// (b) The model = truth (7 modes, all parameters free) with mode 9 started off: only
/// ±5 % converges (0.95, 1.05 → 1.9936 rad/s); from 0.5, 0.6, 0.8, 1.1, 2.0 mode 9 ends
/// in mode 22's valley and from 0.7, 0.9, 1.25, 1.5 Newton–Raphson does not stop in 60
/// iterations. With the other six modes present mode 9 has no room to widen without
/// spoiling the fit of mode 10 next to it (5 % above). The test asserts (a) and the ±5 %
/// of (b); the finding is in the README.
#[test]
fn convergence_of_the_two_step_procedure_on_the_expected_likelihood() {
    use acoss_analyses::ident::exact::FreeKind;
    let truth = roll_axis(&baseline());
    // (a) 1-mode model, ω² and 2ζω.
    let opts = ExactOptions {
        free: Some(vec![FreeKind::Omega2, FreeKind::TwoZetaOmega]),
        ..ExactOptions::position(4e-2, 1e-14)
    };
    let reference = {
        let start = truth.with_modes(&[9]);
        let lik = ExpectedLikelihood::new(&truth, &start, &opts).unwrap();
        two_step(&lik, &lik.initial_alpha(), &MinimizeOptions::default()).unwrap()
    };
    let (w_ref, z_ref) = (
        reference.alpha[0].sqrt(),
        reference.alpha[1] / (2.0 * reference.alpha[0].sqrt()),
    );
    assert!(
        (w_ref / 1.9936 - 1.0).abs() < 1e-4 && (z_ref / 0.005 - 1.0).abs() < 1e-2,
        "{w_ref} {z_ref}"
    );
    for f in [0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.05, 1.1, 1.25, 1.5, 1.75, 2.0] {
        let mut start = truth.with_modes(&[9]);
        start.modes[0].omega_rad_per_s *= f;
        let lik = ExpectedLikelihood::new(&truth, &start, &opts).unwrap();
        let m = two_step(&lik, &lik.initial_alpha(), &MinimizeOptions::default()).unwrap();
        let w = m.alpha[0].sqrt();
        let z = m.alpha[1] / (2.0 * w);
        assert!(
            (w / w_ref - 1.0).abs() < 1e-8 && (z / z_ref - 1.0).abs() < 1e-6,
            "f = {f}: ω = {w}, ζ = {z}"
        );
    }
    // (b) model = truth, all parameters: ±5 %.
    for f in [0.95, 1.05] {
        let mut start = truth.clone();
        start.modes.iter_mut().find(|m| m.id == 9).unwrap().omega_rad_per_s *= f;
        let lik = ExpectedLikelihood::new(&truth, &start, &ExactOptions::position(4e-2, 1e-14)).unwrap();
        let m = two_step(&lik, &lik.initial_alpha(), &MinimizeOptions::default()).unwrap();
        let p = lik
            .params()
            .iter()
            .position(|p| p.mode == 9 && p.kind == ParamKind::Omega2)
            .unwrap();
        assert!(
            (m.alpha[p].sqrt() / 1.9936 - 1.0).abs() < 1e-8,
            "f = {f}: ω₉ = {}",
            m.alpha[p].sqrt()
        );
    }
}

/// The same claim on records of the roll-axis case (1-mode model at mode 9, ω² and 2ζω,
/// 300 s, W = 0.01 U₁, R₁ = 1e-14), with and without the Kalman filter, seeds 1 and 3
/// (seed 3's damping ends on the stability boundary ζ̂ → 0, with and without the filter).
///
/// The two steps alone do not converge on a record: the record's likelihood in ω away
/// from the valley is rippled (a 300 s record resolves the test signal's periodogram to
/// 2π/300 s ≈ 0.02 rad/s, the half-power width 2ζω of the mode, so |U(jω)|² fluctuates
/// by its own size from one width to the next), and the steps stop in the ripples —
/// observed, seed 1 without the filter: from 0.5 … 0.9 and 1.25 at 1.759 rad/s, from 1.5,
/// 1.75, 2.0 at 2.91, 3.54, 3.91; only 0.95 … 1.1 reach the valley. With the frequency
/// search first (`--scan 2.5`) every start from ½ to 2 ends on the estimate from the truth
/// start: observed within 0.012 σ (seed 1) and 0.004 σ (seed 3, where the damping is held
/// on its floor and the frequency still minimised, see `lower_bound` in `minimize`).
fn one_mode_convergence(seed: u64, kalman: bool, starts: &[f64], plain_check: bool) {
    use acoss_analyses::ident::exact::FreeKind;
    use acoss_analyses::likelihood::KalmanSetup;
    use acoss_analyses::mle::criterion::Filter;
    use acoss_analyses::mle::experiment::{Design, simulate};
    use acoss_analyses::mle::procedure::{IdentifyOptions, identify};
    use acoss_analyses::model::OutputKind;
    use acoss_analyses::section3::TestSignal;
    let truth = roll_axis(&baseline());
    let design = Design::report(TestSignal::Ts1, OutputKind::Position);
    let w0 = KalmanSetup::report().w0_filter;
    let exp = simulate(&truth, &Design { seed, ..design.clone() }).unwrap();
    let filter = if kalman {
        Filter::Kalman { w0, from_rest: false }
    } else {
        Filter::None
    };
    let plain = IdentifyOptions {
        filter,
        r0: Some(design.r0),
        free: Some(vec![FreeKind::Omega2, FreeKind::TwoZetaOmega]),
        ..IdentifyOptions::output_error()
    };
    let opts = IdentifyOptions {
        scan: Some(2.5),
        ..plain.clone()
    };
    let reference = identify(&exp, &truth.with_modes(&[9]), &opts).unwrap();
    let start_at = |f: f64| {
        let mut start = truth.with_modes(&[9]);
        start.modes[0].omega_rad_per_s *= f;
        start
    };
    for &f in starts {
        let id = identify(&exp, &start_at(f), &opts).unwrap();
        let d = (id.estimate[0] - reference.estimate[0]).abs() / reference.sigma[0];
        assert!(
            d < 0.05,
            "seed {seed}, {filter:?}, f = {f}: ω {} against {} ({d} σ)",
            id.estimate[0].sqrt(),
            reference.estimate[0].sqrt()
        );
    }
    if seed == 1 && plain_check {
        // Without the search, from twice the frequency the steps stop far above.
        let id = identify(&exp, &start_at(2.0), &plain).unwrap();
        assert!(
            id.estimate[0].sqrt() > 1.5 * reference.estimate[0].sqrt(),
            "{filter:?}: {}",
            id.estimate[0].sqrt()
        );
    }
}

const BELOW: [f64; 6] = [0.5, 0.6, 0.7, 0.8, 0.9, 0.95];
const ABOVE: [f64; 6] = [1.05, 1.1, 1.25, 1.5, 1.75, 2.0];

#[test]
fn convergence_on_one_mode_records_with_the_frequency_search_seed_1() {
    one_mode_convergence(1, false, &[BELOW, ABOVE].concat(), true);
}

#[test]
fn convergence_on_one_mode_records_with_the_frequency_search_seed_1_filter_below() {
    one_mode_convergence(1, true, &BELOW, false);
}

#[test]
fn convergence_on_one_mode_records_with_the_frequency_search_seed_1_filter_above() {
    one_mode_convergence(1, true, &ABOVE, true);
}

#[test]
fn convergence_on_one_mode_records_with_the_frequency_search_seed_3() {
    one_mode_convergence(3, false, &[BELOW, ABOVE].concat(), true);
}

#[test]
fn convergence_on_one_mode_records_with_the_frequency_search_seed_3_filter_below() {
    one_mode_convergence(3, true, &BELOW, false);
}

#[test]
fn convergence_on_one_mode_records_with_the_frequency_search_seed_3_filter_above() {
    one_mode_convergence(3, true, &ABOVE, true);
}

/// The record, the options and the estimate from the truth start of
/// [`seven_mode_convergence`], computed once for its three tests.
#[allow(clippy::type_complexity)]
fn seven_mode_reference() -> &'static (
    acoss_analyses::mle::experiment::Experiment,
    acoss_analyses::mle::procedure::IdentifyOptions,
    acoss_analyses::mle::procedure::Identification,
) {
    use acoss_analyses::mle::criterion::Filter;
    use acoss_analyses::mle::experiment::{Design, simulate};
    use acoss_analyses::mle::procedure::{IdentifyOptions, identify};
    use acoss_analyses::model::OutputKind;
    use acoss_analyses::section3::TestSignal;
    static R: std::sync::OnceLock<(
        acoss_analyses::mle::experiment::Experiment,
        IdentifyOptions,
        acoss_analyses::mle::procedure::Identification,
    )> = std::sync::OnceLock::new();
    R.get_or_init(|| {
        let truth = roll_axis(&baseline());
        let design = Design::report(TestSignal::Ts1, OutputKind::Position);
        let exp = simulate(&truth, &design).unwrap();
        // R estimated: the residual is dominated by the process noise's response, so σ from
        // R₁ = 1e-14 would be far below the estimates' real spread (and the stopping rule's
        // unit with it).
        let opts = IdentifyOptions {
            r0: None,
            filter: Filter::None,
            scan: Some(2.5),
            ..IdentifyOptions::output_error()
        };
        let reference = identify(&exp, &truth, &opts).unwrap();
        (exp, opts, reference)
    })
}

/// On a record (the roll axis, 7 modes identified, 300 s, W = 0.01 U₁) the two-step
/// procedure alone leaves mode 9 where the record's likelihood has a ripple or another
/// mode's valley (from 0.95: 1.855 rad/s, from 1.05: 2.149, from 2: 4.04). With the
/// frequency search first (`--scan 2.5`: [ω/2.5, 2.5ω] a quarter half-power width apart,
/// the others held) every start from ½ to 2 times ends in mode 9's valley: within the
/// half-power half-width ζ = 0.5 % of the estimate from the truth start. Not always at the
/// same point: the record's likelihood has ripples inside the valley (the residual is the
/// process noise's coloured response), observed from 0.7..0.95 the same minimum to 1e-4 σ,
/// from 0.5 0.17 σ away, from 0.6 a slightly lower minimum (ΔI·N = −0.25), from 1.05..1.25
/// 4.8 σ (0.36 %) away and from 1.5..2 0.3..1.3 σ away, at higher I (σ from the residual
/// variance, which understates the spread of a coloured residual).
fn seven_mode_convergence(starts: &[f64]) {
    use acoss_analyses::mle::procedure::identify;
    let (exp, opts, reference) = seven_mode_reference();
    let truth = roll_axis(&baseline());
    let p = reference
        .ids
        .iter()
        .position(|x| x.mode == 9 && x.kind == ParamKind::Omega2)
        .unwrap();
    for &f in starts {
        let mut start = truth.clone();
        start.modes.iter_mut().find(|m| m.id == 9).unwrap().omega_rad_per_s *= f;
        let id = identify(exp, &start, opts).unwrap();
        let d = (id.estimate[p] - reference.estimate[p]).abs() / reference.sigma[p];
        eprintln!(
            "f {f}: ω₉ {} ({d} σ) I {} vs {}",
            id.estimate[p].sqrt(),
            id.value,
            reference.value
        );
        let rel = (id.estimate[p] / reference.estimate[p]).sqrt() - 1.0;
        assert!(
            rel.abs() < 0.005,
            "f = {f}: ω₉ {} against {} ({d} σ)",
            id.estimate[p].sqrt(),
            reference.estimate[p].sqrt()
        );
    }
}

#[test]
fn convergence_on_a_record_with_the_frequency_search_below() {
    seven_mode_convergence(&[0.5, 0.6, 0.7, 0.8]);
}

#[test]
fn convergence_on_a_record_with_the_frequency_search_near() {
    seven_mode_convergence(&[0.9, 0.95, 1.05, 1.1]);
}

#[test]
fn convergence_on_a_record_with_the_frequency_search_above() {
    seven_mode_convergence(&[1.25, 1.5, 1.75, 2.0]);
}

/// The exact analysis extended to the sampled experiment and to process noise
/// (`mle::predict`: stationary spectra of the ZOH model, TS2 shaping exact, sandwich
/// H⁻¹(H + M)H⁻¹ for the output-error estimator's coloured residual), checked by 50
/// seeded experiments with W = 0.01 U₂ on the first 10 advanced modes (TS2, rate, 300 s).
///
/// Observed: the process noise dominates — the empirical spread is more than 20 × the
/// measurement-noise σ for 41 of the 46 checked parameters (up to 550 ×) — and the
/// sandwich brings it to 0.86–2.4 × for the frequencies and dampings (38 of 46 checked
/// parameters within [0.8, 1.25]; outside: ω² and 2ζω of the close pair 9/10 (1.3–2.4),
/// c₃ of mode 9 and c₂ of mode 10 (7.4, 5.9)). The runs' own Hessians are 1.1–1.9 × less
/// informative than the stationary H (largest for the lightly damped low modes, time
/// constant 1/ζω = 100 s against the 300 s record that starts at rest): the start-up
/// transient the stationary analysis leaves out, and a reason for the remaining factors.
#[test]
fn process_noise_prediction_matches_the_monte_carlo() {
    use acoss_analyses::mle::experiment::Design;
    use acoss_analyses::mle::predict::predict;
    use acoss_analyses::mle::procedure::{IdentifyOptions, monte_carlo};
    use acoss_analyses::model::OutputKind;
    use acoss_analyses::section3::TestSignal;
    use acoss_analyses::studies::records::advanced_first;
    let truth = advanced_first(&advanced(), 10, OutputKind::Rate);
    let base = Design::report(TestSignal::Ts2, OutputKind::Rate);
    let design = Design {
        w0: 0.01 * base.u0,
        ..base
    };
    let pr = predict(&truth, &design).unwrap();
    let opts = IdentifyOptions {
        r0: Some(design.r0),
        ..IdentifyOptions::output_error()
    };
    let mc = monte_carlo(&truth, &design, &truth, &opts, 50, 1, &|| {}).unwrap();
    assert_eq!(mc.converged, 50);
    let (mut n, mut inside, mut dominated) = (0, 0, 0);
    for (p, s) in mc.stats.iter().enumerate() {
        // The runs' own Hessians against the stationary H: the same up to the start-up
        // transient (never more informative than stationary, at most 2× less).
        let own = s.median_sigma / pr.sigma_r[p];
        assert!((0.95..=2.0).contains(&own), "{:?}: own/σ_R {own}", s.id);
        if pr.sigma_rw[p] / s.truth.unwrap().abs() < 0.1 {
            n += 1;
            let r = s.std / pr.sigma_rw[p];
            inside += usize::from((0.8..=1.25).contains(&r));
            dominated += usize::from(s.std / pr.sigma_r[p] > 20.0);
            assert!(r > 0.7 && r < 10.0, "{:?}: std/σ_RW {r}", s.id);
        }
    }
    assert!(n >= 40, "{n} checked");
    assert!(
        dominated as f64 >= 0.85 * n as f64,
        "process noise dominates in {dominated} of {n}"
    );
    assert!(
        inside as f64 >= 0.75 * n as f64,
        "{inside} of {n} within [0.8, 1.25] of the sandwich"
    );
}

/// Rigid-body modes in the exact identifiability analysis (ACOSS-16 Recommendations),
/// checked by Monte Carlo: the first 10 advanced modes and two synthetic rigid-body
/// rotations (`advanced_with_rigid`), TS2 and rate, 300 s, 50 seeds, identified with the
/// rigid-body b and c free; the empirical spread against the finite-record analysis
/// (`predict_record`) and with the record-to-record variation (`information_spread`).
/// Tolerance: [0.8, 1.25] is about ±2 sampling standard errors of a standard deviation
/// from 50 runs (1/√98 ≈ 0.10 relative), so ~3 of 57 fall outside by chance. Observed:
/// 50 of 57 checked within [0.8, 1.25] with the record-to-record variation (outside: mode
/// 9 2ζω 0.79, c₃ 0.75, mode 15 b₂ 0.77, mode 17 2ζω 1.26, b₁ 1.27, c₁ 1.31, mode 23 c₁
/// 0.80); 45 of 57 of the finite-record bound alone (the same modes as in the 10-mode
/// case).
#[test]
fn rigid_body_monte_carlo_matches_the_finite_record_analysis() {
    use acoss_analyses::studies::records::monte_carlo_rigid;
    let (_, cmp) = monte_carlo_rigid(&advanced(), 50, 1, &|| {}).unwrap();
    let checked: Vec<_> = cmp.iter().filter(|c| c.checked).collect();
    for c in &cmp {
        eprintln!(
            "{:<22} rel {:>9.2e} ratio {:.3} spread {:.3} own {:.3} bias {:.2} SE{}",
            c.parameter,
            c.predicted_relative,
            c.ratio,
            c.ratio_spread,
            c.ratio_fisher,
            c.bias_in_se,
            if c.checked { "" } else { " (not checked)" }
        );
    }
    assert_eq!(checked.len(), 57);
    // The checked parameters against the prediction with the record-to-record variation:
    // 50 of 57 within [0.8, 1.25], the others within [0.7, 1.4] (observed 0.75–1.32).
    let inside = checked
        .iter()
        .filter(|c| (0.8..=1.25).contains(&c.ratio_spread))
        .count();
    assert!(inside >= 48, "{inside} of 57 within [0.8, 1.25]");
    for c in &checked {
        assert!(
            (0.7..=1.4).contains(&c.ratio_spread),
            "{}: {}",
            c.parameter,
            c.ratio_spread
        );
        assert!(c.bias_in_se.abs() < 4.0, "{}: bias {} SE", c.parameter, c.bias_in_se);
    }
    // All 8 free rigid-body coefficients (b₃ and c of each rotation, the 2×2 block of b at
    // inputs 1, 2 held; also those whose truth is 0, not in the checked set): the
    // finite-record bound holds to 1.3 (observed 1.01–1.28: their correlation with the
    // close pair 9/10 carries some of those modes' record-to-record variation); with the
    // variation within [0.8, 1.25] (observed 0.89–1.17).
    let rigid: Vec<_> = cmp
        .iter()
        .filter(|c| c.parameter.starts_with("mode 1 ") || c.parameter.starts_with("mode 2 "))
        .collect();
    assert_eq!(rigid.len(), 8, "two rigid-body modes: 2·(3 + 3 − 2) free coefficients");
    assert!(rigid.iter().any(|c| c.checked));
    for c in &rigid {
        assert!((0.8..=1.3).contains(&c.ratio), "{}: {}", c.parameter, c.ratio);
        assert!(
            (0.8..=1.25).contains(&c.ratio_spread),
            "{}: {}",
            c.parameter,
            c.ratio_spread
        );
    }
}

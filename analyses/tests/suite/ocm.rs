//! The optimal-control model of seed 001: invariants of the closed-loop solution, the
//! frequency responses (5)–(8), identifiability, and the Gauss–Newton round trips the
//! issue asks for (noise-free statistics and a seeded experiment).

use acoss_analyses::linalg::c64;
use acoss_analyses::ocm::experiment;
use acoss_analyses::ocm::freq::{covariance_from_spectra, describing_function};
use acoss_analyses::ocm::ident::{Match, ParamId, Problem, all_params, exact_statistics, infer_gain};
use acoss_analyses::ocm::model::{Conventions, OcmError, Params, solve, stationarity_identities};
use acoss_analyses::ocm::tasks::{Plant, command_variances, input_frequencies, pursuit};
use acoss_analyses::studies::ocm::{
    EXTRA_STARTS, OcmPrinted, Which, chi2_quantile, default_experiment, free_params, infer_k, offset_start,
    printed_params,
};

/// Table 1 frequency match (K/s; τ_n of the time match) and Table 2 frequency match (K/s²).
fn printed_freq(plant: Plant) -> Params {
    let pr = OcmPrinted::from_toml_str(acoss_assets::OCM_PRINTED.text).unwrap();
    printed_params(&pr, plant, Which::Frequency).0
}

const PLANTS: [Plant; 2] = [Plant::Integrator, Plant::DoubleIntegrator];

/// Noise-free model statistics at `p` with the stated σ (5 % of √(X_ii X_jj), 5 % of G,
/// 5°, 10 % of R) at the ten input frequencies.
fn noise_free(
    task: &acoss_analyses::ocm::model::Task,
    p: &Params,
    conv: &Conventions,
) -> (
    acoss_analyses::ocm::ident::CovarianceData,
    acoss_analyses::ocm::ident::FrequencyData,
) {
    exact_statistics(task, p, conv, &input_frequencies(100.0), (0.05, 0.05, 5.0, 0.1)).unwrap()
}

#[test]
fn command_filter_gives_the_printed_command_variances() {
    // Seed 001: θ_c/w = 1/(s² + 3s + 2.25), σ_w² = 13.5 → Var θ_c = 1.0, Var θ̇_c = 2.25, the
    // first two diagonal entries of Tables 3 and 4. Closed form: exact in floating point.
    let (v, vd) = command_variances(3.0, 2.25, 13.5);
    assert!((v - 1.0).abs() < 1e-12 && (vd - 2.25).abs() < 1e-12, "{v} {vd}");
    // And from the OCM covariance (a Lyapunov solution plus Van Loan integrals: 1e-12
    // allows a few hundred ulps of the 4×4/5×5 solves).
    for plant in PLANTS {
        let task = pursuit(plant, 1.0);
        let sol = solve(&task, &printed_freq(plant), &Conventions::default()).unwrap();
        assert!((sol.x[(0, 0)] - 1.0).abs() < 1e-12, "{:?}: {}", plant, sol.x[(0, 0)]);
        assert!((sol.x[(1, 1)] - 2.25).abs() < 1e-12, "{:?}: {}", plant, sol.x[(1, 1)]);
        assert!(sol.x[(0, 1)].abs() < 1e-12);
    }
}

#[test]
fn closed_loop_solution_obeys_its_invariants() {
    for plant in PLANTS {
        let task = pursuit(plant, 1.0);
        let p = printed_freq(plant);
        let sol = solve(&task, &p, &Conventions::default()).unwrap();
        let n = task.n();
        // Symmetric and positive semidefinite (diagonal ≥ 0, |X_ij| ≤ √(X_ii X_jj)).
        for i in 0..n {
            assert!(sol.x[(i, i)] > 0.0);
            for j in 0..n {
                assert_eq!(sol.x[(i, j)], sol.x[(j, i)]);
                assert!(sol.x[(i, j)].abs() <= (sol.x[(i, i)] * sol.x[(j, j)]).sqrt() * (1.0 + 1e-12));
            }
        }
        // Stationarity identities, ε-scaled by the covariance's size.
        let scale = (0..n).map(|i| sol.x[(i, i)]).fold(0.0, f64::max);
        for (i, j, r) in stationarity_identities(&task, &sol.x) {
            assert!(
                r.abs() < 1e-12 * scale.max(13.5),
                "{plant:?} identity ({i},{j}) residual {r}"
            );
        }
        // τ_n met, fixed point converged.
        assert!((sol.t_n[(0, 0)] - p.tau_n_s[0]).abs() < 1e-10 * p.tau_n_s[0]);
        assert!(sol.fixed_point_iterations > 1 && sol.fixed_point_change < 1e-13);
        // The noise intensities are the stated fractions of the signal variances.
        let ey = &task.c_obs * &sol.x * task.c_obs.transpose();
        for i in 0..task.n_y() {
            let want = 10f64.powf(p.obs_noise_db[i] / 10.0) * std::f64::consts::PI * ey[(i, i)];
            assert!((sol.v_y[i] - want).abs() < 1e-10 * want, "V_y[{i}]");
        }
    }
}

#[test]
fn time_domain_covariance_equals_the_integral_of_the_spectra() {
    // E{χχᵀ} = X̂ + E_τ (exact delay) against (1/π)∫₀^∞ Re S(ω) dω from the loop responses
    // (3), (5), (6): 400 Gauss–Legendre panels on ω = tan θ integrate the smooth
    // integrand to about 1e-7; 1e-5 of the largest variance leaves margin.
    for plant in PLANTS {
        let task = pursuit(plant, 1.0);
        let sol = solve(&task, &printed_freq(plant), &Conventions::default()).unwrap();
        let xs = covariance_from_spectra(&task, &sol, 400);
        let n = task.n();
        let scale = (0..n).map(|i| sol.x[(i, i)]).fold(0.0, f64::max);
        for i in 0..n {
            for j in 0..n {
                let d = (xs[(i, j)] - sol.x[(i, j)]).abs();
                assert!(
                    d < 1e-5 * scale,
                    "{plant:?} X[{i},{j}]: spectra {} vs {}",
                    xs[(i, j)],
                    sol.x[(i, j)]
                );
            }
        }
    }
}

#[test]
fn error_and_control_responses_are_related_by_the_plant() {
    // (6): T_εc = 1 − C_r Φ(s) B T_uc; for the pursuit tasks C_rΦB = K/s or K/s².
    for plant in PLANTS {
        let k = 1.0;
        let task = pursuit(plant, k);
        let sol = solve(&task, &printed_freq(plant), &Conventions::default()).unwrap();
        for d in describing_function(&task, &sol, &input_frequencies(100.0)) {
            let s = c64::new(0.0, d.omega);
            let g = match plant {
                Plant::Integrator => c64::new(k, 0.0) / s,
                Plant::DoubleIntegrator => c64::new(k, 0.0) / (s * s),
            };
            let want = c64::new(1.0, 0.0) - g * d.t_uc;
            assert!(
                (d.t_ec - want).norm() < 1e-10 * want.norm().max(1.0),
                "{plant:?} ω = {}",
                d.omega
            );
            assert!(d.remnant > 0.0 && d.remnant.is_finite());
        }
    }
}

#[test]
fn noise_free_round_trip_recovers_all_eight_parameters() {
    // Acceptance: statistics from known parameters, the search started 25 % off (alternately
    // above and below), M_T + M_F: the eight identifiable parameters (q_ε fixed: the cost
    // depends on the weights only relative to g) to 1e-4 relative.
    for plant in PLANTS {
        let task = pursuit(plant, 1.0);
        let conv = Conventions::default();
        let truth = printed_freq(plant);
        let (cov, fr) = noise_free(&task, &truth, &conv);
        let free = free_params(plant, &truth);
        assert_eq!(free.len(), 8);
        let start = offset_start(&truth, &free);
        let pr = Problem {
            task: &task,
            conv: &conv,
            base: start,
            free: free.clone(),
            cov: Some(&cov),
            freq: Some(&fr),
            what: Match::Both,
        };
        let fit = pr.fit().unwrap();
        assert!(fit.converged, "{plant:?}: {}", fit.stop);
        assert_eq!(fit.rank, 8);
        for (k, id) in free.iter().enumerate() {
            let rel = (fit.params[k] - id.get(&truth)).abs() / id.get(&truth).abs();
            assert!(
                rel < 1e-4,
                "{plant:?} {}: {} vs {}",
                id.name(&task),
                fit.params[k],
                id.get(&truth)
            );
        }
        assert!(fit.cost < 1e-12);
        assert!(fit.sensitivity.iter().all(|s| *s > 0.0));
    }
}

#[test]
fn covariance_alone_identifies_only_a_subset_and_says_so() {
    // The stationarity identities leave 4 (K/s) and 5 (K/s²) independent numbers in the
    // covariance, so the M_T Jacobian has that rank; the search over all eight must not
    // report convergence, and the identifiable subset (others at the truth) is recovered.
    for (plant, want_rank) in [(Plant::Integrator, 4), (Plant::DoubleIntegrator, 5)] {
        let task = pursuit(plant, 1.0);
        let conv = Conventions::default();
        let truth = printed_freq(plant);
        let (cov, _) = noise_free(&task, &truth, &conv);
        let free = free_params(plant, &truth);
        let at_truth = Problem {
            task: &task,
            conv: &conv,
            base: truth.clone(),
            free: free.clone(),
            cov: Some(&cov),
            freq: None,
            what: Match::Time,
        };
        let (sv, rank) = at_truth.rank().unwrap();
        assert_eq!(rank, want_rank, "{plant:?} singular values {sv:?}");
        // A clear gap: the first null singular value is below 1e-8 of the largest.
        assert!(sv[rank] < 1e-8 * sv[0]);
        let mut start = truth.clone();
        for id in &free {
            id.set(&mut start, id.get(&truth) * 1.2);
        }
        let all = Problem {
            base: start.clone(),
            ..at_truth.clone()
        };
        let f = all.fit().unwrap();
        assert!(!f.converged && f.stop.contains("rank"), "{}", f.stop);
        assert!(f.std.is_none());
        let subset = at_truth.identifiable(rank).unwrap();
        assert_eq!(subset.len(), rank);
        let mut start = truth.clone();
        for id in &subset {
            id.set(&mut start, id.get(&truth) * 1.2);
        }
        let sub = Problem {
            base: start,
            free: subset.clone(),
            ..at_truth.clone()
        };
        let f = sub.fit().unwrap();
        assert!(f.converged, "{}", f.stop);
        for (k, id) in subset.iter().enumerate() {
            let rel = (f.params[k] - id.get(&truth)).abs() / id.get(&truth).abs();
            assert!(rel < 1e-4, "{plant:?} {}: {}", id.name(&task), f.params[k]);
        }
    }
}

#[test]
fn both_weights_free_leave_one_exact_null_direction() {
    // Scaling q_ε, q_ε̇ and g together leaves the gains unchanged; g is solved for τ_n, so
    // with all nine parameters free the Jacobian of every data set loses one rank.
    for plant in PLANTS {
        let task = pursuit(plant, 1.0);
        let conv = Conventions::default();
        let truth = printed_freq(plant);
        let (cov, fr) = noise_free(&task, &truth, &conv);
        let all = all_params(&task, &truth);
        assert_eq!(all.len(), 9);
        assert!(all.contains(&ParamId::Q(0)));
        let pr = Problem {
            task: &task,
            conv: &conv,
            base: truth.clone(),
            free: all,
            cov: Some(&cov),
            freq: Some(&fr),
            what: Match::Both,
        };
        assert_eq!(pr.rank().unwrap().1, 8);
    }
}

#[test]
fn plant_gain_inferred_from_the_printed_matrices() {
    // K is not printed. The stationarity identities of the two matched matrices of Tables 3
    // and 4 give K = 1 to 3 % (two-digit print); the simulation matrices are further off
    // (measured data do not obey the identities exactly) and are not used.
    let pr = OcmPrinted::from_toml_str(acoss_assets::OCM_PRINTED.text).unwrap();
    for plant in PLANTS {
        for (name, k, _, used) in infer_k(&pr, plant) {
            if name != "simulation result" {
                assert!((k - 1.0).abs() < 0.03, "{plant:?} {name}: K = {k}");
                assert!(used >= 2);
            }
        }
    }
    // The same estimator is exact on a model covariance.
    for plant in PLANTS {
        let task = pursuit(plant, 1.7);
        let sol = solve(&task, &printed_freq(plant), &Conventions::default()).unwrap();
        let (k, rms, _) = infer_gain(|k| pursuit(plant, k), &sol.x);
        assert!((k - 1.7).abs() < 1e-10 && rms < 1e-12, "{k} {rms}");
    }
}

#[test]
fn printed_tables_are_complete_and_consistent() {
    let pr = OcmPrinted::from_toml_str(acoss_assets::OCM_PRINTED.text).unwrap();
    for (t, n) in [(&pr.table3, 4usize), (&pr.table4, 5)] {
        assert_eq!(t.states.len(), n);
        assert_eq!(t.matrix.len(), 3);
        for m in &t.matrix {
            assert_eq!(m.entries.len(), n * (n + 1) / 2, "{}: {}", t.title, m.name);
            for e in &m.entries {
                assert!(e.ij[0] <= e.ij[1] && e.ij[1] < n);
            }
            // The command block is the paper's consistency check: 1.0, 0, 2.25.
            assert_eq!(m.entries[0].value, 1.0);
            assert_eq!(m.entries[1].value, 0.0);
            assert_eq!(m.entries[n].value, 2.25);
        }
    }
    for t in [&pr.table1, &pr.table2] {
        assert_eq!(t.rows.len(), 9);
    }
}

#[test]
fn parameters_outside_their_domain_are_refused_by_name() {
    let task = pursuit(Plant::Integrator, 1.0);
    let mut p = printed_freq(Plant::Integrator);
    p.tau_n_s[0] = -0.1;
    match solve(&task, &p, &Conventions::default()) {
        Err(OcmError::Domain { field, .. }) => assert_eq!(field, "tau_n_s[0]"),
        other => panic!("{other:?}"),
    }
    let mut p = printed_freq(Plant::Integrator);
    p.obs_noise_db.pop();
    assert!(matches!(
        solve(&task, &p, &Conventions::default()),
        Err(OcmError::Domain { .. })
    ));
    let mut p = printed_freq(Plant::Integrator);
    p.tau_s = f64::NAN;
    assert!(matches!(
        solve(&task, &p, &Conventions::default()),
        Err(OcmError::Domain { .. })
    ));
}

#[test]
fn seeded_experiment_round_trip_contains_the_truth() {
    // The seeded experiment (20 runs of 100 s, Δt = 0.5 ms) at known parameters, identified
    // by M_T + M_F with multi-start. What the data support is the likelihood-ratio region:
    // the truth's χ² exceeds the best fit's by less than χ²_8(0.999) = 26.1 (a false failure
    // once in a thousand seeds). The Gauss–Newton σ is *not* asserted to cover the truth:
    // the Monte Carlo (`ocm-identify-monte-carlo`, and the test below) shows it understates
    // the spread by 2–3× along a valley of near-equal cost.
    let plant = Plant::Integrator;
    let task = pursuit(plant, 1.0);
    let conv = Conventions::default();
    let truth = printed_freq(plant);
    let sol = solve(&task, &truth, &conv).unwrap();
    let om = input_frequencies(100.0);
    let ex = experiment::run(&task, &sol, &default_experiment(), &om).unwrap();
    assert!((ex.tau_simulated_s - truth.tau_s).abs() < 1e-12);
    // The command variance is measured within 4σ of the filter's 1.0.
    assert!((ex.cov.mean[0][0] - 1.0).abs() < 4.0 * ex.cov.sigma[0][0]);
    let free = free_params(plant, &truth);
    let start = offset_start(&truth, &free);
    let pr = Problem {
        task: &task,
        conv: &conv,
        base: start,
        free: free.clone(),
        cov: Some(&ex.cov),
        freq: Some(&ex.freq),
        what: Match::Both,
    };
    let mf = pr.fit_multistart(EXTRA_STARTS, 1).unwrap();
    assert_eq!(mf.best.rank, 8);
    assert!(mf.minima.windows(2).all(|w| w[0].chi2 <= w[1].chi2));
    let n = mf.best.n_residuals as f64;
    let chi2_truth: f64 = pr.residuals(&pr.values(&truth)).unwrap().iter().map(|e| e * e).sum();
    assert!(
        chi2_truth - mf.minima[0].chi2 < chi2_quantile(8, 3.09),
        "Δχ² = {}",
        chi2_truth - mf.minima[0].chi2
    );
    assert!(
        chi2_truth - mf.minima[0].chi2 >= -1e-9,
        "the best minimum is not below the truth"
    );
    // The data are consistent with the model at the truth: χ² within 4 standard deviations
    // of its expectation N.
    assert!(
        (chi2_truth - n).abs() < 4.0 * (2.0 * n).sqrt(),
        "χ²(truth) = {chi2_truth}, N = {n}"
    );
}

#[test]
fn chi2_quantiles_are_close_to_the_tables() {
    // Wilson–Hilferty against printed χ² tables: k = 8: 15.507 (95 %), 26.124 (99.9 %).
    assert!((chi2_quantile(8, 1.645) - 15.507).abs() < 0.05);
    // (Wilson–Hilferty is 0.7 % high at 99.9 % for k = 8; the docs claim 1 %.)
    assert!((chi2_quantile(8, 3.090) - 26.124).abs() < 0.01 * 26.124);
}

#[test]
fn model_agrees_with_the_scipy_peer() {
    // tools/peers/ocm_peer.py re-implements the default formulation with scipy's CARE,
    // Lyapunov and expm (analyses/tests/data/ocm_peer.json). Both solve the same fixed
    // point to 1e-13; the covariance and Y_eff agree to 1e-8 relative (the two Riccati
    // solvers' residuals, ~1e-12, amplified by the fixed point's sensitivity).
    let j: serde_json::Value = serde_json::from_str(include_str!("../data/ocm_peer.json")).unwrap();
    let task = pursuit(Plant::Integrator, 1.0);
    let p = Params {
        tau_s: 0.13,
        tau_n_s: vec![0.09],
        q: vec![2380.0, 377.0, 0.0, 0.0],
        obs_noise_db: vec![-11.0, -10.0, -7.0, -10.0],
        motor_noise_db: vec![-18.0],
    };
    let sol = solve(&task, &p, &Conventions::default()).unwrap();
    let n = task.n();
    for i in 0..n {
        for j2 in 0..n {
            let want = j["x"][i][j2].as_f64().unwrap();
            assert!(
                (sol.x[(i, j2)] - want).abs() < 1e-8 * 2.25,
                "X[{i},{j2}] {} vs {want}",
                sol.x[(i, j2)]
            );
        }
    }
    let om: Vec<f64> = j["omega"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let ours = input_frequencies(100.0);
    assert!(om.iter().zip(&ours).all(|(a, b)| (a - b).abs() < 1e-14 * b));
    for (k, d) in describing_function(&task, &sol, &ours).iter().enumerate() {
        let want = c64::new(j["y_eff_re"][k].as_f64().unwrap(), j["y_eff_im"][k].as_f64().unwrap());
        assert!(
            (d.y_eff - want).norm() < 1e-8 * want.norm(),
            "ω = {}: {} vs {want}",
            om[k],
            d.y_eff
        );
    }
}

#[test]
fn pade_delay_option_is_consistent_and_close_to_the_exact_delay() {
    use acoss_analyses::ocm::model::DelayModel;
    let pade = Conventions {
        delay: DelayModel::Pade1,
        ..Conventions::default()
    };
    for plant in PLANTS {
        let task = pursuit(plant, 1.0);
        let p = printed_freq(plant);
        let sol = solve(&task, &p, &pade).unwrap();
        // Its own invariants: the spectral integral of the Padé loop equals its covariance
        // (1e-5 as for the exact delay), and the stationarity identities hold.
        let xs = covariance_from_spectra(&task, &sol, 400);
        let n = task.n();
        let scale = (0..n).map(|i| sol.x[(i, i)]).fold(0.0, f64::max);
        for i in 0..n {
            for j in 0..n {
                assert!(
                    (xs[(i, j)] - sol.x[(i, j)]).abs() < 1e-5 * scale,
                    "{plant:?} Padé X[{i},{j}]"
                );
            }
        }
        for (_, _, r) in stationarity_identities(&task, &sol.x) {
            assert!(r.abs() < 1e-10 * scale.max(13.5));
        }
        // For a short delay the first-order Padé approximant (error O((ωτ)³) in phase) gives
        // nearly the exact-delay covariance: at τ = 0.02 s within 1 % of the largest variance.
        let mut short = p.clone();
        short.tau_s = 0.02;
        let xe = solve(&task, &short, &Conventions::default()).unwrap().x;
        let xp = solve(&task, &short, &pade).unwrap().x;
        let sc = (0..n).map(|i| xe[(i, i)]).fold(0.0, f64::max);
        for i in 0..n {
            for j in 0..n {
                assert!(
                    (xe[(i, j)] - xp[(i, j)]).abs() < 0.01 * sc,
                    "{plant:?} τ = 0.02: X[{i},{j}] {} vs {}",
                    xe[(i, j)],
                    xp[(i, j)]
                );
            }
        }
        assert!(sol.fixed_point_change < 1e-13);
    }
}

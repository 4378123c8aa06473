//! The operator model's Monte Carlo (seed 001): the likelihood-ratio region is calibrated.
//! Its six seeds are the first six of `ocm-identify-monte-carlo`'s twelve, computed once
//! in this binary (`acoss_analyses::memo`) for this test and the reproduction's.

use acoss_analyses::ocm::tasks::Plant;
use acoss_analyses::studies::ocm::{OcmPrinted, identify_monte_carlo};

#[test]
fn monte_carlo_likelihood_region_is_calibrated() {
    // Six seeded experiments: the truth inside the best fit's 95 % likelihood-ratio region
    // in at least 4 (binomial, p = 0.95: P(X ≤ 3) = 0.002).
    let pr = OcmPrinted::from_toml_str(acoss_assets::OCM_PRINTED.text).unwrap();
    let st = identify_monte_carlo(&pr, Plant::Integrator, 6).unwrap();
    let inside = st.record["truth_inside_95"].as_u64().unwrap();
    assert!(inside >= 4, "{inside} of 6");
    // Every parameter's empirical spread and median Gauss–Newton σ are reported.
    for p in st.record["parameters"].as_array().unwrap() {
        assert!(p["sd"].as_f64().unwrap() > 0.0 && p["median_gn_sigma"].as_f64().unwrap() > 0.0);
    }
}

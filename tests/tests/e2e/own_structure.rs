//! The user's own structure: every catalogue id that takes `--model` and every analysis
//! verb, with models of other sizes; the LQG → Nyquist round trip through a controller
//! file; pzmap against `invariant_zeros`; ERA on CSV records of a known system.

use acoss::catalog::{self, ModelUse};
use acoss::context::Opt;
use acoss_analyses::linalg::c64;
use acoss_analyses::lti::ss::StateSpace;
use acoss_analyses::lti::zeros::invariant_zeros;
use acoss_analyses::model::ModalModel;
use acoss_analyses::random::normal_pair;
use acoss_analyses::records::{Channel, Record, to_csv};
use acoss_analyses::synthetic::{SyntheticSpec, modal_model};
use acoss_tests::acoss;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::sync::Mutex;

/// The model sizes of the acceptance test: (modes, outputs, inputs).
const SIZES: [(usize, usize, usize); 7] = [
    (5, 1, 1),
    (5, 2, 2),
    (5, 3, 2),
    (5, 2, 3),
    (5, 4, 4),
    (5, 6, 6),
    (1, 3, 3),
];

fn write_model(dir: &Path, modes: usize, p: usize, m: usize) -> String {
    let model = modal_model(&SyntheticSpec::new(modes, m, p).seed(7));
    let path = dir.join(format!("m{modes}_{p}x{m}.toml"));
    std::fs::write(&path, model.to_toml_string()).unwrap();
    path.to_str().unwrap().to_string()
}

/// A static-gain controller file K = 0.1·(1 on the "diagonal") with m outputs, p inputs.
fn write_static_controller(dir: &Path, p: usize, m: usize) -> String {
    let rows: Vec<String> = (0..m)
        .map(|i| {
            let r: Vec<String> = (0..p)
                .map(|j| if i == j { "0.1".into() } else { "0.0".into() })
                .collect();
            format!("[{}]", r.join(", "))
        })
        .collect();
    let path = dir.join(format!("k_{p}x{m}.toml"));
    std::fs::write(&path, format!("d = [{}]\n", rows.join(", "))).unwrap();
    path.to_str().unwrap().to_string()
}

/// Every id that takes a modal `--model`, and every verb, with models of seven sizes:
/// each run succeeds or exits 2 with one message naming the file and the requirement;
/// none panics and none exits 1 (the acceptance item of the "your own structure" issue).
#[test]
fn every_model_item_and_verb_with_models_of_other_sizes() {
    let dir = tempfile::tempdir().unwrap();
    let ids: Vec<&'static str> = catalog::entries()
        .into_iter()
        .filter(|e| e.runnable() && e.preset.accepts().contains(&Opt::Model) && e.preset.model_use() == ModelUse::Modal)
        .map(|e| e.id)
        .collect();
    assert!(ids.len() >= 50, "{} ids take a model", ids.len());
    let mut jobs: Vec<Vec<String>> = Vec::new();
    for &(modes, p, m) in &SIZES {
        let model = write_model(dir.path(), modes, p, m);
        let k = write_static_controller(dir.path(), p, m);
        let out = dir.path().join(format!("out_{modes}_{p}x{m}"));
        let out = out.to_str().unwrap().to_string();
        for id in &ids {
            jobs.push(vec![
                "run".into(),
                id.to_string(),
                "--model".into(),
                model.clone(),
                "--out".into(),
                out.clone(),
            ]);
        }
        let v = |args: &[&str]| -> Vec<String> {
            let mut a: Vec<String> = args.iter().map(|s| s.to_string()).collect();
            a.extend(["--out".to_string(), out.clone()]);
            a
        };
        jobs.push(v(&["sigma", &model]));
        jobs.push(v(&["bode", &model, "--input", "1", "--output", "1"]));
        jobs.push(v(&["pzmap", &model]));
        jobs.push(v(&["pzmap", &model, "--controller", &k]));
        jobs.push(v(&["nyquist", &model, "--controller", &k]));
        jobs.push(v(&["lqg", &model, "--bandwidth", "5"]));
        jobs.push(v(&["identifiability", &model]));
        jobs.push(v(&["identifiability", &model, "--method", "exact"]));
        jobs.push(v(&["likelihood", &model, "--points", "11"]));
    }
    let queue = Mutex::new(jobs.into_iter().enumerate().collect::<Vec<_>>());
    let failures = Mutex::new(Vec::new());
    let counts = Mutex::new((0usize, 0usize));
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let Some((_, job)) = queue.lock().unwrap().pop() else {
                        break;
                    };
                    let args: Vec<&str> = job.iter().map(String::as_str).collect();
                    let r = acoss(&args);
                    let ok = match r.code {
                        0 => true,
                        // One line naming the model file (or the option) and the requirement.
                        2 => {
                            let msg = r.stderr.trim();
                            msg.lines().count() == 1 && msg.starts_with("error: ") && msg.len() > 30
                        }
                        _ => false,
                    };
                    let mut c = counts.lock().unwrap();
                    if r.code == 0 {
                        c.0 += 1;
                    } else {
                        c.1 += 1;
                    }
                    if !ok {
                        failures.lock().unwrap().push(format!(
                            "acoss {}: exit {}: {}",
                            job.join(" "),
                            r.code,
                            r.stderr
                        ));
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    let (ok, exit2) = counts.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
    // Most runs succeed: square and non-square models alike go through every analysis
    // whose mathematics allows them.
    assert!(ok > 4 * exit2, "{ok} succeeded, {exit2} refused");
}

fn load(path: &str) -> ModalModel {
    ModalModel::from_toml_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// `acoss lqg M --save-controller K.toml && acoss nyquist M --controller K.toml` on a
/// non-report 4×4 model: the certified Nyquist count equals the closed-loop eigenvalue
/// count, for the design itself and for the design scaled into instability.
#[test]
fn lqg_controller_round_trips_into_nyquist_and_pzmap() {
    let dir = tempfile::tempdir().unwrap();
    let model = write_model(dir.path(), 12, 4, 4);
    let k = dir.path().join("k4.toml");
    let out = dir.path().join("o");
    let (ks, os) = (k.to_str().unwrap(), out.to_str().unwrap());
    let r = acoss(&["lqg", &model, "--bandwidth", "5", "--save-controller", ks, "--out", os]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("k4.toml"));
    let text = std::fs::read_to_string(&k).unwrap();
    let kf = acoss_analyses::lti::file::StateSpaceFile::parse(&text, false).expect("controller file parses");
    assert_eq!((kf.ss.n_inputs(), kf.ss.n_outputs()), (4, 4));
    assert!(kf.ss.n_states() > 0);
    let mut verdicts = Vec::new();
    for scale in ["1", "300"] {
        let name = format!("nyq{scale}");
        let r = acoss(&[
            "nyquist",
            &model,
            "--controller",
            ks,
            "--gain-scale",
            scale,
            "--out",
            os,
            "--name",
            &name,
        ]);
        if r.code == 2 {
            // The scaled loop may pass |det| too close to zero to certify; that is a clear
            // refusal, not a wrong count.
            assert!(r.stderr.contains("cannot be certified"), "{}", r.stderr);
            continue;
        }
        assert_eq!(r.code, 0, "{}", r.stderr);
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(format!("{name}.json"))).unwrap()).unwrap();
        let h = &j["headline"];
        assert_eq!(
            h["closed_loop_unstable_poles_nyquist"].as_i64().unwrap(),
            h["closed_loop_unstable_poles_eigenvalues"].as_i64().unwrap(),
            "scale {scale}: {h}"
        );
        assert_eq!(j["nyquist_verdict"], j["eigenvalue_verdict"], "scale {scale}");
        verdicts.push(j["nyquist_verdict"].as_str().unwrap().to_string());
    }
    assert_eq!(
        verdicts.first().map(String::as_str),
        Some("stable"),
        "the design is stable on its truth"
    );
    // The same controller through pzmap: the closed-loop poles are those of the loop.
    let r = acoss(&["pzmap", &model, "--controller", ks, "--out", os]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("pzmap.json")).unwrap()).unwrap();
    assert_eq!(j["closed_loop"]["stable"], true);
    assert_eq!(
        j["closed_loop"]["poles"].as_array().unwrap().len(),
        2 * 12 + kf.ss.n_states()
    );
}

fn sorted(mut v: Vec<c64>) -> Vec<c64> {
    v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    v
}

/// `acoss pzmap` reports exactly the invariant zeros of the modal realisation (4-3).
#[test]
fn pzmap_zeros_are_the_invariant_zeros() {
    let dir = tempfile::tempdir().unwrap();
    for (modes, p, m) in [(6, 2, 2), (8, 3, 2), (5, 1, 1)] {
        let model = write_model(dir.path(), modes, p, m);
        let out = dir.path().join("o");
        let r = acoss(&["pzmap", &model, "--out", out.to_str().unwrap()]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("pzmap.json")).unwrap()).unwrap();
        let got: Vec<c64> = j["plant"]["zeros"]
            .as_array()
            .unwrap()
            .iter()
            .map(|z| c64::new(z[0].as_f64().unwrap(), z[1].as_f64().unwrap()))
            .collect();
        let ss = StateSpace::from_modal(&load(&model));
        let want = invariant_zeros(&ss.a, &ss.b, &ss.c, &ss.d).unwrap().finite;
        assert_eq!(got.len(), want.len(), "{modes} modes {p}×{m}");
        // The JSON carries the same f64 values (serde_json round-trips them exactly).
        for (g, w) in sorted(got).iter().zip(sorted(want)) {
            assert!((g - w).norm() <= 1e-12 * w.norm().max(1.0), "{g} vs {w}");
        }
        // The CSV (what is plotted) holds them too.
        let csv = std::fs::read_to_string(out.join("pzmap.csv")).unwrap();
        assert!(
            csv.lines().filter(|l| l.contains("plant_zeros")).count() >= 1
                || j["plant"]["zeros"].as_array().unwrap().is_empty()
        );
    }
}

/// Free decays of a known 3-mode system (3 sensors, 2 inputs): the exact discrete
/// response $y_k = \sum_i 2\,\mathrm{Re}(\phi_i a_{ij} e^{s_i k\Delta t})$.
fn decays(noise_rms_rel: f64, seed: u64) -> (Vec<Record>, [(f64, f64); 3]) {
    let modes: [(f64, f64); 3] = [
        (2.0 * std::f64::consts::PI * 0.8, 0.012),
        (2.0 * std::f64::consts::PI * 2.1, 0.025),
        (2.0 * std::f64::consts::PI * 3.7, 0.008),
    ];
    let phi = [[1.0, 0.7, 0.4], [0.5, -0.8, 1.0], [0.3, -0.6, -0.9]];
    let amp = [[1.0, 0.6, 0.8], [0.5, -1.0, 0.7]];
    let (dt, n) = (0.02, 2000);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    for (j, a) in amp.iter().enumerate() {
        let mut data = vec![0.0; n * 3];
        for k in 0..n {
            let t = k as f64 * dt;
            for (i, &(w, z)) in modes.iter().enumerate() {
                let wd = w * (1.0 - z * z).sqrt();
                let h = (-z * w * t).exp() * (wd * t).sin() / wd;
                for s in 0..3 {
                    data[k * 3 + s] += a[i] * phi[s][i] * h;
                }
            }
        }
        let rms = (data.iter().map(|v| v * v).sum::<f64>() / data.len() as f64).sqrt();
        for v in &mut data {
            *v += noise_rms_rel * rms * normal_pair(&mut rng).0;
        }
        out.push(Record {
            source: format!("u{}.csv", j + 1),
            dt_s: dt,
            t0_s: 0.0,
            channels: (1..=3)
                .map(|s| Channel {
                    name: format!("y{s}"),
                    unit: "m".into(),
                })
                .collect(),
            data,
        });
    }
    (
        out,
        [
            (modes[0].0, modes[0].1),
            (modes[1].0, modes[1].1),
            (modes[2].0, modes[2].1),
        ],
    )
}

fn era_modes(dir: &Path, recs: &[Record], extra: &[&str]) -> Vec<(f64, f64)> {
    let data = dir.join("records");
    std::fs::create_dir_all(&data).unwrap();
    for r in recs {
        std::fs::write(data.join(&r.source), to_csv(r)).unwrap();
    }
    let out = dir.join("o");
    let mut args = vec!["era", data.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let r = acoss(&args);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("era.json")).unwrap()).unwrap();
    j["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| (m["omega_rad_per_s"].as_f64().unwrap(), m["zeta"].as_f64().unwrap()))
        .collect()
}

/// `acoss era` on CSV records written here recovers ω and ζ of the known system: to
/// 1e-6 relative without noise (measured: 3e-15 in ω, 3e-13 in ζ — the CSV holds 17
/// significant digits, so only the Hankel SVD's rounding is left), and with 1 % RMS white
/// sensor noise (seed 42) within 2e-4 in ω and 3 % in ζ (measured: 3.4e-5 and 0.39 %; the
/// bounds leave a factor of about 6 for other seeds, and ERA's damping is the noisier
/// estimate, as Juang & Pappa 1985 report).
#[test]
fn era_recovers_a_known_three_mode_system_from_csv() {
    let dir = tempfile::tempdir().unwrap();
    let (recs, truth) = decays(0.0, 1);
    let got = era_modes(dir.path(), &recs, &[]);
    assert_eq!(got.len(), 3, "{got:?}");
    for ((w, z), (wt, zt)) in got.iter().zip(truth) {
        assert!((w / wt - 1.0).abs() < 1e-6, "ω {w} vs {wt}");
        assert!((z / zt - 1.0).abs() < 1e-6, "ζ {z} vs {zt}");
    }
    let dir = tempfile::tempdir().unwrap();
    let (recs, truth) = decays(0.01, 42);
    let got = era_modes(dir.path(), &recs, &["--order", "6"]);
    assert_eq!(got.len(), 3, "{got:?}");
    for ((w, z), (wt, zt)) in got.iter().zip(truth) {
        assert!((w / wt - 1.0).abs() < 2e-4, "noisy ω {w} vs {wt}");
        assert!((z / zt - 1.0).abs() < 0.03, "noisy ζ {z} vs {zt}");
    }
}

//! `acoss ocm simulate` and `acoss ocm identify` end to end: the round trip through the
//! files, the identified task file, and every bad input an exit 2 naming the file, the
//! field and the value (never a panic or exit 1).

use acoss_tests::acoss;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap()
}

fn example(name: &str) -> String {
    root().join("examples/ocm").join(name).to_str().unwrap().to_string()
}

#[test]
fn simulate_then_identify_writes_one_set_with_the_identified_task() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let out = tmp.path().join("out");
    let (d, o) = (data.to_str().unwrap(), out.to_str().unwrap());
    let r = acoss(&[
        "ocm",
        "simulate",
        "--task",
        &example("pursuit-k-s.toml"),
        "--runs",
        "6",
        "--out",
        d,
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    for f in [
        "covariance.csv",
        "sigma.csv",
        "describing-function.csv",
        "experiment.json",
    ] {
        assert!(data.join(f).exists(), "{f}");
    }
    let cov = |f: &str| data.join(f).to_str().unwrap().to_string();
    let r = acoss(&[
        "ocm",
        "identify",
        "--task",
        &example("pursuit-k-s-start.toml"),
        "--covariance",
        &cov("covariance.csv"),
        "--sigma",
        &cov("sigma.csv"),
        "--describing-function",
        &cov("describing-function.csv"),
        "--out",
        o,
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    for ext in ["rrd", "png", "csv", "json"] {
        assert!(out.join(format!("ocm-identify.{ext}")).exists(), "{ext}");
    }
    // The identified task file parses again and names its provenance.
    let text = std::fs::read_to_string(out.join("ocm-identify-task.toml")).unwrap();
    let tf = acoss_analyses::ocm::file::parse_task(&text, "identified").unwrap();
    assert!(text.contains("[provenance]") && text.contains("covariance.csv"));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("ocm-identify.json")).unwrap()).unwrap();
    assert_eq!(j["rank"].as_u64(), Some(8));
    let est = j["parameters"].as_array().unwrap();
    assert_eq!(est.len(), 8);
    // The file's operator is the estimate.
    assert!((tf.start.tau_s - est[0]["estimate"].as_f64().unwrap()).abs() < 1e-12);
    // Only a covariance: M_T alone has rank 4 of the 8 listed, said in the record.
    let out2 = tmp.path().join("out2");
    let r = acoss(&[
        "ocm",
        "identify",
        "--task",
        &example("pursuit-k-s-start.toml"),
        "--covariance",
        &cov("covariance.csv"),
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out2.join("ocm-identify.json")).unwrap()).unwrap();
    assert_eq!(j["rank"].as_u64(), Some(4));
    assert_eq!(j["converged"].as_bool(), Some(false));
    assert_eq!(j["sigma_defaulted"].as_bool(), Some(true));
    assert!(j["stop"].as_str().unwrap().contains("rank 4 of 8"));
}

#[test]
fn bad_task_and_statistics_files_exit_2_naming_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let w = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let good = std::fs::read_to_string(example("pursuit-k-s.toml")).unwrap();
    let cov4 = w(
        "cov.csv",
        "1,0,0.6,0.3\n0,2.25,-0.3,0.4\n0.6,-0.3,0.56,0\n0.3,0.4,0,1.2\n",
    );
    let cases: Vec<(String, Vec<String>, &str)> = vec![
        (
            w("schema.toml", &good.replace("acoss-ocm-task/1", "acoss-ocm-task/9")),
            vec![],
            "schema",
        ),
        (
            w("preset.toml", &good.replace("pursuit-k-s\"", "pursuit-k-s3\"")),
            vec![],
            "preset",
        ),
        (
            w("free.toml", &good.replace("\"tau_s\",", "\"tau_x\",")),
            vec![],
            "identify.free[0]",
        ),
        (
            w("index.toml", &good.replace("\"q[1]\"", "\"q[7]\"")),
            vec![],
            "index out of range",
        ),
        (
            w("tau.toml", &good.replace("tau_s = 0.13", "tau_s = -1.0")),
            vec![],
            "tau_s",
        ),
        (
            w(
                "db.toml",
                &good.replace("motor_noise_db = [-18.0]", "motor_noise_db = [99.0]"),
            ),
            vec![],
            "motor_noise_db[0]",
        ),
        (
            w(
                "len.toml",
                &good.replace("q = [2380.0, 377.0, 0.0, 0.0]", "q = [2380.0, 377.0]"),
            ),
            vec![],
            "q",
        ),
        (w("k.toml", &good.replace("k = 1.0", "k = -2.0")), vec![], "k"),
        (
            w("toml.toml", "schema = \"acoss-ocm-task/1\"\n[operator\n"),
            vec![],
            "TOML",
        ),
    ];
    let task = example("pursuit-k-s.toml");
    let stat_cases: Vec<(String, Vec<String>, &str)> = vec![
        (
            task.clone(),
            vec!["--covariance".into(), w("c3.csv", "1,0,0\n0,1,0\n0,0,1\n")],
            "3 numeric rows",
        ),
        (
            task.clone(),
            vec![
                "--covariance".into(),
                w(
                    "asym.csv",
                    "1,0,0.6,0.3\n0,2.25,-0.3,0.4\n0.5,-0.3,0.56,0\n0.3,0.4,0,1.2\n",
                ),
            ],
            "symmetric",
        ),
        (
            task.clone(),
            vec![
                "--covariance".into(),
                w("nan.csv", "1,0,0.6,0.3\n0,2.25,-0.3,0.4\n0.6,-0.3,x,0\n0.3,0.4,0,1.2\n"),
            ],
            "line 3, column 3",
        ),
        (
            task.clone(),
            vec![
                "--covariance".into(),
                w(
                    "neg.csv",
                    "-1,0,0.6,0.3\n0,2.25,-0.3,0.4\n0.6,-0.3,0.56,0\n0.3,0.4,0,1.2\n",
                ),
            ],
            "variance cannot be negative",
        ),
        (
            task.clone(),
            vec!["--describing-function".into(), w("df.csv", "omega,gain\n1,2\n")],
            "header must be",
        ),
        (
            task.clone(),
            vec![
                "--describing-function".into(),
                w(
                    "df0.csv",
                    "omega_rad_per_s,gain,gain_sigma,phase_deg,phase_sigma_deg,remnant,remnant_sigma\n1,1,0,0,1,1,1\n",
                ),
            ],
            "gain_sigma",
        ),
        (
            task.clone(),
            vec![
                "--covariance".into(),
                cov4.clone(),
                "--sigma".into(),
                w("sig.csv", "1,1,1,1\n1,1,1,1\n1,1,-1,1\n1,1,1,1\n"),
            ],
            "σ cannot be negative",
        ),
        (task.clone(), vec![], "give --covariance, --describing-function or both"),
        (
            task.clone(),
            vec!["--covariance".into(), d.join("missing.csv").to_str().unwrap().into()],
            "missing.csv",
        ),
    ];
    for (t, extra, fragment) in cases
        .into_iter()
        .map(|(t, _, f)| (t, vec!["--covariance".to_string(), cov4.clone()], f))
        .chain(stat_cases)
    {
        let mut args = vec!["ocm".to_string(), "identify".into(), "--task".into(), t.clone()];
        args.extend(extra);
        args.extend(["--out".into(), d.join("o").to_str().unwrap().to_string()]);
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let r = acoss(&a);
        assert_eq!(r.code, 2, "{a:?}: {}", r.stderr);
        assert!(
            r.stderr.contains(fragment),
            "{a:?}: expected `{fragment}` in {}",
            r.stderr
        );
        assert_eq!(r.stderr.trim().lines().count(), 1, "{a:?}: one line: {}", r.stderr);
    }
    // Out-of-range options are refused by clap with the range.
    let r = acoss(&[
        "ocm",
        "simulate",
        "--task",
        &task,
        "--dt",
        "1",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2);
    let r = acoss(&[
        "ocm",
        "simulate",
        "--task",
        &task,
        "--runs",
        "1",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2);
    // Nothing was written by the failed runs.
    assert!(!d.join("o").exists());
}

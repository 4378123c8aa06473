//! `acoss simulate` and `acoss identify` end to end (issue 14): the record round trip
//! through the files (CSV with the design in comments, UFF 58 read back), the identified
//! model file, and every bad input an exit 2 with one line naming the file, field or
//! option and the value; a failed run writes nothing.

use acoss_tests::acoss;

#[test]
fn simulate_then_identify_writes_the_record_and_the_identified_model() {
    let tmp = tempfile::tempdir().unwrap();
    let (sim, id) = (tmp.path().join("sim"), tmp.path().join("id"));
    let r = acoss(&[
        "simulate",
        "--model",
        "acoss2-baseline",
        "--r0",
        "0",
        "--actuator-error",
        "0",
        "--duration",
        "20",
        "--out",
        sim.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(sim.join("record.csv")).unwrap();
    assert!(text.contains("# r0 = 0e0") && text.contains("# output = position"));
    let rec = acoss_analyses::records::parse_csv(&text, "record.csv", None).unwrap();
    assert_eq!(rec.n_samples(), 4000);
    assert_eq!(rec.channels.len(), 6);
    assert!((rec.dt_s - 0.005).abs() < 1e-12);
    // The UFF 58 copy holds the same samples (E20.12 rounding: 1e-11 relative).
    let uff = std::fs::read(sim.join("record.uff")).unwrap();
    let u = acoss_analyses::formats::uff::read(&uff, "record.uff").unwrap();
    let recs = acoss_analyses::formats::import::uff_records(&u, "record.uff").unwrap();
    assert_eq!(recs.len(), 1);
    let back = &recs[0];
    assert_eq!(back.n_samples(), 4000);
    for j in 0..6 {
        let (a, b) = (rec.column(j), back.column(j));
        let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(
            a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= 1e-11 * scale),
            "channel {j}"
        );
    }
    // The UFF copy names its channels as the CSV does, and identifies the same.
    assert_eq!(
        back.channels.iter().map(|c| c.name.clone()).collect::<Vec<_>>(),
        rec.channels.iter().map(|c| c.name.clone()).collect::<Vec<_>>()
    );
    // Identify modes 9 and 10 from a start 0.3 % off in ω and 20 % in ζ: the noise-free
    // record gives the truth back (to 1e-6 relative, as the analyses' round trip).
    let truth = acoss_analyses::model::ModalModel::from_toml_str(acoss_assets::ACOSS2_BASELINE.text).unwrap();
    let mut start = truth.clone();
    for m in start.modes.iter_mut().filter(|m| m.id == 9 || m.id == 10) {
        m.omega_rad_per_s *= 1.003;
        m.zeta *= 1.2;
    }
    let sp = tmp.path().join("start.toml");
    std::fs::write(&sp, start.to_toml_string()).unwrap();
    for (filter, file) in [("none", "record.csv"), ("kalman", "record.csv"), ("none", "record.uff")] {
        let mut args = vec![
            "identify",
            sim.join(file).to_str().unwrap().to_string().leak() as &str,
            "--model",
            sp.to_str().unwrap(),
            "--modes",
            "9,10",
            "--filter",
            filter,
            "--out",
            id.to_str().unwrap(),
        ];
        if filter == "kalman" {
            args.extend(["--r0", "1e-24", "--w0", "1e-16"]);
        }
        if file.ends_with(".uff") {
            // No design comments in a universal file: R is estimated; give it as the CSV's.
            args.extend(["--r0", "1e-24"]);
        }
        let r = acoss(&args);
        assert_eq!(r.code, 0, "{filter}: {}", r.stderr);
        let got = acoss_analyses::model::ModalModel::from_toml_str(
            &std::fs::read_to_string(id.join("identified.toml")).unwrap(),
        )
        .unwrap();
        assert!(got.provenance.notes.iter().any(|n| n.contains(file)));
        for idm in [9, 10] {
            let (a, b) = (got.mode(idm).unwrap(), truth.mode(idm).unwrap());
            assert!(
                (a.omega_rad_per_s / b.omega_rad_per_s - 1.0).abs() < 1e-6,
                "{filter} mode {idm} ω {}",
                a.omega_rad_per_s
            );
            assert!((a.zeta / b.zeta - 1.0).abs() < 1e-6, "{filter} mode {idm} ζ {}", a.zeta);
        }
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(id.join("identify.json")).unwrap()).unwrap();
        assert!(!j["parameters"].as_array().unwrap().is_empty());
    }
}

/// A rigid-body mode from the model file through both commands: the baseline roll axis
/// (SISO) with a rigid-body roll mode added (ω = ζ = 0, b = c = 1/√I, I = 4·10⁶ kg·m²,
/// synthetic), a noise-free TS2/rate record, the identification started with the rigid
/// body's coefficient 20 % off and mode 9 0.3 % off: `identified.toml` keeps ω = ζ = 0 for
/// the rigid body and gives its product cb and mode 9's ω to 1e-6.
#[test]
fn a_rigid_body_mode_is_identified_from_a_record() {
    let tmp = tempfile::tempdir().unwrap();
    let (sim, id) = (tmp.path().join("sim"), tmp.path().join("id"));
    let m = acoss_analyses::model::ModalModel::from_toml_str(acoss_assets::ACOSS2_BASELINE.text).unwrap();
    let ids = m.group("roll").unwrap().modes.clone();
    let mut truth = m.with_modes(&ids).siso(0, 0);
    let mut rigid = truth.modes[0].clone();
    rigid.id = 1;
    rigid.omega_rad_per_s = 0.0;
    rigid.zeta = 0.0;
    rigid.isolator = false;
    rigid.b = vec![1.0 / 4.0e6f64.sqrt()];
    rigid.c = rigid.b.clone();
    rigid.label = Some("rigid-body roll (synthetic)".into());
    truth.modes.insert(0, rigid);
    let tp = tmp.path().join("truth.toml");
    std::fs::write(&tp, truth.to_toml_string()).unwrap();
    let r = acoss(&[
        "simulate",
        "--model",
        tp.to_str().unwrap(),
        "--test-signal",
        "ts2",
        "--output",
        "rate",
        "--r0",
        "0",
        "--actuator-error",
        "0",
        "--duration",
        "30",
        "--out",
        sim.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let mut start = truth.clone();
    start.modes[0].b[0] *= 1.2;
    start.modes[0].c[0] *= 1.2;
    start.modes.iter_mut().find(|m| m.id == 9).unwrap().omega_rad_per_s *= 1.003;
    let sp = tmp.path().join("start.toml");
    std::fs::write(&sp, start.to_toml_string()).unwrap();
    let r = acoss(&[
        "identify",
        sim.join("record.csv").to_str().unwrap(),
        "--model",
        sp.to_str().unwrap(),
        "--modes",
        "1,9",
        "--out",
        id.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let got =
        acoss_analyses::model::ModalModel::from_toml_str(&std::fs::read_to_string(id.join("identified.toml")).unwrap())
            .unwrap();
    let (g, t) = (got.mode(1).unwrap(), truth.mode(1).unwrap());
    assert_eq!((g.omega_rad_per_s, g.zeta), (0.0, 0.0));
    let cb = |m: &acoss_analyses::model::Mode| m.c[0] * m.b[0];
    assert!((cb(g) / cb(t) - 1.0).abs() < 1e-6, "cb {} vs {}", cb(g), cb(t));
    let w9 = got.mode(9).unwrap().omega_rad_per_s / truth.mode(9).unwrap().omega_rad_per_s;
    assert!((w9 - 1.0).abs() < 1e-6, "ω₉ ratio {w9}");
}

#[test]
fn bad_inputs_exit_2_naming_what_is_wrong_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let w = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let good = w(
        "good.csv",
        "# output = position\ntime (s),T_44x (N·m),x_44 (rad)\n0,1,0\n0.005,-1,0\n0.01,1,0\n0.015,0,0\n0.02,1,0\n0.025,0,0\n0.03,1,0\n0.035,0,0\n0.04,1,0\n0.045,1,0\n0.05,0,0\n",
    );
    let missing = w("missing.csv", "time (s),u (N·m),x_44 (rad)\n0,1,0\n0.005,-1,0\n");
    let nan = w("nan.csv", "time (s),T_44x (N·m),x_44 (rad)\n0,1,0\n0.005,nan,0\n");
    let short = w("short.csv", "time (s),T_44x (N·m),x_44 (rad)\n0,1,0\n0.005,-1,0\n");
    let badout = w(
        "badout.csv",
        "# output = velocity\ntime (s),T_44x (N·m),x_44 (rad)\n0,1,0\n0.005,-1,0\n",
    );
    let roll = {
        let m = acoss_analyses::model::ModalModel::from_toml_str(acoss_assets::ACOSS2_BASELINE.text).unwrap();
        let ids = m.group("roll").unwrap().modes.clone();
        let mut r = m.with_modes(&ids).siso(0, 0);
        r.outputs[0].name = "x_44".into();
        w("roll.toml", &r.to_toml_string())
    };
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["identify", &missing, "--model", &roll, "--out", o],
            "no column `T_44x`",
        ),
        (vec!["identify", &nan, "--model", &roll, "--out", o], "line 3"),
        (vec!["identify", &short, "--model", &roll, "--out", o], "at least 10"),
        (
            vec!["identify", &badout, "--model", &roll, "--out", o],
            "# output = velocity",
        ),
        (
            vec!["identify", &good, "--model", &roll, "--filter", "kalman", "--out", o],
            "--w0",
        ),
        (
            vec![
                "identify",
                &good,
                "--model",
                &roll,
                "--filter",
                "kalman-from-rest",
                "--out",
                o,
            ],
            "--w0",
        ),
        (
            vec![
                "identify", &good, "--model", &roll, "--filter", "kalman", "--w0", "1e-3", "--out", o,
            ],
            "--r0",
        ),
        (
            vec!["identify", &good, "--model", &roll, "--modes", "99", "--out", o],
            "no mode 99",
        ),
        (
            vec!["identify", &good, "--model", &roll, "--add-together", "5", "--out", o],
            "--add-together",
        ),
        (
            vec![
                "identify",
                &good,
                "--model",
                &roll,
                "--method",
                "add-one-mode",
                "--add-together",
                "-1",
                "--out",
                o,
            ],
            "--add-together",
        ),
        (
            vec!["identify", "nonexistent.csv", "--model", &roll, "--out", o],
            "nonexistent.csv",
        ),
        (
            vec!["identify", &good, "--model", "nonexistent.toml", "--out", o],
            "nonexistent.toml",
        ),
        (
            vec!["simulate", "--model", &roll, "--duration", "-1", "--out", o],
            "--duration",
        ),
        (
            vec!["simulate", "--model", &roll, "--sample-rate", "0", "--out", o],
            "--sample-rate",
        ),
        (
            vec!["simulate", "--model", &roll, "--actuator-error", "2", "--out", o],
            "--actuator-error",
        ),
        (
            vec![
                "simulate",
                "--model",
                &roll,
                "--duration",
                "1e6",
                "--sample-rate",
                "1e6",
                "--out",
                o,
            ],
            "duration",
        ),
        (
            vec![
                "simulate",
                "--model",
                &roll,
                "--w0",
                "1",
                "--actuator-error",
                "0.1",
                "--out",
                o,
            ],
            "--actuator-error",
        ),
        (
            vec!["simulate", "--model", &roll, "--name", "../x", "--out", o],
            "--name",
        ),
    ];
    for (args, needle) in cases {
        let r = acoss(&args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(needle), "{args:?}: {}", r.stderr);
        assert!(!r.stderr.contains("panicked"), "{args:?}");
        assert!(
            !out.exists() || std::fs::read_dir(&out).unwrap().next().is_none(),
            "{args:?} wrote files"
        );
    }
}

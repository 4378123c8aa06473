//! Hostile input (issue 17): every failure the issue lists, as a table of cases — input →
//! expected exit code and a fragment of the one-line message. None panics, hangs (each
//! case under 10 s) or exits 1.

use acoss_tests::acoss;
use std::path::Path;

/// A copy of the embedded ACOSS II advanced model with `edit` applied to its text.
fn variant(dir: &Path, name: &str, edit: &dyn Fn(&str) -> String) -> String {
    let base = acoss_assets::model("acoss2-advanced").unwrap();
    let p = dir.join(name);
    std::fs::write(&p, edit(base.text)).unwrap();
    p.to_str().unwrap().to_string()
}

/// Replaces the value of `field` in the first mode.
fn first_mode(field: &'static str, value: &'static str) -> impl Fn(&str) -> String {
    move |t: &str| {
        let i = t.find("[[modes]]").unwrap();
        let j = i + t[i..].find(&format!("{field} =")).unwrap();
        let k = j + t[j..].find('\n').unwrap();
        format!("{}{field} = {value}{}", &t[..j], &t[k..])
    }
}

/// Replaces the first entry of the first mode's b.
fn first_b(value: &'static str) -> impl Fn(&str) -> String {
    move |t: &str| {
        let i = t.find("[[modes]]").unwrap();
        let j = i + t[i..].find("b = [").unwrap() + 5;
        let k = j + t[j..].find(',').unwrap();
        format!("{}{value}{}", &t[..j], &t[k..])
    }
}

struct Case {
    args: Vec<String>,
    code: i32,
    fragment: &'static str,
}

fn case(args: &[&str], code: i32, fragment: &'static str) -> Case {
    Case {
        args: args.iter().map(|s| s.to_string()).collect(),
        code,
        fragment,
    }
}

#[test]
fn hostile_inputs_exit_2_with_the_reason() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let m = |name: &str, edit: &dyn Fn(&str) -> String| variant(d, name, edit);
    let w_huge = m("w1e308.toml", &first_mode("omega_rad_per_s", "1e308"));
    let w_155 = m("w1e155.toml", &first_mode("omega_rad_per_s", "1e155"));
    let w_sub = m("w5e-324.toml", &first_mode("omega_rad_per_s", "5e-324"));
    let w_neg0 = m("wneg0.toml", &first_mode("omega_rad_per_s", "-0.0"));
    let z_huge = m("z1e308.toml", &first_mode("zeta", "1e308"));
    let z_2 = m("z2.toml", &first_mode("zeta", "2.0"));
    let z_all1 = m("zall1.toml", &|t: &str| {
        t.lines()
            .map(|l| {
                if l.starts_with("zeta =") {
                    "zeta = 1.0".to_string()
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    });
    let all_w0 = m("allw0.toml", &|t: &str| {
        t.lines()
            .map(|l| {
                if l.starts_with("omega_rad_per_s =") {
                    "omega_rad_per_s = 0.0".to_string()
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    });
    let b0 = m("b0.toml", &first_b("0.0"));
    let b_neg0 = m("bneg0.toml", &first_b("-0.0"));
    let b_sub = m("bsub.toml", &first_b("5e-324"));
    let b_huge = m("bhuge.toml", &first_b("1e308"));
    let b_max = m("b_max.toml", &first_b("1e20"));
    let w_min = m("w_min.toml", &first_mode("omega_rad_per_s", "1e-9"));
    let one = d.join("one.toml");
    assert_eq!(
        acoss(&["model", "synthetic", "--modes", "1", "--out", one.to_str().unwrap()]).code,
        0
    );
    let one = one.to_str().unwrap();
    let file = d.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let file = file.to_str().unwrap();
    let structure = |name: &str, edit: &dyn Fn(&str) -> String| {
        let base =
            std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/truss.toml")).unwrap();
        let p = d.join(name);
        std::fs::write(&p, edit(&base)).unwrap();
        p.to_str().unwrap().to_string()
    };
    let bad_box = structure("box.toml", &|t: &str| {
        t.replace("half_size = [0.1, 0.5, 0.7]", "half_size = [-1, 0.5, nan]")
    });
    let bad_kind = structure("kind.toml", &|t: &str| {
        t.replace("kind = \"sensor\"", "kind = \"laser\"")
    });
    let truss = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/truss.toml");
    let truss = truss.to_str().unwrap();
    let big = d.join("big.toml");
    std::fs::write(&big, vec![b'#'; 17 << 20]).unwrap();
    let big = big.to_str().unwrap();

    let cases = vec![
        // Extreme values in the model (ω, ζ, b): refused at load, naming the field.
        case(
            &["run", "fig-2-10", "--model", &w_huge, "--out", o],
            2,
            "omega_rad_per_s` = 1e308",
        ),
        case(
            &["run", "fig-2-10", "--model", &w_155, "--out", o],
            2,
            "between 1e-9 and 1e9 rad/s",
        ),
        case(
            &["run", "errors-advanced", "--model", &w_huge, "--out", o],
            2,
            "omega_rad_per_s",
        ),
        case(
            &["run", "errors-advanced", "--model", &w_sub, "--out", o],
            2,
            "4.94066e-324",
        ),
        case(
            &["run", "fig-3-9", "--model", &w_huge, "--out", o],
            2,
            "omega_rad_per_s",
        ),
        case(
            &["run", "errors-advanced", "--model", &w_neg0, "--out", o],
            2,
            "ω = 0 rad/s",
        ),
        case(&["run", "fig-2-10", "--model", &z_huge, "--out", o], 2, "zeta` = 1e308"),
        case(
            &["run", "fig-6-3", "--model", &b_sub, "--out", o],
            2,
            "b[0]` = 4.94066e-324",
        ),
        case(&["run", "fig-6-3", "--model", &b_huge, "--out", o], 2, "b[0]` = 1e308"),
        case(&["run", "fig-3-9", "--model", &b_huge, "--out", o], 2, "1e-100 .. 1e20"),
        // At the edges of the ranges: refused with the reason, not exit 1.
        case(
            &["run", "likelihood-advanced", "--model", &b_max, "--out", o],
            2,
            "b_max.toml",
        ),
        case(
            &["run", "likelihood-advanced", "--model", &w_min, "--out", o],
            2,
            "below the rounding of 1",
        ),
        case(&["run", "fig-5-2", "--model", &b_huge, "--out", o], 2, "b[0]"),
        case(&["run", "fig-6-3", "--model", &z_2, "--out", o], 2, "must be < 1"),
        case(&["run", "fig-6-3", "--model", &z_all1, "--out", o], 2, "must be < 1"),
        // A zero influence coefficient: the likelihood has no well-defined minimum.
        case(
            &["run", "fig-6-3", "--model", &b0, "--out", o],
            2,
            "no well-defined minimum",
        ),
        case(
            &["run", "fig-6-3", "--model", &b_neg0, "--out", o],
            2,
            "no well-defined minimum",
        ),
        case(&["run", "fig-6-3", "--model", one, "--out", o], 2, "at least 2 modes"),
        // Option ranges, checked when the command line is read.
        case(
            &["run", "table-6-3", "--t-id", "5e-324", "--out", o],
            2,
            "outside the range 0.001 .. 1e7 s",
        ),
        case(
            &["run", "fig-6-6", "--q", "1e15", "--out", o],
            2,
            "outside the range 1 .. 1e14",
        ),
        case(&["run", "fig-6-6", "--q", "1e308", "--out", o], 2, "--q"),
        case(&["run", "table-6-4", "--u0", "5e-324", "--out", o], 2, "--u0"),
        case(&["run", "table-6-4", "--r0", "5e-324", "--out", o], 2, "--r0"),
        case(
            &["run", "fig-4-4", "--sample-rate", "1e-300", "--out", o],
            2,
            "--sample-rate",
        ),
        case(
            &["run", "fig-4-4", "--w0-filter", "1e308", "--out", o],
            2,
            "--w0-filter",
        ),
        case(&["run", "fig-6-9", "--bandwidth", "1e6", "--out", o], 2, "--bandwidth"),
        case(
            &["run", "cases-closed-loop", "--lqr-weight", "1e308", "--out", o],
            2,
            "--lqr-weight",
        ),
        case(
            &["run", "cases-closed-loop", "--lqr-weight", "0", "--out", o],
            2,
            "--lqr-weight",
        ),
        case(
            &["run", "cases-era", "--era-order", "2", "--out", o],
            2,
            "option --era-order = 2",
        ),
        case(&["lqg", "acoss2-advanced", "--q", "1e15", "--out", o], 2, "--q"),
        case(
            &["sigma", "acoss2-advanced", "--omega-min", "1e-300", "--out", o],
            2,
            "--omega-min",
        ),
        // Messages that named the wrong cause.
        case(
            &["run", "fig-6-6", "--model", &all_w0, "--out", o],
            2,
            "rigid-body modes",
        ),
        case(
            &["run", "fig-6-6", "--rom-cutoff", "0.5", "--out", o],
            2,
            "option --rom-cutoff = 0.5",
        ),
        // The output place: exit 2 naming the path.
        case(
            &["run", "fig-3-9", "--out", "/proc/acoss-nowhere"],
            2,
            "/proc/acoss-nowhere",
        ),
        case(&["run", "fig-3-9", "--out", file], 2, "a-file"),
        // Structure files.
        case(&["model", "show", truss], 0, ""),
        case(&["modes", &bad_box, "--out", o], 2, "half_size"),
        case(&["modes", &bad_kind, "--out", o], 2, "laser"),
        // Limits.
        case(&["model", "show", big], 2, "at most 16 MiB"),
    ];
    let mut failures = Vec::new();
    for c in &cases {
        let args: Vec<&str> = c.args.iter().map(String::as_str).collect();
        let t = std::time::Instant::now();
        let r = acoss(&args);
        let secs = t.elapsed().as_secs_f64();
        let msg = if c.code == 0 { &r.stdout } else { &r.stderr };
        let ok = r.code == c.code && msg.contains(c.fragment) && secs < 10.0 && !r.stderr.contains('\u{1b}');
        if !ok {
            failures.push(format!("{args:?}: exit {} in {secs:.1} s, {}", r.code, r.stderr.trim()));
        }
        if c.code == 2 {
            // One message (clap adds its usage hint below its own).
            assert!(
                r.stderr.lines().next().is_some_and(|l| l.starts_with("error: ")),
                "{args:?}: {}",
                r.stderr
            );
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    // `model show` recognises a structure file.
    let r = acoss(&["model", "show", truss]);
    assert!(r.stdout.starts_with("structure example-truss"), "{}", r.stdout);
}

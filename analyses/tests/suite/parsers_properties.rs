//! Bounded property tests of the parsers (issue 17; the long runs are the cargo-fuzz
//! targets in `fuzz/`): arbitrary bytes give a value or an error, never a panic; what the
//! writers write reads back with the same numbers.

use acoss_analyses::cases::shapes::StructureModes;
use acoss_analyses::formats::{mat, op4, uff};
use acoss_analyses::model::{InputChannel, ModalModel, Mode, ModelFormat, OutputChannel, OutputKind, Provenance};
use acoss_analyses::records::parse_csv;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

// Seeded property tests rather than proptest: proptest's `std` feature turns on
// regex-syntax's `default` feature, which the `cargo run` build does not have, and that
// would compile the regex stack (and what depends on it in the Rerun SDK) twice — the
// README's two commands share one build (issue 17).
const CASES: usize = 256;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A number in a model's domain (0, or a magnitude in 1e-6 .. 1e6, either sign).
fn coef(r: &mut ChaCha8Rng) -> f64 {
    if r.random_range(0..5) == 0 {
        return 0.0;
    }
    let v = 10f64.powf(r.random_range(-6.0..6.0));
    if r.random() { -v } else { v }
}

fn model(r: &mut ChaCha8Rng) -> ModalModel {
    let (n, m, p) = (r.random_range(1..6), r.random_range(1..4), r.random_range(1..4));
    ModalModel {
        name: "prop".into(),
        title: String::new(),
        ilas: false,
        provenance: Provenance {
            document: String::new(),
            seed: String::new(),
            tables: vec![],
            notes: vec![],
        },
        inputs: (0..m)
            .map(|j| InputChannel {
                name: format!("u{j}"),
                unit: "N".into(),
                description: String::new(),
            })
            .collect(),
        outputs: (0..p)
            .map(|k| OutputChannel {
                name: format!("y{k}"),
                unit: "m".into(),
                kind: OutputKind::Position,
                description: String::new(),
            })
            .collect(),
        modes: (0..n)
            .map(|i| Mode {
                id: i as u32 + 1,
                omega_rad_per_s: 10f64.powf(r.random_range(-3.0..6.0)),
                zeta: r.random_range(1e-6..0.9),
                b: (0..m).map(|_| coef(r)).collect(),
                c: (0..p).map(|_| coef(r)).collect(),
                label: None,
                isolator: false,
                source: None,
                note: None,
                printed_b_mag: None,
                printed_c_mag: None,
            })
            .collect(),
        groups: vec![],
    }
}

/// Text of up to 400 characters: printable ASCII with the TOML/CSV/JSON punctuation
/// over-represented, newlines, and some non-ASCII.
fn text(r: &mut ChaCha8Rng) -> String {
    const PUNCT: &[char] = &[
        '[', ']', '{', '}', '=', ',', '"', '.', '-', 'e', '\n', ' ', '#', ':', '0', '1', '9', 'ω', 'é',
    ];
    let n = r.random_range(0..400);
    (0..n)
        .map(|_| {
            if r.random_range(0..3) == 0 {
                PUNCT[r.random_range(0..PUNCT.len())]
            } else {
                char::from(r.random_range(32u8..127))
            }
        })
        .collect()
}

/// A model written as TOML loads back with the same numbers (shortest round-trip float
/// formatting: exact).
#[test]
fn model_toml_round_trip() {
    let mut r = rng(1);
    for _ in 0..CASES {
        let m = model(&mut r);
        let back = ModalModel::parse(&m.to_toml_string(), ModelFormat::Toml).unwrap();
        assert_eq!(back.n_modes(), m.n_modes());
        for (a, b) in back
            .sorted_by_frequency()
            .modes
            .iter()
            .zip(m.sorted_by_frequency().modes.iter())
        {
            assert_eq!(
                (a.omega_rad_per_s, a.zeta, &a.b, &a.c),
                (b.omega_rad_per_s, b.zeta, &b.b, &b.c)
            );
        }
    }
}

/// Arbitrary text, and valid files with one line changed: a model, a structure, a record
/// or an error.
#[test]
fn text_parsers_never_panic() {
    let mut r = rng(2);
    let model_text = acoss_assets::model("acoss2-advanced").unwrap().text;
    let structure = include_str!("../../../examples/truss.toml");
    for _ in 0..CASES {
        let s = text(&mut r);
        let _ = ModalModel::parse(&s, ModelFormat::Toml);
        let _ = ModalModel::parse(&s, ModelFormat::Json);
        let _ = StructureModes::from_toml(&s);
        let _ = parse_csv(&s, "p.csv", None);
        let _ = acoss_analyses::lti::file::StateSpaceFile::parse(&s, false);
        for base in [model_text, structure] {
            let mut lines: Vec<&str> = base.lines().collect();
            let k = r.random_range(0..lines.len());
            lines[k] = &s;
            let t = lines.join("\n");
            let _ = ModalModel::parse(&t, ModelFormat::Toml);
            let _ = StructureModes::from_toml(&t);
        }
    }
}

/// Arbitrary bytes, and a UFF dataset header followed by arbitrary bytes: a file or an
/// error naming the file.
#[test]
fn binary_readers_never_panic() {
    let mut r = rng(3);
    for i in 0..CASES {
        let n = r.random_range(0..2048);
        let b: Vec<u8> = (0..n).map(|_| r.random()).collect();
        for e in [
            uff::read(&b, "p.uff").err(),
            op4::read(&b, "p.op4").err(),
            mat::read(&b, "p.mat").err(),
        ]
        .into_iter()
        .flatten()
        {
            assert!(e.to_string().starts_with("p."), "{e}");
        }
        let mut t = format!("    -1\n{:>6}\n", [15, 55, 58, 82, 2411, 2412, 2414][i % 7]).into_bytes();
        t.extend_from_slice(&b);
        let _ = uff::read(&t, "p.uff");
    }
}

/// UFF 58 (E20.12, 13 digits) and OP4 ASCII (E24.16, 17 digits: exact) read back.
#[test]
fn writers_round_trip() {
    let mut r = rng(4);
    for _ in 0..CASES {
        let v: Vec<f64> = (0..r.random_range(1..60)).map(|_| r.random_range(-1e6..1e6)).collect();
        let dx = r.random_range(1e-4..1.0);
        let text = uff::write_58_real(
            ["p", "NONE", "NONE", "NONE", "NONE"],
            1,
            (1, 3),
            (1, 3),
            0.0,
            dx,
            &v,
            [("Time", "s"), ("Displacement", "m")],
        );
        let f = uff::read(text.as_bytes(), "p.uff").unwrap();
        let uff::Dataset::Function(rec) = &f.datasets[0] else {
            panic!("58 expected")
        };
        let big = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        for (a, b) in rec.data.iter().zip(&v) {
            assert!((a - b).abs() <= 1e-12 * big.max(1e-300), "{a} vs {b}");
        }
        let o = op4::read(op4::write_ascii(&[("p", v.len(), 1, &v)]).as_bytes(), "p.op4").unwrap();
        assert_eq!(o[0].dense_re().unwrap(), v);
    }
}

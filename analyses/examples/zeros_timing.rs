use acoss_analyses::lti::ss::StateSpace;
use acoss_analyses::lti::zeros::invariant_zeros;
use acoss_analyses::synthetic::{SyntheticSpec, modal_model};
use std::io::Write;
fn main() {
    let model = modal_model(&SyntheticSpec::new(500, 6, 6).omega_range(0.5, 500.0));
    let ss = StateSpace::from_modal(&model);
    let t = std::time::Instant::now();
    let z = invariant_zeros(&ss.a, &ss.b, &ss.c, &ss.d).unwrap();
    eprintln!("zeros {} in {:?}", z.finite.len(), t.elapsed());
    let dump = |name: &str, m: &faer::Mat<f64>| {
        let mut f = std::fs::File::create(format!("/tmp/{name}.txt")).unwrap();
        for i in 0..m.nrows() { let r: Vec<String> = (0..m.ncols()).map(|j| format!("{:e}", m[(i, j)])).collect(); writeln!(f, "{}", r.join(" ")).unwrap(); }
    };
    dump("A", &ss.a); dump("B", &ss.b); dump("C", &ss.c); dump("D", &ss.d);
    let mut f = std::fs::File::create("/tmp/zeros_rust.txt").unwrap();
    for x in &z.finite { writeln!(f, "{:e} {:e}", x.re, x.im).unwrap(); }
}

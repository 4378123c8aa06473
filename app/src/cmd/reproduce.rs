//! `acoss reproduce`: every runnable id into one directory, with a progress bar.

use crate::catalog::{Kind, entries};
use crate::cli::ReproduceArgs;
use crate::cmd::run::run_entry;
use crate::context::{AnalysisOptions, Ctx};
use crate::timing::{Stopwatch, Timing};
use acoss_viz::index::{IndexEntry, index_html};
use indicatif::{ProgressBar, ProgressStyle};

/// Runs `acoss reproduce`.
pub fn run(args: ReproduceArgs, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
    let mut ctx = Ctx::new(AnalysisOptions::default())?;
    ctx.show_progress = false;
    let ctx = ctx;
    let todo: Vec<_> = entries()
        .into_iter()
        .filter(|e| e.runnable())
        .filter(|e| args.only.as_deref().is_none_or(|p| e.id.starts_with(p)))
        .collect();
    let bar = ProgressBar::new(todo.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let clock = Stopwatch::start();
    // As many analyses at once as the machine has threads, the longest first by the
    // times the directory's records hold from an earlier run (catalogue order without):
    // the last ones to finish are then short. Each analysis is independent and
    // deterministic, so the order changes no file.
    let previous = |id: &str| -> f64 {
        std::fs::read_to_string(args.out.join(format!("{id}.json")))
            .ok()
            .and_then(|t| serde_json::from_str::<Timed>(&t).ok())
            .and_then(|t| t.timing)
            .map_or(f64::INFINITY, |t| t.wall_s)
    };
    let mut order: Vec<(usize, f64)> = todo.iter().enumerate().map(|(i, e)| (i, previous(e.id))).collect();
    order.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let lanes = rayon::current_num_threads().clamp(1, todo.len().max(1));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let running: std::sync::Mutex<Vec<&str>> = std::sync::Mutex::new(Vec::new());
    let results: std::sync::Mutex<Vec<(usize, anyhow::Result<crate::cmd::run::Written>)>> =
        std::sync::Mutex::new(Vec::new());
    let lock = |m: &std::sync::Mutex<Vec<&str>>| {
        let v = m.lock().unwrap_or_else(|p| p.into_inner());
        v.join(", ")
    };
    std::thread::scope(|s| {
        for _ in 0..lanes {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&(i, _)) = order.get(k) else { break };
                    let e = &todo[i];
                    running.lock().unwrap_or_else(|p| p.into_inner()).push(e.id);
                    bar.set_message(lock(&running));
                    let r = run_entry(e, &ctx, &args.out);
                    running.lock().unwrap_or_else(|p| p.into_inner()).retain(|x| *x != e.id);
                    bar.set_message(lock(&running));
                    results.lock().unwrap_or_else(|p| p.into_inner()).push((i, r));
                    bar.inc(1);
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap_or_else(|p| p.into_inner());
    results.sort_by_key(|r| r.0);
    let mut failures = Vec::new();
    let mut written = 0usize;
    let mut times = Vec::new();
    for (i, r) in results {
        let e = &todo[i];
        match r {
            Ok(w) => {
                written += w.paths.len();
                times.push((e.id, w.analysis, w.files));
            }
            Err(err) => failures.push(format!("{}: {err:#}", e.id)),
        }
    }
    bar.finish_and_clear();
    write_index(&args.out, args.only.as_deref())?;
    let total = clock.read();
    writeln!(
        out,
        "{} analyses, {written} files in {}",
        todo.len(),
        args.out.display()
    )?;
    write!(out, "{}", slowest_table(&mut times, &total, 10))?;
    if failures.is_empty() {
        Ok(())
    } else {
        anyhow::bail!(
            "{} of {} analyses failed:\n  {}",
            failures.len(),
            todo.len(),
            failures.join("\n  ")
        )
    }
}

fn secs(t: Option<f64>) -> String {
    t.map_or_else(|| "—".into(), |t| format!("{t:.1}"))
}

/// The slowest `n` analyses (wall-clock time of the analysis plus its files) and the total.
pub fn slowest_table(times: &mut [(&str, Timing, Timing)], total: &Timing, n: usize) -> String {
    times.sort_by(|a, b| (b.1.wall_s + b.2.wall_s).total_cmp(&(a.1.wall_s + a.2.wall_s)));
    let width = times.iter().take(n).map(|t| t.0.len()).max().unwrap_or(2).max(8);
    let mut s = format!(
        "{:<width$}  {:>10}  {:>9}  {:>9}\n",
        "slowest", "analysis s", "cpu s", "files s"
    );
    for (id, a, f) in times.iter().take(n) {
        s.push_str(&format!(
            "{id:<width$}  {:>10.1}  {:>9}  {:>9.1}\n",
            a.wall_s,
            secs(a.cpu_s),
            f.wall_s
        ));
    }
    let sum = |f: &dyn Fn(&(&str, Timing, Timing)) -> f64| times.iter().map(f).sum::<f64>();
    s.push_str(&format!(
        "{:<width$}  {:>10.1}  {:>9}  {:>9.1}\n",
        format!("total ({})", times.len()),
        sum(&|t| t.1.wall_s),
        secs(total.cpu_s),
        sum(&|t| t.2.wall_s)
    ));
    s.push_str(&format!("wall clock {:.1} s\n", total.wall_s));
    s
}

/// The timing member of a record.
#[derive(serde::Deserialize)]
struct Timed {
    timing: Option<Timing>,
}

/// Writes `index.html`: every catalogue item (runnable or not) with the files present.
pub fn write_index(dir: &std::path::Path, only: Option<&str>) -> anyhow::Result<()> {
    let items: Vec<IndexEntry> = entries()
        .into_iter()
        .filter(|e| only.is_none_or(|p| e.id.starts_with(p)))
        .map(|e| {
            let exts: &[&str] = match e.kind {
                Kind::Figure => &["png", "rrd", "csv", "json"],
                Kind::Table => &["md", "csv", "json"],
            };
            let files: Vec<String> = exts
                .iter()
                .map(|x| format!("{}.{x}", e.id))
                .filter(|f| dir.join(f).exists())
                .collect();
            let record: Option<serde_json::Value> = std::fs::read_to_string(dir.join(format!("{}.json", e.id)))
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok());
            let time_s = record
                .as_ref()
                .and_then(|r| serde_json::from_value::<Timed>(r.clone()).ok())
                .and_then(|t| t.timing)
                .map(|t| (t.wall_s, t.cpu_s));
            IndexEntry {
                id: e.id.to_string(),
                kind: e.kind.as_str().to_string(),
                reproduces: e.reproduces.to_string(),
                status: e.status.as_str().to_string(),
                note: e.note.to_string(),
                command: match (e.runnable(), e.kind) {
                    (false, _) => String::new(),
                    (true, Kind::Figure) => format!("acoss run {}", e.id),
                    (true, Kind::Table) => format!("acoss table {}", e.id),
                },
                files,
                record,
                time_s,
            }
        })
        .collect();
    let html = index_html("acoss recordings", &items);
    acoss_viz::write_atomic(&dir.join("index.html"), html.as_bytes()).map_err(crate::error::output_error)
}

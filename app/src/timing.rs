//! Wall-clock and CPU time of an analysis, recorded in its JSON (`timing`) and in the
//! table `acoss reproduce` ends with.
//!
//! An analysis runs on a thread pool of its own ([`measured`]), so its CPU time is the
//! sum over that pool's threads (`CLOCK_THREAD_CPUTIME_ID` read as each exits): its own
//! work even when `acoss reproduce` runs several analyses at once. An analysis that runs
//! its Monte-Carlo seeds on two cores shows about twice its wall-clock time.

use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The time an analysis took.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Wall-clock time, s (rounded to the millisecond).
    pub wall_s: f64,
    /// CPU time of all the process's threads, s (rounded to the millisecond); absent
    /// where the platform has no process CPU clock.
    pub cpu_s: Option<f64>,
}

/// A started clock.
#[derive(Debug, Clone, Copy)]
pub struct Stopwatch {
    wall: Instant,
    cpu_s: Option<f64>,
}

fn ms(x: f64) -> f64 {
    (x * 1e3).round() / 1e3
}

#[cfg(unix)]
fn clock_s(id: rustix::time::ClockId) -> Option<f64> {
    let t = rustix::time::clock_gettime(id);
    Some(t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9)
}

#[cfg(unix)]
fn process_cpu_s() -> Option<f64> {
    clock_s(rustix::time::ClockId::ProcessCPUTime)
}

#[cfg(unix)]
fn thread_cpu_s() -> Option<f64> {
    clock_s(rustix::time::ClockId::ThreadCPUTime)
}

#[cfg(not(unix))]
fn process_cpu_s() -> Option<f64> {
    None
}

#[cfg(not(unix))]
fn thread_cpu_s() -> Option<f64> {
    None
}

/// Runs `f` on a thread pool of `threads` threads of its own (its `rayon` work stays
/// there) and returns its result with its wall-clock time and the CPU time of the pool's
/// threads and of the calling thread.
pub fn measured<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> anyhow::Result<(T, Timing)> {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::{Arc, Condvar, Mutex};
    let wall = Instant::now();
    let own = thread_cpu_s();
    // CPU nanoseconds of the pool's threads, added as each exits; the count of exits.
    let cpu_ns = Arc::new(AtomicU64::new(0));
    let exited = Arc::new((Mutex::new(0usize), Condvar::new()));
    let measurable = Arc::new(std::sync::atomic::AtomicBool::new(true));
    let pool = {
        let (cpu_ns, exited, measurable) = (cpu_ns.clone(), exited.clone(), measurable.clone());
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .thread_name(|i| format!("acoss-analysis-{i}"))
            .exit_handler(move |_| {
                match thread_cpu_s() {
                    Some(c) => {
                        cpu_ns.fetch_add((c * 1e9) as u64, Ordering::Relaxed);
                    }
                    None => measurable.store(false, Ordering::Relaxed),
                }
                let (n, cv) = &*exited;
                *n.lock().unwrap_or_else(|p| p.into_inner()) += 1;
                cv.notify_all();
            })
            .build()?
    };
    let out = pool.install(f);
    drop(pool);
    {
        let (n, cv) = &*exited;
        let mut k = n.lock().unwrap_or_else(|p| p.into_inner());
        while *k < threads.max(1) {
            k = cv.wait(k).unwrap_or_else(|p| p.into_inner());
        }
    }
    let cpu = match (own, thread_cpu_s()) {
        (Some(a), Some(b)) if measurable.load(Ordering::Relaxed) => {
            Some(ms(b - a + cpu_ns.load(Ordering::Relaxed) as f64 * 1e-9))
        }
        _ => None,
    };
    Ok((
        out,
        Timing {
            wall_s: ms(wall.elapsed().as_secs_f64()),
            cpu_s: cpu,
        },
    ))
}

impl Stopwatch {
    /// Starts the clock.
    pub fn start() -> Self {
        Stopwatch {
            wall: Instant::now(),
            cpu_s: process_cpu_s(),
        }
    }

    /// The time since [`Stopwatch::start`].
    pub fn read(&self) -> Timing {
        Timing {
            wall_s: ms(self.wall.elapsed().as_secs_f64()),
            cpu_s: match (self.cpu_s, process_cpu_s()) {
                (Some(a), Some(b)) => Some(ms(b - a)),
                _ => None,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pool_counts_the_cpu_of_its_threads() {
        use rayon::prelude::*;
        // Two threads busy for ~40 ms each: about twice the wall time in CPU.
        let (sum, t) = measured(2, || {
            (0..2)
                .into_par_iter()
                .map(|_| {
                    let s = Instant::now();
                    let mut x = 0u64;
                    while s.elapsed().as_millis() < 40 {
                        x = std::hint::black_box(x + 1);
                    }
                    x.min(1)
                })
                .sum::<u64>()
        })
        .unwrap();
        assert_eq!(sum, 2);
        if let Some(c) = t.cpu_s {
            assert!(c >= 0.03 && c <= 2.5 * t.wall_s + 0.01, "{t:?}");
        }
    }

    #[test]
    fn cpu_time_counts_work_and_not_sleep() {
        // A pool's CPU time is its own threads': sleeping there is not CPU time, whatever
        // the other tests of this binary do meanwhile.
        let ((), slept) = measured(1, || std::thread::sleep(std::time::Duration::from_millis(30))).unwrap();
        assert!(slept.wall_s >= 0.03, "{slept:?}");
        if let Some(c) = slept.cpu_s {
            assert!(c < 0.02, "sleeping is not CPU time: {slept:?}");
        }
        // The process clock counts a busy loop (and whatever else runs in the process).
        let s = Stopwatch::start();
        let mut x = 0.0f64;
        while s.read().wall_s < 0.05 {
            x = std::hint::black_box(x + 1.0);
        }
        let busy = s.read();
        if let Some(c) = busy.cpu_s {
            assert!(c >= 0.5 * busy.wall_s, "a busy loop is CPU time: {busy:?}");
        }
    }
}

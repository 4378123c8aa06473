//! Results computed once per process.
//!
//! The Monte-Carlo recipes are deterministic functions of their inputs, and in one process
//! several callers may ask for the same one: the catalogue item and the acceptance test that
//! checks it (one test binary), OCM Tables 1/2 and the figures that use the same
//! experiment. [`once`] computes a keyed result the first time and hands out clones of it
//! afterwards; a second caller that asks while the first computes waits for it. The key
//! must name every input (callers build it from the function's name and the `Debug` form
//! of its arguments, which prints floating-point numbers exactly).
//!
//! At most [`CAPACITY`] results are kept (least recently used out), so a long-running
//! process does not grow without bound.

use std::any::Any;
use std::sync::{Arc, Mutex, OnceLock};

/// Results kept at most.
pub const CAPACITY: usize = 64;

/// A result, and the thread computing it while it is computed.
#[derive(Default)]
struct Slot {
    value: OnceLock<Arc<dyn Any + Send + Sync>>,
    computing: Mutex<Option<std::thread::ThreadId>>,
}

type Cell = Arc<Slot>;

static CELLS: Mutex<Vec<(String, Cell)>> = Mutex::new(Vec::new());

/// `f()`, computed once per process for `key` (see the module documentation).
pub fn once<T: Clone + Send + Sync + 'static>(key: String, f: impl FnOnce() -> T) -> T {
    let cell: Cell = {
        let mut cells = CELLS.lock().unwrap_or_else(|p| p.into_inner());
        match cells.iter().position(|(k, _)| *k == key) {
            Some(i) => {
                let e = cells.remove(i);
                let c = e.1.clone();
                cells.push(e);
                c
            }
            None => {
                if cells.len() >= CAPACITY {
                    cells.remove(0);
                }
                let c = Cell::default();
                cells.push((key, c.clone()));
                c
            }
        }
    };
    // The thread that computes a result may, while it waits for its own parallel work,
    // run another caller's request for the same key (a thread pool steals work): it then
    // computes that one itself instead of waiting for itself.
    let me = std::thread::current().id();
    if cell.value.get().is_none() && *cell.computing.lock().unwrap_or_else(|p| p.into_inner()) == Some(me) {
        return f();
    }
    let v = cell.value.get_or_init(|| {
        *cell.computing.lock().unwrap_or_else(|p| p.into_inner()) = Some(me);
        let v: Arc<dyn Any + Send + Sync> = Arc::new(f());
        *cell.computing.lock().unwrap_or_else(|p| p.into_inner()) = None;
        v
    });
    match v.downcast_ref::<T>() {
        Some(t) => t.clone(),
        // A key used for two result types is a caller's bug.
        None => unreachable_type(),
    }
}

#[cold]
fn unreachable_type<T>() -> T {
    panic!("memo::once: one key used for two result types")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn a_result_is_computed_once_per_key() {
        static CALLS: AtomicUsize = AtomicUsize::new(0);
        let f = |x: u32| {
            move || {
                CALLS.fetch_add(1, Ordering::SeqCst);
                x * 2
            }
        };
        let threads: Vec<_> = (0..4)
            .map(|_| std::thread::spawn(move || once("memo-test a".into(), f(21))))
            .collect();
        for t in threads {
            assert_eq!(t.join().unwrap(), 42);
        }
        assert_eq!(once("memo-test b".into(), f(5)), 10);
        assert_eq!(CALLS.load(Ordering::SeqCst), 2);
    }

    #[test]
    fn a_request_from_inside_its_own_computation_does_not_wait_for_itself() {
        let outer = once("memo-test re-entry".into(), || {
            once("memo-test re-entry".into(), || 7) + 1
        });
        assert_eq!(outer, 8);
    }
}

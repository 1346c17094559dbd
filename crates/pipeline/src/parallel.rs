//! Many independent jobs (recordings, scenarios) on the current rayon pool.
//!
//! Jobs are handed out one at a time, the heaviest first (by a cheap estimate of their work,
//! e.g. the size of their files), to as many workers as the pool has threads: the
//! "longest processing time first" rule. Handed out in the order given, a large recording
//! that comes last keeps one worker busy while the others have nothing left to do; handed
//! out heaviest first, what is left at the end is the small jobs. Each worker holds one job
//! at a time, so memory stays bounded by the jobs in flight.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};

/// `f` of every item, in the order of `items`, computed on the current rayon pool with the
/// items of largest `weight` started first (equal weights in the order given).
pub fn map_heaviest_first<T, R, W, F>(items: &[T], weight: W, f: F) -> Vec<R>
where
    T: Sync,
    R: Send,
    W: Fn(&T) -> u64,
    F: Fn(&T) -> R + Sync,
{
    let order = heaviest_first(&items.iter().map(weight).collect::<Vec<_>>());
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<R>>> = items.iter().map(|_| Mutex::new(None)).collect();
    let workers = rayon::current_num_threads().clamp(1, items.len().max(1));
    rayon::scope(|s| {
        for _ in 0..workers {
            s.spawn(|_| {
                while let Some(&i) = order.get(next.fetch_add(1, Ordering::Relaxed)) {
                    let r = f(&items[i]);
                    *slots[i].lock().unwrap_or_else(PoisonError::into_inner) = Some(r);
                }
            });
        }
    });
    // Every slot is filled: the scope returns once each item is done (a panic in `f` is
    // passed on by the scope before this point).
    slots
        .into_iter()
        .filter_map(|m| m.into_inner().unwrap_or_else(PoisonError::into_inner))
        .collect()
}

/// Indices of `weights`, largest weight first; equal weights keep their order.
fn heaviest_first(weights: &[u64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..weights.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(weights[i]));
    order
}

/// An estimate of the work of reading a recording: the bytes of the files of a recording
/// folder (not of its subfolders), or of a log file; 0 when it cannot be read (the job then
/// reports why).
pub fn input_bytes(path: &Path) -> u64 {
    let Ok(meta) = std::fs::metadata(path) else {
        return 0;
    };
    if !meta.is_dir() {
        return meta.len();
    }
    std::fs::read_dir(path).map_or(0, |entries| {
        entries
            .filter_map(|e| e.ok()?.metadata().ok())
            .filter(std::fs::Metadata::is_file)
            .map(|m| m.len())
            .sum()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heaviest_first_is_stable_for_ties() {
        assert_eq!(heaviest_first(&[3, 9, 3, 1, 9]), vec![1, 4, 0, 2, 3]);
        assert!(heaviest_first(&[]).is_empty());
    }

    #[test]
    fn results_come_back_in_the_order_of_the_items() {
        // GIVEN weights that reverse the order in which the items are started
        let items: Vec<u64> = (0..40).collect();
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap_or_else(|e| panic!("{e}"));
            // WHEN they are mapped on a pool of 1 to 3 threads
            let started = Mutex::new(Vec::new());
            let out = pool.install(|| {
                map_heaviest_first(
                    &items,
                    |&x| x,
                    |&x| {
                        started
                            .lock()
                            .unwrap_or_else(PoisonError::into_inner)
                            .push(x);
                        x * x
                    },
                )
            });
            // THEN each result is at its item's place, and on one thread the heaviest
            // item was started first
            assert_eq!(out, items.iter().map(|x| x * x).collect::<Vec<_>>());
            let started = started.into_inner().unwrap_or_else(PoisonError::into_inner);
            assert_eq!(started.len(), items.len());
            if threads == 1 {
                assert_eq!(started, (0..40).rev().collect::<Vec<_>>());
            }
        }
    }

    #[test]
    fn no_items_no_results() {
        let out: Vec<u8> = map_heaviest_first(&[] as &[u8], |_| 0, |&x| x);
        assert!(out.is_empty());
    }

    #[test]
    fn a_folder_weighs_what_its_files_hold() {
        let dir = std::env::temp_dir().join(format!("cascade-parallel-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("sub")).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(dir.join("a.csv"), [0u8; 100]).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(dir.join("b.csv"), [0u8; 23]).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(dir.join("sub/c.csv"), [0u8; 1000]).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(input_bytes(&dir), 123);
        assert_eq!(input_bytes(&dir.join("a.csv")), 100);
        assert_eq!(input_bytes(&dir.join("missing")), 0);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

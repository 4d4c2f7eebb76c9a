//! Tool runs side by side: each synthesis, timing or simulation run is one process on one
//! core, and the machines bumpmux is measured on have two.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Tool runs at a time.
pub const JOBS: usize = 2;

/// `f(k, &jobs[k])` for every job, [`JOBS`] at a time, started in the order given; the
/// results come back in that order too, so a caller's output and its first error do not
/// depend on which run finished first.
pub fn each<T: Sync, R: Send>(jobs: &[T], f: impl Fn(usize, &T) -> R + Sync) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<R>>> = jobs.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..JOBS.min(jobs.len()) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(job) = jobs.get(k) else { break };
                let r = f(k, job);
                *slots[k].lock().expect("a job's slot") = Some(r);
            });
        }
    });
    slots
        .into_iter()
        .map(|m| {
            m.into_inner()
                .expect("a job's slot")
                .expect("every job ran")
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_job_runs_once_and_results_keep_the_order_given() {
        let jobs: Vec<u64> = (0..17).collect();
        let runs = AtomicUsize::new(0);
        let out = each(&jobs, |k, &j| {
            runs.fetch_add(1, Ordering::Relaxed);
            // Later jobs finish first.
            std::thread::sleep(std::time::Duration::from_millis(17 - j));
            (k, j * j)
        });
        assert_eq!(runs.into_inner(), jobs.len());
        let want: Vec<(usize, u64)> = jobs.iter().map(|&j| (j as usize, j * j)).collect();
        assert_eq!(out, want);
        assert!(each(&[] as &[u8], |_, _| 0).is_empty());
    }
}

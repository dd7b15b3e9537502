//! The tour tables built on a thread of their own, beside the local search.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::super::super::instance::Instance;
use super::Tours;

/// A build of [`Tours::new`] under way on its own thread: [`TourBuild::finish_by`] waits
/// for it; dropped unfinished, it stops the build (within 4096 sets) and waits for the thread,
/// so none outlives the solve.
#[derive(Debug)]
pub(in crate::staams) struct TourBuild {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<Option<Tours>>>,
}

impl TourBuild {
    /// Starts building the tables of `closed`, at most `width` tasks each (a copy of it
    /// moves to the thread); `None` where the thread cannot be started.
    pub(in crate::staams) fn start(closed: &Instance, width: usize) -> Option<TourBuild> {
        let stop = Arc::new(AtomicBool::new(false));
        let inst = closed.clone();
        let flag = Arc::clone(&stop);
        let handle = std::thread::Builder::new()
            .name("duet-tours".into())
            .spawn(move || Tours::with_width(&inst, width, &flag))
            .ok()?;
        Some(TourBuild {
            stop,
            handle: Some(handle),
        })
    }

    /// Waits for the tables until `deadline`, or for as long as they take where there is
    /// none (`None` where the instance has none, or they are not done by the deadline: the
    /// build is stopped); a panic of the build goes on in the caller.
    pub(in crate::staams) fn finish_by(mut self, deadline: Option<Instant>) -> Option<Tours> {
        while let Some(deadline) = deadline
            && self.handle.as_ref().is_some_and(|h| !h.is_finished())
        {
            let now = Instant::now();
            if now >= deadline {
                return None;
            }
            std::thread::sleep((deadline - now).min(Duration::from_millis(1)));
        }
        let handle = self.handle.take()?;
        match handle.join() {
            Ok(tours) => tours,
            Err(panic) => std::panic::resume_unwind(panic),
        }
    }
}

impl Drop for TourBuild {
    fn drop(&mut self) {
        if let Some(handle) = self.handle.take() {
            self.stop.store(true, Ordering::Relaxed);
            // a stopped build's result, or its panic, is of no use to anyone
            let _ = handle.join();
        }
    }
}

/// When a build of `work` seconds (alone on a core) ends beside `others` threads busy for
/// the first `busy` seconds, on `cores` cores: at its share of the cores while they run, at
/// full speed after.
pub(in crate::staams) fn beside_seconds(work: f64, busy: f64, others: usize, cores: usize) -> f64 {
    let speed = (cores.max(1) as f64 / (others + 1) as f64).min(1.0);
    if work <= busy * speed {
        work / speed
    } else {
        busy + (work - busy * speed)
    }
}

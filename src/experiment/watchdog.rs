//! A per-run time limit: stops a render through the render loop's interrupt flag.

use std::sync::Arc;

/// Stops a render past its time limit through the render loop's interrupt flag (the loop
/// ends after its current iteration); `stop` clears the flag again if it was the one to set it.
pub(super) struct Watchdog {
    done: Arc<std::sync::atomic::AtomicBool>,
    fired: Arc<std::sync::atomic::AtomicBool>,
    thread: std::thread::JoinHandle<()>,
}

impl Watchdog {
    pub(super) fn start(limit_s: f64) -> Self {
        use std::sync::atomic::{AtomicBool, Ordering};
        let done = Arc::new(AtomicBool::new(false));
        let fired = Arc::new(AtomicBool::new(false));
        let (d, f) = (done.clone(), fired.clone());
        let thread = std::thread::spawn(move || {
            let t0 = std::time::Instant::now();
            while !d.load(Ordering::SeqCst) {
                if t0.elapsed().as_secs_f64() > limit_s {
                    if !crate::render::INTERRUPTED.swap(true, Ordering::SeqCst) {
                        f.store(true, Ordering::SeqCst);
                    }
                    return;
                }
                std::thread::sleep(std::time::Duration::from_millis(50));
            }
        });
        Watchdog {
            done,
            fired,
            thread,
        }
    }
    /// True when the limit was hit.
    pub(super) fn stop(self) -> bool {
        use std::sync::atomic::Ordering;
        self.done.store(true, Ordering::SeqCst);
        let _ = self.thread.join();
        let fired = self.fired.load(Ordering::SeqCst);
        if fired {
            crate::render::INTERRUPTED.store(false, Ordering::SeqCst);
        }
        fired
    }
}

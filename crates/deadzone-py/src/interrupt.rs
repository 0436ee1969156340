//! Long work without the GIL that Ctrl-C stops: the work runs on a worker thread with a
//! cancellation flag (the library's `_cancellable` entry points), while the calling thread,
//! the GIL released between polls, runs Python's signal handlers every [`POLL`]. A handler
//! that raises (`KeyboardInterrupt` on SIGINT) sets the flag; the runs under way stop
//! within the library's `PROGRESS_EVERY` control steps, and the exception is raised once
//! the worker has stopped.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use pyo3::prelude::*;

/// How often the calling thread runs Python's signal handlers while the work runs.
const POLL: Duration = Duration::from_millis(20);

/// `work(&cancel)` on a worker thread, the GIL released; an exception raised by a signal
/// handler meanwhile sets `cancel` and is returned once the worker has returned. Signal
/// handlers run only on Python's main thread: called from another thread, this waits for
/// the work (the GIL still released), as a plain `detach` would.
pub fn interruptible<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&AtomicBool) -> T + Send,
{
    let cancel = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let (done_tx, done_rx) = mpsc::channel::<()>();
        let cancel = &cancel;
        let worker = scope.spawn(move || {
            let result = work(cancel);
            // The receiver waits on the calling thread; it may be gone only after a panic.
            let _ = done_tx.send(());
            result
        });
        let mut interrupted = None;
        // The receiver is moved in and out of each wait (it is `Send`, not `Sync`).
        let mut done_rx = done_rx;
        loop {
            let (rx, finished) = py.detach(move || {
                let finished = match done_rx.recv_timeout(POLL) {
                    Ok(()) | Err(mpsc::RecvTimeoutError::Disconnected) => true,
                    Err(mpsc::RecvTimeoutError::Timeout) => false,
                };
                (done_rx, finished)
            });
            done_rx = rx;
            if finished {
                break;
            }
            if let Err(e) = py.check_signals() {
                cancel.store(true, Ordering::Relaxed);
                interrupted = Some(e);
                // The worker sees the flag within PROGRESS_EVERY steps; wait for it.
                py.detach(move || {
                    let _ = done_rx.recv();
                });
                break;
            }
        }
        let result = py
            .detach(|| worker.join())
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        match interrupted {
            Some(e) => Err(e),
            None => Ok(result),
        }
    })
}

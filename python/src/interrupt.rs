//! Long work with the GIL released and Ctrl-C honoured.
//!
//! Python delivers Ctrl-C to the main thread as a pending signal that only code holding
//! the GIL can see. So the work runs on a worker thread while the calling thread, GIL
//! released, waits for it and looks for pending signals every few tens of milliseconds.
//! On one it requests the work's [`Stop`]; the work ends at its next observation with
//! `Error::Interrupted`, and the signal's own exception (`KeyboardInterrupt`) is raised.

use std::sync::mpsc;
use std::time::Duration;

use brittle::engine::Stop;
use pyo3::prelude::*;

use crate::to_py;

/// How often the waiting thread looks for signals.
const POLL: Duration = Duration::from_millis(50);

/// Runs `work` (handed a [`Stop`]) with the GIL released; returns its result, or raises
/// the pending signal's exception once it has stopped.
pub fn interruptible<T, W>(py: Python<'_>, work: W) -> PyResult<T>
where
    T: Send,
    W: FnOnce(&Stop) -> brittle::Result<T> + Send,
{
    let stop = Stop::new();
    let (result, signal) = py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel();
            let stop_ref = &stop;
            let worker = s.spawn(move || {
                let _ = tx.send(work(stop_ref));
            });
            let mut signal: Option<PyErr> = None;
            loop {
                match rx.recv_timeout(POLL) {
                    Ok(r) => return (Some(r), signal),
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if signal.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                stop.request();
                                signal = Some(e);
                            }
                        }
                    }
                    Err(mpsc::RecvTimeoutError::Disconnected) => {
                        // The worker panicked: let the scope carry the panic on.
                        let _ = worker.join();
                        return (None, signal);
                    }
                }
            }
        })
    });
    match (result, signal) {
        (_, Some(e)) => Err(e),
        (Some(r), None) => r.map_err(to_py),
        (None, None) => Err(pyo3::exceptions::PyRuntimeError::new_err(
            "brittle: the computation panicked",
        )),
    }
}

//! `run_study(scenario_path, ...)`: a Monte Carlo study on a worker thread, its
//! `summary.json` value returned; Ctrl-C (KeyboardInterrupt) cancels it between trials.

use crate::calibration::json_to_py;
use crate::errors::OrRaise;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, mpsc};
use std::time::Duration;
use tcpcal::api::{StudySettings, study_summary};

/// How often the waiting thread looks for a signal (Ctrl-C).
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Runs the study of the scenario at `scenario_path` (TOML, docs/scenario.md) and returns
/// what `tcpcal run` writes to `summary.json`, with `trials` and `seed` overriding the
/// scenario's and `threads` workers (default: all cores). With `out`, also writes the
/// CLI's result files there (not `trials.csv`). The GIL is released while the trials run;
/// KeyboardInterrupt stops the study between trials and is raised, nothing written.
#[pyfunction]
#[pyo3(signature = (scenario_path, *, trials=None, seed=None, threads=None, out=None))]
pub fn run_study<'py>(
    py: Python<'py>,
    scenario_path: PathBuf,
    trials: Option<u64>,
    seed: Option<u64>,
    threads: Option<usize>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let cancel = Arc::new(AtomicBool::new(false));
    let settings = StudySettings {
        trials,
        seed,
        threads,
        cancel: Some(cancel.clone()),
        out,
    };
    let (send, receive) = mpsc::channel();
    // A receiver is not `Sync`; the detached closures borrow it through a mutex.
    let receive = Mutex::new(receive);
    let worker = std::thread::spawn(move || {
        let _ = send.send(study_summary(&scenario_path, &settings));
    });
    let value = loop {
        match py.detach(|| {
            receive
                .lock()
                .map_err(|_| mpsc::RecvTimeoutError::Disconnected)
                .and_then(|r| r.recv_timeout(SIGNAL_POLL))
        }) {
            Ok(result) => break result,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(interrupt) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    // The study stops at its next trial and writes nothing.
                    let _ = py.detach(|| worker.join());
                    return Err(interrupt);
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                let _ = worker.join();
                return Err(pyo3::exceptions::PyRuntimeError::new_err(
                    "the study's worker thread stopped without a result (a panic: please report it)",
                ));
            }
        }
    };
    let _ = worker.join();
    let value = value.or_raise()?;
    json_to_py(py, &value)
}

//! Callbacks and Ctrl-C: the Python observer of a training run, and running library calls on a thread of their own while the main thread waits for signals.

use mmp::learn::{Control, IterationRecord, Observer};
use numpy::ToPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Passes each iteration to the Python callback (with the GIL) and honours Ctrl-C: the run
/// happens on a thread of its own ([`wait_on`]), the waiting main thread checks for signals
/// and sets `interrupt`, which stops the learner at its next iteration or poll.
pub(crate) struct PyObserver {
    pub(crate) callback: Option<Py<PyAny>>,
    pub(crate) error: Option<PyErr>,
    pub(crate) interrupt: Arc<AtomicBool>,
    pub(crate) started: std::time::Instant,
}

impl PyObserver {
    pub(crate) fn new(callback: Option<Py<PyAny>>) -> Self {
        PyObserver {
            callback,
            error: None,
            interrupt: Arc::new(AtomicBool::new(false)),
            started: std::time::Instant::now(),
        }
    }

    /// Calls the callback with `record` (built under the GIL); an exception is kept and stops.
    fn call(&mut self, record: impl FnOnce(Python<'_>) -> PyResult<Bound<'_, PyDict>>) -> Control {
        let Some(cb) = &self.callback else {
            return Control::Continue;
        };
        let result = Python::attach(|py| -> PyResult<bool> {
            let d = record(py)?;
            continues(&cb.bind(py).call1((d,))?)
        });
        match result {
            Ok(true) => Control::Continue,
            Ok(false) => Control::Stop,
            Err(e) => {
                self.error = Some(e);
                Control::Stop
            }
        }
    }

    fn stopped(&mut self) -> Control {
        if self.error.is_some() || self.interrupt.load(Ordering::SeqCst) {
            return Control::Stop;
        }
        // on the main thread (the distributed driver) signals are checked here too
        match Python::attach(|py| py.check_signals()) {
            Ok(()) => Control::Continue,
            Err(e) => {
                self.error = Some(e);
                Control::Stop
            }
        }
    }
}

/// Whether a callback's return value lets the run go on: `None` (no return) or anything
/// truthy; `False` and every falsy value (NumPy's `np.False_`, 0) stop it.
pub(crate) fn continues(out: &Bound<'_, PyAny>) -> PyResult<bool> {
    Ok(out.is_none() || out.is_truthy()?)
}

impl Observer for PyObserver {
    fn observe(&mut self, r: &IterationRecord) -> Control {
        let c = self.call(|py| {
            let d = PyDict::new(py);
            d.set_item("phase", "iteration")?;
            // the fields of the CLI's --log line, serialised once (null → None)
            if let Ok(serde_json::Value::Object(line)) = serde_json::to_value(r) {
                for (k, v) in line {
                    match v {
                        serde_json::Value::Number(n) if n.is_u64() => d.set_item(k, n.as_u64())?,
                        serde_json::Value::Number(n) => d.set_item(k, n.as_f64())?,
                        _ => d.set_item(k, py.None())?,
                    }
                }
            }
            d.set_item("weights", r.weights.to_pyarray(py))?;
            Ok(d)
        });
        if c == Control::Stop {
            return c;
        }
        self.stopped()
    }

    /// Asked during solves without iterations of ours (the QP, every 50 ms) and by λ
    /// selection's folds: the callback gets `{"phase": "waiting", "elapsed_s": …}`.
    fn poll(&mut self) -> Control {
        let elapsed = self.started.elapsed().as_secs_f64();
        let c = self.call(|py| {
            let d = PyDict::new(py);
            d.set_item("phase", "waiting")?;
            d.set_item("elapsed_s", elapsed)?;
            Ok(d)
        });
        if c == Control::Stop {
            return c;
        }
        self.stopped()
    }
}

/// Runs `work` on a thread of its own while the calling (main) thread waits with the GIL
/// released, checking for Ctrl-C every 20 ms; Ctrl-C sets `interrupt` (an observer reading it
/// stops the work at its next iteration) and is returned beside `work`'s result once `work`
/// has stopped.
pub(crate) fn wait_on<T: Send>(
    py: Python<'_>,
    interrupt: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> (T, Option<PyErr>) {
    let mut signal = None;
    let out = std::thread::scope(|scope| {
        let handle = scope.spawn(work);
        while !handle.is_finished() {
            py.detach(|| std::thread::sleep(std::time::Duration::from_millis(20)));
            if signal.is_none() {
                if let Err(e) = py.check_signals() {
                    signal = Some(e);
                    interrupt.store(true, Ordering::SeqCst);
                }
            }
        }
        handle.join()
    });
    match out {
        Ok(v) => (v, signal),
        Err(panic) => std::panic::resume_unwind(panic),
    }
}

/// Runs `work`, which cannot be stopped midway, on a thread of its own while the calling
/// thread waits, checking for Ctrl-C every 20 ms: Ctrl-C returns `KeyboardInterrupt` at once
/// (the abandoned computation finishes in the background and its result is dropped).
pub(crate) fn abandonable<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(work());
    });
    // the receiver stays on this thread: sleep without the GIL, then look
    loop {
        match rx.try_recv() {
            Ok(v) => return Ok(v),
            Err(std::sync::mpsc::TryRecvError::Empty) => {
                py.detach(|| std::thread::sleep(std::time::Duration::from_millis(20)));
                py.check_signals()?;
            }
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                return Err(PyValueError::new_err(
                    "the computation failed (its thread panicked)",
                ))
            }
        }
    }
}

//! The native worker: the engine on a `std::thread`, with channels both ways.

use super::{Engine, FromWorker, ToWorker, panic_text};
use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};

/// Milliseconds of work between looks at the inbox.
const SLICE_MS: f64 = 30.0;

/// A compute worker on its own thread. Dropping it ends the thread after its current slice.
pub struct ThreadWorker {
    tx: Sender<ToWorker>,
    rx: Receiver<FromWorker>,
}

impl ThreadWorker {
    /// Starts the thread. `wake` is called whenever messages are waiting (the app asks for a
    /// repaint). A panic inside the engine is caught and reported as a fatal
    /// [`FromWorker::Error`]; the thread then ends.
    pub fn spawn(wake: impl Fn() + Send + 'static) -> std::io::Result<Self> {
        let (tx, inbox) = mpsc::channel::<ToWorker>();
        let (outbox, rx) = mpsc::channel::<FromWorker>();
        std::thread::Builder::new()
            .name("neurohjr-worker".into())
            .spawn(move || {
                let run = std::panic::AssertUnwindSafe(|| serve(&inbox, &outbox, &wake));
                if let Err(payload) = std::panic::catch_unwind(run) {
                    let _ = outbox.send(FromWorker::Error {
                        message: format!("the compute worker stopped: {}", panic_text(&*payload)),
                        fatal: true,
                    });
                    wake();
                }
            })?;
        Ok(Self { tx, rx })
    }

    /// Sends a message; false when the worker has gone.
    pub fn send(&self, msg: ToWorker) -> bool {
        self.tx.send(msg).is_ok()
    }

    /// The messages waiting, and whether the worker is still there.
    pub fn receive(&self) -> (Vec<FromWorker>, bool) {
        let mut got = Vec::new();
        loop {
            match self.rx.try_recv() {
                Ok(m) => got.push(m),
                Err(TryRecvError::Empty) => return (got, true),
                Err(TryRecvError::Disconnected) => return (got, false),
            }
        }
    }
}

/// The worker loop: wait while idle, otherwise take every waiting message between slices.
fn serve(inbox: &Receiver<ToWorker>, outbox: &Sender<FromWorker>, wake: &dyn Fn()) {
    let mut engine = Engine::new();
    if outbox.send(FromWorker::Ready).is_err() {
        return;
    }
    wake();
    loop {
        if !engine.busy() {
            match inbox.recv() {
                Ok(m) => engine.handle(m),
                Err(_) => return,
            }
        }
        loop {
            match inbox.try_recv() {
                Ok(m) => engine.handle(m),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => return,
            }
        }
        let out = engine.work(SLICE_MS);
        if !out.is_empty() {
            for m in out {
                if outbox.send(m).is_err() {
                    return;
                }
            }
            wake();
        }
    }
}

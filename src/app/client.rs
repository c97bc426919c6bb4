//! The UI's side of the compute worker: one client over three backends — a thread natively, a
//! Web Worker in the browser, and a synchronous engine for headless tests — with the messages
//! posted before the worker is ready held back until it is.

use crate::worker::{FromWorker, ToWorker};

/// Where the worker runs.
enum Backend {
    /// The engine on a native thread.
    #[cfg(not(target_arch = "wasm32"))]
    Thread(crate::worker::ThreadWorker),
    /// The engine called from the UI thread itself, a slice per frame (headless tests only).
    #[cfg(not(target_arch = "wasm32"))]
    Inline(Box<crate::worker::Engine>),
    /// The engine in a dedicated Web Worker.
    #[cfg(target_arch = "wasm32")]
    Web(web::WebWorker),
    /// No worker: it failed to start or stopped, for the given reason.
    Stopped(String),
}

/// Which backend a client should start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendKind {
    /// A thread natively, a Web Worker in the browser.
    Real,
    /// Synchronous, in the UI thread, `inline_ms` of work per poll (tests; native only).
    Inline,
}

/// The worker client.
pub struct WorkerClient {
    backend: Backend,
    kind: BackendKind,
    ready: bool,
    held: Vec<ToWorker>,
    /// Time the worker was started, for the start-up timeout.
    started: web_time::Instant,
}

/// Seconds a worker may take to say it is ready before the UI reports that it failed to start.
pub const START_TIMEOUT_S: f64 = 30.0;

impl WorkerClient {
    /// Starts a worker. `ctx` is woken when messages arrive.
    pub fn start(kind: BackendKind, ctx: Option<egui::Context>) -> Self {
        let backend = Self::backend(kind, ctx);
        let ready = matches!(backend, Backend::Stopped(_));
        Self {
            backend,
            kind,
            ready: ready || kind == BackendKind::Inline,
            held: Vec::new(),
            started: web_time::Instant::now(),
        }
    }

    #[allow(unused_variables)]
    fn backend(kind: BackendKind, ctx: Option<egui::Context>) -> Backend {
        #[cfg(not(target_arch = "wasm32"))]
        {
            if kind == BackendKind::Inline {
                return Backend::Inline(Box::default());
            }
            let wake = move || {
                if let Some(c) = &ctx {
                    c.request_repaint();
                }
            };
            match crate::worker::ThreadWorker::spawn(wake) {
                Ok(w) => Backend::Thread(w),
                Err(e) => Backend::Stopped(format!("the compute worker did not start: {e}")),
            }
        }
        #[cfg(target_arch = "wasm32")]
        {
            match web::WebWorker::spawn(ctx) {
                Ok(w) => Backend::Web(w),
                Err(e) => Backend::Stopped(format!("the compute worker did not start: {e}")),
            }
        }
    }

    /// Sends a message (held until the worker is ready; dropped when it has stopped).
    pub fn send(&mut self, msg: ToWorker) {
        if !self.ready {
            self.held.push(msg);
            return;
        }
        self.post(msg);
    }

    fn post(&mut self, msg: ToWorker) {
        let stopped = match &mut self.backend {
            #[cfg(not(target_arch = "wasm32"))]
            Backend::Thread(w) => (!w.send(msg)).then(|| "the compute worker has stopped".into()),
            #[cfg(not(target_arch = "wasm32"))]
            Backend::Inline(e) => {
                let run = std::panic::AssertUnwindSafe(|| e.handle(msg));
                std::panic::catch_unwind(run).err().map(|p| {
                    format!(
                        "the compute worker stopped: {}",
                        crate::worker::panic_text(&*p)
                    )
                })
            }
            #[cfg(target_arch = "wasm32")]
            Backend::Web(w) => w.send(&msg).err(),
            Backend::Stopped(_) => None,
        };
        if let Some(why) = stopped {
            self.backend = Backend::Stopped(why);
        }
    }

    /// The messages that arrived (natively inline: after a slice of `inline_ms` of work). A
    /// stopped worker yields one fatal error the first time, then nothing.
    pub fn receive(&mut self, inline_ms: f64) -> Vec<FromWorker> {
        let mut got = Vec::new();
        let mut stopped = None;
        match &mut self.backend {
            #[cfg(not(target_arch = "wasm32"))]
            Backend::Thread(w) => {
                let (m, alive) = w.receive();
                got = m;
                if !alive && !got.iter().any(is_fatal) {
                    stopped = Some("the compute worker has stopped".to_string());
                }
            }
            #[cfg(not(target_arch = "wasm32"))]
            Backend::Inline(e) => {
                let run = std::panic::AssertUnwindSafe(|| e.work(inline_ms));
                match std::panic::catch_unwind(run) {
                    Ok(m) => got = m,
                    Err(p) => {
                        stopped = Some(format!(
                            "the compute worker stopped: {}",
                            crate::worker::panic_text(&*p)
                        ));
                    }
                }
            }
            #[cfg(target_arch = "wasm32")]
            Backend::Web(w) => got = w.receive(),
            Backend::Stopped(_) => {}
        }
        let _ = inline_ms;
        if got.iter().any(|m| matches!(m, FromWorker::Ready)) && !self.ready {
            self.ready = true;
            for m in std::mem::take(&mut self.held) {
                self.post(m);
            }
        }
        if !self.ready
            && !matches!(self.backend, Backend::Stopped(_))
            && self.started.elapsed().as_secs_f64() > START_TIMEOUT_S
        {
            stopped = Some(format!(
                "the compute worker did not start within {START_TIMEOUT_S:.0} s"
            ));
        }
        if let Some(pos) = got.iter().position(is_fatal) {
            got.truncate(pos + 1);
            if let Some(FromWorker::Error { message, .. }) = got.last() {
                stopped = Some(message.clone());
            }
            self.backend = Backend::Stopped(stopped.clone().unwrap_or_default());
            return got;
        }
        if let Some(why) = stopped {
            self.backend = Backend::Stopped(why.clone());
            got.push(FromWorker::Error {
                message: why,
                fatal: true,
            });
        }
        got
    }

    /// Why the worker is not running, if it is not.
    pub fn stopped(&self) -> Option<&str> {
        match &self.backend {
            Backend::Stopped(why) => Some(why),
            _ => None,
        }
    }

    /// Whether the worker said it is ready.
    pub fn is_ready(&self) -> bool {
        self.ready && self.stopped().is_none()
    }

    /// A new worker of the same kind in place of this one (the caller sends it the state).
    pub fn restart(&mut self, ctx: Option<egui::Context>) {
        *self = Self::start(self.kind, ctx);
    }
}

fn is_fatal(m: &FromWorker) -> bool {
    matches!(m, FromWorker::Error { fatal: true, .. })
}

#[cfg(target_arch = "wasm32")]
mod web {
    //! The page's side of the Web Worker.

    use crate::worker::{FromWorker, ToWorker};
    use std::cell::RefCell;
    use std::rc::Rc;
    use wasm_bindgen::JsCast;
    use wasm_bindgen::prelude::*;
    use web_sys::{ErrorEvent, MessageEvent, Worker};

    /// The worker's script and module, as Trunk names them (beside index.html).
    const SCRIPT: &str = "neurohjr-worker.js";
    const MODULE: &str = "neurohjr-worker_bg.wasm";

    /// A running Web Worker and the messages it sent.
    pub struct WebWorker {
        worker: Worker,
        inbox: Rc<RefCell<Vec<FromWorker>>>,
        _onmessage: Closure<dyn FnMut(MessageEvent)>,
        _onerror: Closure<dyn FnMut(ErrorEvent)>,
    }

    impl Drop for WebWorker {
        fn drop(&mut self) {
            self.worker.terminate();
        }
    }

    fn js_err(e: JsValue) -> String {
        e.as_string()
            .or_else(|| {
                e.dyn_ref::<js_sys::Error>()
                    .map(|e| String::from(e.message()))
            })
            .unwrap_or_else(|| format!("{e:?}"))
    }

    impl WebWorker {
        /// Starts the worker from the files beside the page.
        pub fn spawn(ctx: Option<egui::Context>) -> Result<Self, String> {
            let href = web_sys::window()
                .ok_or("no window")?
                .location()
                .href()
                .map_err(js_err)?;
            let url = |f: &str| {
                web_sys::Url::new_with_base(f, &href)
                    .map(|u| u.href())
                    .map_err(js_err)
            };
            let (script, module) = (url(SCRIPT)?, url(MODULE)?);
            // A classic worker (wasm-bindgen's no-modules output) loads its script, then the
            // module; messages posted before it is ready would be lost, so the client holds them
            // until the worker's first message.
            let source = format!(
                "importScripts({script:?}); wasm_bindgen({module:?}).catch(function (e) {{ \
                 postMessage(JSON.stringify({{error: {{message: 'the compute worker did not \
                 load: ' + e, fatal: true}}}})); }});"
            );
            let parts = js_sys::Array::new();
            parts.push(&JsValue::from_str(&source));
            let opts = web_sys::BlobPropertyBag::new();
            opts.set_type("text/javascript");
            let blob =
                web_sys::Blob::new_with_str_sequence_and_options(&parts, &opts).map_err(js_err)?;
            let blob_url = web_sys::Url::create_object_url_with_blob(&blob).map_err(js_err)?;
            let worker = Worker::new(&blob_url).map_err(js_err)?;
            let inbox = Rc::new(RefCell::new(Vec::new()));
            let (q, c) = (inbox.clone(), ctx.clone());
            let onmessage = Closure::<dyn FnMut(MessageEvent)>::new(move |ev: MessageEvent| {
                let msg = match ev.data().as_string() {
                    Some(t) => FromWorker::from_json(&t).unwrap_or_else(|e| FromWorker::Error {
                        message: format!("malformed message from the worker: {e}"),
                        fatal: false,
                    }),
                    None => FromWorker::Error {
                        message: "the worker sent a message that is not text".into(),
                        fatal: false,
                    },
                };
                q.borrow_mut().push(msg);
                if let Some(c) = &c {
                    c.request_repaint();
                }
            });
            let (q, c) = (inbox.clone(), ctx);
            let onerror = Closure::<dyn FnMut(ErrorEvent)>::new(move |ev: ErrorEvent| {
                ev.prevent_default();
                q.borrow_mut().push(FromWorker::Error {
                    message: format!("the compute worker failed: {}", ev.message()),
                    fatal: true,
                });
                if let Some(c) = &c {
                    c.request_repaint();
                }
            });
            worker.set_onmessage(Some(onmessage.as_ref().unchecked_ref()));
            worker.set_onerror(Some(onerror.as_ref().unchecked_ref()));
            Ok(Self {
                worker,
                inbox,
                _onmessage: onmessage,
                _onerror: onerror,
            })
        }

        /// Posts a message as JSON text.
        pub fn send(&self, msg: &ToWorker) -> Result<(), String> {
            self.worker
                .post_message(&JsValue::from_str(&msg.to_json()))
                .map_err(|e| format!("the compute worker has stopped: {}", js_err(e)))
        }

        /// The messages that arrived since the last call.
        pub fn receive(&self) -> Vec<FromWorker> {
            std::mem::take(&mut *self.inbox.borrow_mut())
        }
    }
}

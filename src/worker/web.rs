//! The compute worker's side in the browser: the engine inside a dedicated Web Worker, JSON text
//! messages both ways, work in slices between them, and a panic reported to the page before the
//! module traps. The next slice is scheduled by a message to itself through a `MessageChannel`:
//! it runs after the messages already queued (so a new world or a pause arrives between slices)
//! and, unlike a zero-delay timeout, is not clamped to 4 ms once nested.

use super::{Engine, FromWorker, ToWorker};
use std::cell::RefCell;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use web_sys::{DedicatedWorkerGlobalScope, MessageChannel, MessageEvent};

/// Milliseconds of work between looks at the message queue.
const SLICE_MS: f64 = 40.0;

thread_local! {
    static ENGINE: RefCell<Engine> = RefCell::new(Engine::new());
    static SCHEDULED: RefCell<bool> = const { RefCell::new(false) };
    static TICK: RefCell<Option<Closure<dyn FnMut()>>> = const { RefCell::new(None) };
    static CHANNEL: RefCell<Option<MessageChannel>> = const { RefCell::new(None) };
}

fn scope() -> DedicatedWorkerGlobalScope {
    js_sys::global().unchecked_into()
}

fn post(msg: &FromWorker) {
    let _ = scope().post_message(&JsValue::from_str(&msg.to_json()));
}

/// Runs one slice and schedules the next while there is work.
fn tick() {
    SCHEDULED.with(|s| *s.borrow_mut() = false);
    let (out, busy) = ENGINE.with(|e| {
        let mut e = e.borrow_mut();
        let out = e.work(SLICE_MS);
        (out, e.busy())
    });
    for m in &out {
        post(m);
    }
    if busy {
        schedule();
    }
}

fn schedule() {
    if SCHEDULED.with(|s| std::mem::replace(&mut *s.borrow_mut(), true)) {
        return;
    }
    let posted = CHANNEL.with(|c| {
        c.borrow()
            .as_ref()
            .is_some_and(|ch| ch.port2().post_message(&JsValue::NULL).is_ok())
    });
    if !posted {
        // No channel (it could not be made): a zero-delay timeout instead.
        TICK.with(|t| {
            if let Some(cb) = t.borrow().as_ref() {
                let _ = scope().set_timeout_with_callback_and_timeout_and_arguments_0(
                    cb.as_ref().unchecked_ref(),
                    0,
                );
            }
        });
    }
}

/// The worker's entry point: installs the message handler and says it is ready.
pub fn start() {
    std::panic::set_hook(Box::new(|info| {
        post(&FromWorker::Error {
            message: format!("the compute worker stopped: {info}"),
            fatal: true,
        });
    }));
    TICK.with(|t| *t.borrow_mut() = Some(Closure::new(tick)));
    if let Ok(ch) = MessageChannel::new() {
        TICK.with(|t| {
            if let Some(cb) = t.borrow().as_ref() {
                ch.port1().set_onmessage(Some(cb.as_ref().unchecked_ref()));
            }
        });
        CHANNEL.with(|c| *c.borrow_mut() = Some(ch));
    }
    let onmessage = Closure::<dyn FnMut(MessageEvent)>::new(|ev: MessageEvent| {
        let Some(text) = ev.data().as_string() else {
            post(&FromWorker::Error {
                message: "the worker got a message that is not text".into(),
                fatal: false,
            });
            return;
        };
        match ToWorker::from_json(&text) {
            Ok(m) => ENGINE.with(|e| e.borrow_mut().handle(m)),
            Err(e) => post(&FromWorker::Error {
                message: format!("the worker got a malformed message: {e}"),
                fatal: false,
            }),
        }
        schedule();
    });
    scope().set_onmessage(Some(onmessage.as_ref().unchecked_ref()));
    onmessage.forget();
    post(&FromWorker::Ready);
}

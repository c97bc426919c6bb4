//! The browser's compute worker (a Web Worker built by Trunk beside the app): training, runs and
//! grid solves off the page's UI thread. Natively the app runs the same engine on a thread, so
//! this binary only says what it is for.

#[cfg(target_arch = "wasm32")]
fn main() {
    neurohjr::worker::web::start();
}

#[cfg(not(target_arch = "wasm32"))]
fn main() {
    eprintln!(
        "neurohjr-worker is the browser's compute worker (wasm32, built by Trunk); natively the app \
         runs it on a thread: use `neurohjr`"
    );
    std::process::exit(2);
}

//! The `neurohjr` binary: the CLI (with a subcommand), the native app (without one, when built
//! with the `app` feature), and the web app's entry point on wasm32.

#[cfg(not(target_arch = "wasm32"))]
mod cli;

#[cfg(not(target_arch = "wasm32"))]
fn main() {
    #[cfg(feature = "app")]
    if std::env::args_os().len() <= 1 {
        std::process::exit(native_app());
    }
    std::process::exit(cli::run());
}

/// Opens the app in a native window (needs a display); returns the exit code.
#[cfg(all(not(target_arch = "wasm32"), feature = "app"))]
fn native_app() -> i32 {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1400.0, 900.0])
            .with_title("NeuroHJR"),
        ..Default::default()
    };
    match eframe::run_native(
        "neurohjr",
        options,
        Box::new(|cc| Ok(Box::new(neurohjr::app::NeuroHjrApp::new(cc)))),
    ) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: cannot open the app window: {e}");
            eprintln!("(the CLI needs no window: run `neurohjr --help`)");
            1
        }
    }
}

#[cfg(target_arch = "wasm32")]
fn main() {
    neurohjr::app::web::start();
}

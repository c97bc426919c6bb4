//! The browser entry point: starts eframe on the page's canvas, with an error overlay on panic.

use wasm_bindgen::JsCast;

fn document() -> Option<web_sys::Document> {
    web_sys::window().and_then(|w| w.document())
}

/// Shows `text` in the page's error overlay (`#error`) and hides the loading message.
fn show_error(text: &str) {
    let Some(doc) = document() else {
        return;
    };
    if let Some(el) = doc.get_element_by_id("loading") {
        el.set_class_name("hidden");
    }
    if let Some(el) = doc.get_element_by_id("error") {
        el.set_text_content(Some(&format!(
            "NeuroHJR stopped with an error; reload the page to start again.\n\n{text}"
        )));
        el.set_class_name("shown");
    }
}

/// Starts the app on `<canvas id="neurohjr_canvas">`.
pub fn start() {
    let runner = eframe::WebRunner::new();
    // eframe's hook (installed by `WebRunner::new`) logs the panic; ours also shows it, so that
    // a panic never leaves a frozen canvas without a word.
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        show_error(&info.to_string());
        previous(info);
    }));
    wasm_bindgen_futures::spawn_local(async move {
        let Some(canvas) = document()
            .and_then(|d| d.get_element_by_id("neurohjr_canvas"))
            .and_then(|e| e.dyn_into::<web_sys::HtmlCanvasElement>().ok())
        else {
            show_error("the page has no <canvas id=\"neurohjr_canvas\">");
            return;
        };
        let result = runner
            .start(
                canvas,
                eframe::WebOptions::default(),
                Box::new(|cc| Ok(Box::new(super::NeuroHjrApp::new(cc)))),
            )
            .await;
        match result {
            Ok(()) => {
                if let Some(el) = document().and_then(|d| d.get_element_by_id("loading")) {
                    el.set_class_name("hidden");
                }
            }
            Err(e) => show_error(&format!("cannot start: {e:?}")),
        }
    });
}

//! Import, export and the URL: dropped and pasted files, the PNG of the world view, the
//! address bar that follows the state.

use super::{NeuroHjrApp, log_line, platform};
use crate::pinn::PinnWeights;
use crate::scenario::Scenario;
use crate::worker::ToWorker;
use std::sync::{Arc, Mutex};

/// A dropped file's name and its bytes (or why they could not be read).
type Dropped = (String, Result<Vec<u8>, String>);

/// Largest file taken by drop or paste.
const MAX_IMPORT_BYTES: usize = 8 * 1024 * 1024;

/// What import and export keep between frames.
#[derive(Default)]
pub struct Io {
    screenshot: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    /// Dropped files read (asynchronously on the web), waiting to be imported.
    inbox: Arc<Mutex<Vec<Dropped>>>,
    /// The world view's rectangle, for the PNG.
    pub shot_rect: Option<egui::Rect>,
}

impl Io {
    /// Whether a screenshot was asked for and has not been saved yet.
    pub fn screenshot_pending(&self) -> bool {
        self.screenshot.lock().map(|s| s.is_some()).unwrap_or(false)
    }
}

impl NeuroHjrApp {
    /// Puts the state into the page URL when it changed; returns the URL to share.
    pub(super) fn share_url(&mut self) -> String {
        let frag = format!("s={}", self.state.encode());
        if frag != self.last_url {
            self.last_url.clone_from(&frag);
            platform::set_fragment(&frag)
        } else {
            platform::current_url(&frag)
        }
    }

    pub(super) fn export_png(&mut self, ctx: &egui::Context) {
        let slot = self.io.screenshot.clone();
        ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(
            egui::ScreenshotCallback::new(move |img| {
                if let Ok(mut s) = slot.lock() {
                    *s = Some(img);
                }
            }),
        ));
        ctx.request_repaint();
    }

    pub(super) fn finish_png(&mut self, ctx: &egui::Context) {
        let img = self.io.screenshot.lock().ok().and_then(|mut s| s.take());
        let Some(img) = img else {
            return;
        };
        let ppp = ctx.pixels_per_point();
        let rect = self.io.shot_rect.unwrap_or(egui::Rect::EVERYTHING);
        let [w, h] = img.resolution();
        let x0 = ((rect.left() * ppp).max(0.0) as usize).min(w);
        let y0 = ((rect.top() * ppp).max(0.0) as usize).min(h);
        let x1 = ((rect.right() * ppp) as usize).clamp(x0, w);
        let y1 = ((rect.bottom() * ppp) as usize).clamp(y0, h);
        let (cw, ch) = (x1 - x0, y1 - y0);
        let mut rgba = Vec::with_capacity(cw * ch * 4);
        for y in y0..y1 {
            for x in x0..x1 {
                rgba.extend_from_slice(&img.pixels()[y * w + x].to_srgba_unmultiplied());
            }
        }
        let mut png = Vec::new();
        let enc = image::codecs::png::PngEncoder::new(&mut png);
        let res = image::ImageEncoder::write_image(
            enc,
            &rgba,
            cw as u32,
            ch as u32,
            image::ExtendedColorType::Rgba8,
        );
        match res
            .map_err(|e| e.to_string())
            .and_then(|()| platform::save_file("neurohjr-view.png", "image/png", &png))
        {
            Ok(m) => self.info(m),
            Err(e) => self.refuse(e),
        }
    }

    /// Files dropped on the window: a scenario JSON or a weights JSON (read asynchronously in
    /// the browser, handled on a later frame).
    pub(super) fn handle_drops(&mut self, ctx: &egui::Context) {
        let files = ctx.input(|i| i.raw.dropped_files.clone());
        for f in files {
            let name = f.path().display().to_string();
            #[cfg(not(target_arch = "wasm32"))]
            {
                let got = f.bytes();
                self.push_dropped(&name, got);
            }
            #[cfg(target_arch = "wasm32")]
            {
                let inbox = self.io.inbox.clone();
                let ctx = ctx.clone();
                wasm_bindgen_futures::spawn_local(async move {
                    let got = f.bytes_async().await;
                    if let Ok(mut q) = inbox.lock() {
                        q.push((name, got));
                    }
                    ctx.request_repaint();
                });
            }
        }
        let ready: Vec<_> = self
            .io
            .inbox
            .lock()
            .map(|mut q| std::mem::take(&mut *q))
            .unwrap_or_default();
        for (name, got) in ready {
            self.push_dropped(&name, got);
        }
    }

    fn push_dropped(&mut self, name: &str, got: Result<Vec<u8>, String>) {
        match got {
            Err(e) => self.refuse(format!("{name}: cannot read: {e}")),
            Ok(b) if b.len() > MAX_IMPORT_BYTES => {
                self.refuse(format!("{name}: larger than 8 MiB, ignored"));
            }
            Ok(b) => {
                let text = String::from_utf8_lossy(&b).to_string();
                self.import_text(&text);
            }
        }
    }

    /// Imports a scenario or weights JSON text, refusing it with the reason when invalid.
    pub(super) fn import_text(&mut self, text: &str) {
        if text.contains("\"hidden\"") && text.contains("\"value\"") {
            match PinnWeights::from_json(text) {
                Ok(w) => {
                    self.train.set_weights(w.clone());
                    self.train.training = false;
                    self.worker.send(ToWorker::Weights(Box::new(w)));
                    self.info("weights imported");
                    log_line("edit import weights");
                }
                Err(e) => self.refuse(format!("weights refused: {e}")),
            }
            return;
        }
        match Scenario::from_json(text) {
            Ok(s) => {
                self.commit_scenario(s, "import scenario");
            }
            Err(e) => self.refuse(format!("scenario refused: {e}")),
        }
    }
}

//! What differs between the browser and a native window: log lines, the URL, downloads.

/// Prints one line of the documented log interface (`neurohjr: …`): the browser console on the
/// web, stdout natively.
pub fn log_line(line: &str) {
    let line = format!("neurohjr: {line}");
    #[cfg(target_arch = "wasm32")]
    web_sys::console::log_1(&line.into());
    #[cfg(not(target_arch = "wasm32"))]
    println!("{line}");
}

/// The page URL's query (`?…`) and fragment (`#…`); empty natively.
pub fn url_parts() -> (String, String) {
    #[cfg(target_arch = "wasm32")]
    {
        if let Some(loc) = web_sys::window().map(|w| w.location()) {
            return (
                loc.search().unwrap_or_default(),
                loc.hash().unwrap_or_default(),
            );
        }
    }
    (String::new(), String::new())
}

/// Replaces the page URL's fragment (keeping path and query) without reloading or adding a
/// history entry; returns the full URL to share. Natively: just the fragment.
pub fn set_fragment(fragment: &str) -> String {
    #[cfg(target_arch = "wasm32")]
    {
        if let Some(w) = web_sys::window() {
            if let Ok(h) = w.history() {
                let _ = h.replace_state_with_url(
                    &wasm_bindgen::JsValue::NULL,
                    "",
                    Some(&format!("#{fragment}")),
                );
            }
            if let Ok(href) = w.location().href() {
                return href;
            }
        }
    }
    format!("#{fragment}")
}

/// The page's full URL (the browser), or `#fragment` natively.
pub fn current_url(fragment: &str) -> String {
    #[cfg(target_arch = "wasm32")]
    if let Some(href) = web_sys::window().and_then(|w| w.location().href().ok()) {
        return href;
    }
    format!("#{fragment}")
}

/// Offers `bytes` to the user as a file: a download in the browser, a file in the working
/// directory natively. Returns what happened, for the status line.
pub fn save_file(name: &str, mime: &str, bytes: &[u8]) -> Result<String, String> {
    #[cfg(target_arch = "wasm32")]
    {
        use wasm_bindgen::JsCast;
        let fail = |e: wasm_bindgen::JsValue| format!("download failed: {e:?}");
        let array = js_sys::Uint8Array::from(bytes);
        let parts = js_sys::Array::new();
        parts.push(&array.buffer());
        let opts = web_sys::BlobPropertyBag::new();
        opts.set_type(mime);
        let blob = web_sys::Blob::new_with_buffer_source_sequence_and_options(&parts, &opts)
            .map_err(fail)?;
        let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(fail)?;
        let doc = web_sys::window()
            .and_then(|w| w.document())
            .ok_or("no document")?;
        let a = doc
            .create_element("a")
            .map_err(fail)?
            .dyn_into::<web_sys::HtmlAnchorElement>()
            .map_err(|_| "no anchor element".to_string())?;
        a.set_href(&url);
        a.set_download(name);
        a.click();
        let _ = web_sys::Url::revoke_object_url(&url);
        Ok(format!("downloaded {name}"))
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        let _ = mime;
        std::fs::write(name, bytes).map_err(|e| format!("cannot write {name}: {e}"))?;
        Ok(format!("wrote {name}"))
    }
}

//! JSON input with errors that name the field: scenario, model and link files.

/// Parses JSON text holding one object into `T`; an error names the field it is about
/// (`obstacles[2][0]: invalid type: …`) as well as the line and column. A UTF-8 byte-order mark
/// is skipped; anything but an object is refused with `not_object` (serde would read an array
/// positionally as the fields in order).
pub fn from_json_named<T: serde::de::DeserializeOwned>(
    text: &str,
    not_object: &str,
) -> Result<T, String> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if !text.trim_start().starts_with('{') {
        return Err(not_object.into());
    }
    let mut de = serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        if path == "." || path.is_empty() {
            e.into_inner().to_string()
        } else {
            format!("field `{path}`: {}", e.into_inner())
        }
    })?;
    // Trailing characters after the value are an error, as in `serde_json::from_str`.
    de.end().map_err(|e| e.to_string())?;
    Ok(value)
}

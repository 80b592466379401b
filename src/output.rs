//! What is written out: files written whole (into a temporary file beside the destination,
//! synced, then renamed over it, so that a reader (or a crash) never sees a half-written mesh or
//! report), and the names enum values are written under.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::Path;

use serde::Serialize;

/// Writes `path` through `write`, atomically: the bytes go to `.<name>.tmp-<pid>` in the same
/// folder, which is renamed to `path` once complete and removed on any error.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(
        ".{}.tmp-{}",
        name.unwrap_or_default(),
        std::process::id()
    ));
    let written = (|| {
        let mut w = BufWriter::new(File::create(&tmp)?);
        write(&mut w)?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// The JSON name of a serialisable value: a unit enum value's snake_case form (what the
/// documents write), anything else as compact JSON. Text views, tables and summaries name enum
/// values through this, so that they use the documents' names and no second spelling of them.
pub fn json_name<T: Serialize>(value: &T) -> String {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(v) => v.to_string(),
        Err(_) => String::new(),
    }
}

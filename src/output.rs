//! Files written whole: into a temporary file beside the destination, synced, then renamed over
//! it, so that a reader (or a crash) never sees a half-written mesh or report.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::Path;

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

//! Finding the parts of a library: every mesh-named entry under some folders, sorted.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use super::row::path_key;
use super::BatchError;

/// File extensions (compared case-insensitively) that make an entry a part.
pub const MESH_EXTENSIONS: [&str; 4] = ["stl", "obj", "off", "ply"];

/// Whether `path`'s extension is one of [`MESH_EXTENSIONS`], ignoring case.
pub fn is_mesh_path(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| MESH_EXTENSIONS.iter().any(|m| e.eq_ignore_ascii_case(m)))
}

/// The parts under `inputs`, sorted by path string, without duplicates.
///
/// A folder is searched recursively; a file given directly is a part whatever its extension (it
/// was asked for by name; a wrong format becomes an error row). Inside folders, **every entry whose
/// name has a mesh extension is a part** — also a broken symlink, a special file or a folder named
/// `x.stl` — so that everything that looks like a mesh gets a row and nothing is silently skipped;
/// such entries become error rows. Folders are descended whatever their name; symbolic links to
/// folders are not followed inside the tree (no cycles), but an input given as a symlink is.
///
/// Errors: [`BatchError::Input`] if an input does not exist or a folder cannot be listed.
///
/// Complexity: O(entries · log entries).
pub fn discover(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, BatchError> {
    // Keyed by the row key, so that the order is the order of the `path` fields in the output.
    let mut found = BTreeMap::new();
    for input in inputs {
        let meta = fs::metadata(input).map_err(|cause| BatchError::Input {
            path: input.clone(),
            cause,
        })?;
        if meta.is_dir() {
            walk(input, &mut found)?;
        } else {
            found.insert(path_key(input), input.clone());
        }
    }
    Ok(found.into_values().collect())
}

fn walk(dir: &Path, found: &mut BTreeMap<String, PathBuf>) -> Result<(), BatchError> {
    let input_err = |cause| BatchError::Input {
        path: dir.to_path_buf(),
        cause,
    };
    for entry in fs::read_dir(dir).map_err(input_err)? {
        let entry = entry.map_err(input_err)?;
        let path = entry.path();
        // `file_type` does not follow symlinks: a link to a folder is not descended.
        let is_dir = entry.file_type().map_err(input_err)?.is_dir();
        if is_mesh_path(&path) {
            found.insert(path_key(&path), path.clone());
        }
        if is_dir {
            walk(&path, found)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesh_extensions_ignore_case() {
        assert!(is_mesh_path(Path::new("a/b.STL")));
        assert!(is_mesh_path(Path::new("b.Obj")));
        assert!(is_mesh_path(Path::new("b.off")));
        assert!(is_mesh_path(Path::new("b.pLy")));
        assert!(!is_mesh_path(Path::new("b.xyz")));
        assert!(!is_mesh_path(Path::new("stl")));
        assert!(!is_mesh_path(Path::new("b.stl.txt")));
    }

    #[test]
    fn missing_input_is_a_run_error() {
        let e = discover(&[PathBuf::from("/nonexistent/sensorless-batch")]).unwrap_err();
        assert!(matches!(e, BatchError::Input { .. }), "{e}");
    }
}

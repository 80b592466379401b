//! Regenerates the bundled shapes: `cargo run --example generate_datasets [DATASETS_DIR]`
//! writes `DATASETS_DIR/bundled/*.obj` and `manifest.json` (default `datasets`), exactly the bytes
//! `tests/shapes.rs` checks against.

use std::path::PathBuf;

fn main() -> Result<(), sensorless::shapes::ShapesError> {
    let root = std::env::args_os()
        .nth(1)
        .map_or_else(|| PathBuf::from("datasets"), PathBuf::from);
    let written = sensorless::shapes::write_bundle(&root.join("bundled"))?;
    println!(
        "wrote {} files to {}",
        written.len(),
        root.join("bundled").display()
    );
    Ok(())
}

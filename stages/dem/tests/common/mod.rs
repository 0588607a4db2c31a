//! Helpers shared by the DEM reader tests that make their fixtures with GDAL's tools.

use std::path::Path;
use std::process::Command;

/// Runs `gdal_translate -q ARGS SRC DST`, failing the test with GDAL's own message.
pub fn translate(args: &[&str], src: &Path, dst: &Path) {
    let out = Command::new("gdal_translate")
        .arg("-q")
        .args(args)
        .arg(src)
        .arg(dst)
        .output()
        .expect("gdal_translate runs (apt-get install gdal-bin)");
    assert!(
        out.status.success(),
        "gdal_translate {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

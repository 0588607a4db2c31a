//! Build script of runup-solver: its tests that read `../shared/data` are ignored unless
//! RUNUP_REFERENCE_DATA names it at build time (`cfg(runup_reference_data)`): listed as
//! ignored, never "skipped" and passed.

fn main() {
    println!("cargo:rustc-check-cfg=cfg(runup_reference_data)");
    println!("cargo:rerun-if-env-changed=RUNUP_REFERENCE_DATA");
    if std::env::var_os("RUNUP_REFERENCE_DATA").is_some_and(|d| !d.is_empty()) {
        println!("cargo:rustc-cfg=runup_reference_data");
    }
}

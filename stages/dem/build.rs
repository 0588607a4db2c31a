//! Build script of runup-dem: tests that read `../shared/data` are ignored unless
//! RUNUP_REFERENCE_DATA names it at build time (`cfg(runup_reference_data)`), and those that
//! run GDAL unless `gdal_translate` runs at build time (`cfg(runup_gdal)`).

fn main() {
    println!("cargo:rustc-check-cfg=cfg(runup_reference_data)");
    println!("cargo:rerun-if-env-changed=RUNUP_REFERENCE_DATA");
    if std::env::var_os("RUNUP_REFERENCE_DATA").is_some_and(|d| !d.is_empty()) {
        println!("cargo:rustc-cfg=runup_reference_data");
    }
    println!("cargo:rustc-check-cfg=cfg(runup_gdal)");
    println!("cargo:rerun-if-env-changed=PATH");
    let gdal = std::process::Command::new("gdal_translate")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if gdal {
        println!("cargo:rustc-cfg=runup_gdal");
    }
}

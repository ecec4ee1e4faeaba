//! Links the server's DDS shim (libmodeshaper_bus.so), which CMake builds under service/bus.
//!
//! The library is looked up in `MODESHAPER_BUS_LIB_DIR`, else in `<workspace>/build/service/bus`.
//! CMake knows nothing of cargo; build the `modeshaper_bus` target first (see docs/service.md).
use std::env;
use std::path::{Path, PathBuf};

fn main() {
    let manifest = PathBuf::from(env::var("CARGO_MANIFEST_DIR").unwrap());
    let workspace = manifest.parent().and_then(Path::parent).unwrap().to_path_buf();
    println!("cargo:rerun-if-env-changed=MODESHAPER_BUS_LIB_DIR");
    let lib_dir = env::var_os("MODESHAPER_BUS_LIB_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace.join("build").join("service").join("bus"));
    assert!(
        lib_dir.join("libmodeshaper_bus.so").exists(),
        "libmodeshaper_bus.so not found in {} (build the CMake target modeshaper_bus, or set MODESHAPER_BUS_LIB_DIR)",
        lib_dir.display()
    );
    println!("cargo:rerun-if-changed={}", lib_dir.join("libmodeshaper_bus.so").display());
    println!("cargo:rustc-link-search=native={}", lib_dir.display());
    println!("cargo:rustc-link-lib=dylib=modeshaper_bus");
    println!("cargo:rustc-link-arg=-Wl,-rpath,{}", lib_dir.display());
    // A dependency's link-arg does not reach this binary: add the engine's library folder too
    // (published by modeshaper-engine's build script as `links` metadata).
    if let Ok(engine_dir) = env::var("DEP_MODESHAPER_C_LIB_DIR") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{engine_dir}");
    }
}

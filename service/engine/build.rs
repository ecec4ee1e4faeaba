//! Links the engine's C ABI (libmodeshaper_c.so), which CMake builds.
//!
//! The library is looked up in `MODESHAPER_LIB_DIR`, else in `<workspace>/build/engine`. When
//! it is missing there, this script configures and builds the CMake target `modeshaper_c` in
//! `<workspace>/build` so that a plain `cargo build` works on a machine with the Debian
//! dependencies installed (deploy/install-deps.sh). CMake knows nothing of cargo.
use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

fn run(cmd: &mut Command) {
    let status = cmd.status().unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    assert!(status.success(), "{cmd:?} failed with {status}");
}

fn main() {
    let manifest = PathBuf::from(env::var("CARGO_MANIFEST_DIR").unwrap());
    let workspace = manifest.parent().and_then(Path::parent).unwrap().to_path_buf();
    println!("cargo:rerun-if-env-changed=MODESHAPER_LIB_DIR");
    let lib_dir = match env::var_os("MODESHAPER_LIB_DIR") {
        Some(dir) => PathBuf::from(dir),
        None => {
            let build = workspace.join("build");
            let lib_dir = build.join("engine");
            if !lib_dir.join("libmodeshaper_c.so").exists() {
                if !build.join("CMakeCache.txt").exists() {
                    run(Command::new("cmake").arg("-S").arg(&workspace).arg("-B").arg(&build).args(["-G", "Ninja"]));
                }
                run(Command::new("cmake").arg("--build").arg(&build).args(["--target", "modeshaper_c"]));
            }
            lib_dir
        }
    };
    assert!(
        lib_dir.join("libmodeshaper_c.so").exists(),
        "libmodeshaper_c.so not found in {}",
        lib_dir.display()
    );
    println!("cargo:rerun-if-changed={}", lib_dir.join("libmodeshaper_c.so").display());
    println!("cargo:rustc-link-search=native={}", lib_dir.display());
    println!("cargo:rustc-link-lib=dylib=modeshaper_c");
    // Binaries and tests find the library without LD_LIBRARY_PATH.
    println!("cargo:rustc-link-arg=-Wl,-rpath,{}", lib_dir.display());
    println!("cargo:lib_dir={}", lib_dir.display());
}

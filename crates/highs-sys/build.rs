//! Compiles the vendored HiGHS 1.16.0 with the `cc` crate: no CMake, no configure step, no
//! libclang (the C API bindings ship pre-generated in `src/bindings.rs`).
//!
//! What it compiles is what the upstream CMake build compiles by default: the files listed in
//! `HiGHS/sources.txt` (taken from HiGHS's `cmake/sources.cmake`), with the static
//! configuration header `config/HConfig.h`, the same include directories and the same
//! release flags. HiGHS is always built optimised, whatever the Cargo profile: a debug
//! build of the solver would make every test many times slower and it is never stepped into.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};

fn main() {
    let crate_dir = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let highs = crate_dir.join("HiGHS").join("highs");
    let list = crate_dir.join("HiGHS").join("sources.txt");
    println!("cargo:rerun-if-changed={}", list.display());
    println!("cargo:rerun-if-changed=config/HConfig.h");
    println!("cargo:rerun-if-changed=HiGHS/highs");
    println!("cargo:rerun-if-changed=HiGHS/extern");

    let sources = read_sources(&list, &highs);
    let (c_sources, cpp_sources): (Vec<&PathBuf>, Vec<&PathBuf>) = sources
        .iter()
        .partition(|path| path.extension().is_some_and(|ext| ext == "c"));

    let target = env::var("TARGET").expect("set by cargo");
    let msvc = target.contains("msvc");
    let x86 = target.starts_with("x86_64") || target.starts_with("i686");

    // C++ first: its archive is listed before the C one on the link line, as static archives
    // must come before the archives they call into.
    let mut cpp = base_build(&crate_dir, &highs);
    cpp.cpp(true).files(&cpp_sources);
    if msvc {
        cpp.flag("/EHsc").flag("/bigobj");
    } else {
        cpp.std("c++11").flag("-fexceptions").flag("-w");
        if x86 {
            // The CMake build adds -mpopcnt on x86 where the compiler takes it.
            cpp.flag_if_supported("-mpopcnt");
        }
    }
    cpp.compile("highs");

    let mut c = base_build(&crate_dir, &highs);
    c.files(&c_sources);
    if !msvc {
        c.flag("-w");
    }
    c.compile("highs_c");
}

/// The settings the C and C++ parts share: optimised, no debug info, HiGHS's include
/// directories, warnings off (third-party code: they are HiGHS's to fix, not ours to read).
fn base_build(crate_dir: &Path, highs: &Path) -> cc::Build {
    let mut build = cc::Build::new();
    build
        .opt_level(3)
        .debug(false)
        .define("NDEBUG", None)
        .warnings(false)
        .extra_warnings(false)
        .include(crate_dir.join("config"))
        .include(crate_dir.join("HiGHS").join("extern"))
        .include(highs);
    for dir in [
        "interfaces",
        "io",
        "io/filereader",
        "ipm",
        "ipm/ipx",
        "ipm/basiclu",
        "lp_data",
        "mip",
        "model",
        "parallel",
        "pdlp",
        "pdlp/cupdlp",
        "pdlp/hipdlp",
        "presolve",
        "qpsolver",
        "simplex",
        "util",
    ] {
        build.include(highs.join(dir));
    }
    build
}

/// The source files of `sources.txt`, one path per line relative to `HiGHS/highs`; `#` starts
/// a comment. A listed file that is missing stops the build with its name.
fn read_sources(list: &Path, highs: &Path) -> Vec<PathBuf> {
    let text = fs::read_to_string(list)
        .unwrap_or_else(|err| panic!("cannot read {}: {err}", list.display()));
    text.lines()
        .map(str::trim)
        .filter(|line| !line.is_empty() && !line.starts_with('#'))
        .map(|line| {
            let path = highs.join(line);
            assert!(
                path.is_file(),
                "{}: listed source {line} is not in {}",
                list.display(),
                highs.display()
            );
            path
        })
        .collect()
}

//! Compiles the C shim for the FMI 2.0 variadic logger (csrc/fmi2_logger.c) and passes the
//! target triple to the crate's tests and examples (they compile the C test FMUs in
//! tests/c-fmus with the `cc` crate at run time, which needs to know the target).

fn main() {
    println!("cargo:rerun-if-changed=csrc/fmi2_logger.c");
    cc::Build::new()
        .file("csrc/fmi2_logger.c")
        .warnings(true)
        .compile("exocosim_fmi2_logger");
    let target = std::env::var("TARGET").expect("cargo sets TARGET for build scripts");
    let host = std::env::var("HOST").expect("cargo sets HOST for build scripts");
    println!("cargo:rustc-env=EXOCOSIM_TARGET={target}");
    println!("cargo:rustc-env=EXOCOSIM_HOST={host}");
}

//! Compiles the C shim behind the FMI 2.0 logger callback: the logger is
//! variadic (printf-style) and stable Rust cannot define variadic functions.

#![forbid(unsafe_code)]

fn main() {
    println!("cargo:rerun-if-changed=src/fmu/logger.c");
    cc::Build::new()
        .file("src/fmu/logger.c")
        .warnings(true)
        .compile("fmu_master_logger");
}

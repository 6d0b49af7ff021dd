//! Compiles the variadic FMI logger callback, which stable Rust cannot define (csrc/logger.c).
fn main() {
    println!("cargo:rerun-if-changed=csrc/logger.c");
    cc::Build::new()
        .file("csrc/logger.c")
        .warnings(true)
        .compile("fmi2_import_logger");
}

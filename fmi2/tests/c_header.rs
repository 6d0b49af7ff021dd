//! The `fmi2` crate's declarations against the official FMI 2.0 headers.
//!
//! 1. cbindgen turns `src/lib.rs` (its source, no macro expansion) into a C header,
//!    `tests/c/fmi2_rust.h`, every name prefixed `rs_`. The file is kept in the repository, so a
//!    reader sees what the Rust side declares in C; this test fails when it is out of date
//!    (`THERMOREG_BLESS_HEADER=1` rewrites it).
//! 2. `tests/c/signature_check.c` includes the official `fmi2Functions.h` and that header and
//!    asserts, with `_Static_assert(__builtin_types_compatible_p(...))`, that each `rs_` type
//!    is the official type: a wrong parameter type, count, order or const-ness in `src/lib.rs`
//!    is a compile error. This test compiles it (so does tests/python/test_fmu_c_headers.py).
//!
//! The three `int` wrappers (`fmi2StatusRaw`, `fmi2Type`, `fmi2StatusKind`) are written as the
//! official enum types they stand for, and `fmi2CallbackFunctions` as the official struct; the
//! C file checks their sizes, the constants and each field's type and offset.

#[path = "support/headers.rs"]
mod headers;

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The names `src/lib.rs` declares at top level (`pub type`, `pub struct`, `pub enum`).
fn declared(source: &str) -> Vec<String> {
    source
        .lines()
        .filter_map(|line| {
            ["pub type ", "pub struct ", "pub enum "]
                .iter()
                .find_map(|p| line.strip_prefix(p))
        })
        .map(|rest| {
            rest.chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect()
        })
        .collect()
}

/// Spelled as the official header's own types in the generated header (see the module doc).
const AS_OFFICIAL: [(&str, &str); 5] = [
    ("fmi2StatusRaw", "fmi2Status"),
    ("fmi2Type", "fmi2Type"),
    ("fmi2StatusKind", "fmi2StatusKind"),
    ("fmi2CallbackFunctions", "fmi2CallbackFunctions"),
    ("fmi2EventInfo", "fmi2EventInfo"),
];

fn generate() -> String {
    let lib = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs");
    let source = std::fs::read_to_string(&lib).expect("read src/lib.rs");
    let mut config = cbindgen::Config {
        language: cbindgen::Language::C,
        usize_is_size_t: true,
        include_guard: Some("THERMOREG_FMI2_RUST_H".into()),
        no_includes: true,
        sys_includes: vec!["stddef.h".into()],
        autogen_warning: Some(
            "/* Generated from fmi2/src/lib.rs by cbindgen (fmi2/tests/c_header.rs): do not edit.\n \
             * Checked against the official fmi2Functions.h by tests/c/signature_check.c. */"
                .into(),
        ),
        documentation: false,
        ..Default::default()
    };
    for name in declared(&source) {
        // The Rust-only enum of known statuses is no C declaration.
        if name == "fmi2Status" {
            config.export.exclude.push(name);
            continue;
        }
        match AS_OFFICIAL.iter().find(|(rust, _)| *rust == name) {
            Some((rust, c)) => {
                config.export.rename.insert(rust.to_string(), c.to_string());
                config.export.exclude.push(rust.to_string());
            }
            None => {
                config
                    .export
                    .rename
                    .insert(name.clone(), format!("rs_{name}"));
                config.export.include.push(name);
            }
        }
    }
    for (c, rust) in [("fmi2True", "fmi2True"), ("fmi2False", "fmi2False")] {
        config.export.rename.insert(rust.into(), format!("rs_{c}"));
    }
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(&lib)
        .generate()
        .expect("cbindgen parses src/lib.rs");
    let mut out = Vec::new();
    bindings.write(&mut out);
    let mut text = String::from_utf8(out).expect("UTF-8");
    // What cbindgen cannot say: the values of the int wrappers' constants and the layout of
    // the callback struct as Rust sees it.
    use fmi2::*;
    use std::mem::{offset_of, size_of};
    let guard_end = text.rfind("#endif").expect("include guard");
    let mut extra = String::from("/* Values and layout as the Rust compiler sees them. */\n");
    for (name, value) in [
        ("fmi2OK", fmi2StatusRaw::fmi2OK.0),
        ("fmi2Warning", fmi2StatusRaw::fmi2Warning.0),
        ("fmi2Discard", fmi2StatusRaw::fmi2Discard.0),
        ("fmi2Error", fmi2StatusRaw::fmi2Error.0),
        ("fmi2Fatal", fmi2StatusRaw::fmi2Fatal.0),
        ("fmi2Pending", fmi2StatusRaw::fmi2Pending.0),
        ("fmi2ModelExchange", fmi2Type::fmi2ModelExchange.0),
        ("fmi2CoSimulation", fmi2Type::fmi2CoSimulation.0),
        ("fmi2DoStepStatus", fmi2StatusKind::fmi2DoStepStatus.0),
        ("fmi2PendingStatus", fmi2StatusKind::fmi2PendingStatus.0),
        (
            "fmi2LastSuccessfulTime",
            fmi2StatusKind::fmi2LastSuccessfulTime.0,
        ),
        ("fmi2Terminated", fmi2StatusKind::fmi2Terminated.0),
    ] {
        extra += &format!("#define rs_{name} {value}\n");
    }
    extra += &format!(
        "#define rs_sizeof_int_wrapper {}\n",
        size_of::<fmi2StatusRaw>()
    );
    extra += &format!(
        "#define rs_sizeof_fmi2CallbackFunctions {}\n",
        size_of::<fmi2CallbackFunctions>()
    );
    for (field, offset) in [
        ("logger", offset_of!(fmi2CallbackFunctions, logger)),
        (
            "allocateMemory",
            offset_of!(fmi2CallbackFunctions, allocateMemory),
        ),
        ("freeMemory", offset_of!(fmi2CallbackFunctions, freeMemory)),
        (
            "stepFinished",
            offset_of!(fmi2CallbackFunctions, stepFinished),
        ),
        (
            "componentEnvironment",
            offset_of!(fmi2CallbackFunctions, componentEnvironment),
        ),
    ] {
        extra += &format!("#define rs_offsetof_fmi2CallbackFunctions_{field} {offset}\n");
    }
    extra += &format!(
        "#define rs_sizeof_fmi2EventInfo {}\n",
        size_of::<fmi2EventInfo>()
    );
    for (field, offset) in [
        (
            "newDiscreteStatesNeeded",
            offset_of!(fmi2EventInfo, newDiscreteStatesNeeded),
        ),
        (
            "terminateSimulation",
            offset_of!(fmi2EventInfo, terminateSimulation),
        ),
        (
            "nominalsOfContinuousStatesChanged",
            offset_of!(fmi2EventInfo, nominalsOfContinuousStatesChanged),
        ),
        (
            "valuesOfContinuousStatesChanged",
            offset_of!(fmi2EventInfo, valuesOfContinuousStatesChanged),
        ),
        (
            "nextEventTimeDefined",
            offset_of!(fmi2EventInfo, nextEventTimeDefined),
        ),
        ("nextEventTime", offset_of!(fmi2EventInfo, nextEventTime)),
    ] {
        extra += &format!("#define rs_offsetof_fmi2EventInfo_{field} {offset}\n");
    }
    text.insert_str(guard_end, &format!("{extra}\n"));
    text
}

#[test]
fn generated_header_is_up_to_date() {
    let path = repo().join("tests/c/fmi2_rust.h");
    let generated = generate();
    if std::env::var_os("THERMOREG_BLESS_HEADER").is_some() {
        std::fs::write(&path, &generated).expect("write tests/c/fmi2_rust.h");
        return;
    }
    let kept = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        kept == generated,
        "tests/c/fmi2_rust.h is not what cbindgen makes of fmi2/src/lib.rs; regenerate it with \
         THERMOREG_BLESS_HEADER=1 cargo test -p fmi2 --test c_header, and review the diff"
    );
}

#[test]
fn every_function_type_is_checked_by_signature_check_c() {
    let source = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs"))
        .expect("read src/lib.rs");
    let check = std::fs::read_to_string(repo().join("tests/c/signature_check.c"))
        .expect("read tests/c/signature_check.c");
    let types: Vec<String> = declared(&source)
        .into_iter()
        .filter(|n| n.starts_with("fmi2") && !n.starts_with("fmi2Status"))
        .collect();
    assert!(types.len() > 40, "{types:?}");
    for name in types
        .iter()
        .filter(|n| !AS_OFFICIAL.iter().any(|(r, _)| r == n))
    {
        assert!(
            check.contains(&format!("SAME({name});"))
                || check.contains(&format!("SAME_FUNCTION({name});")),
            "tests/c/signature_check.c does not check {name}"
        );
    }
}

#[test]
fn generated_header_matches_the_official_fmi2_functions_h() {
    let headers = headers::official_headers().unwrap_or_else(|why| panic!("{why}"));
    let compiler = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = std::env::temp_dir().join(format!("fmi2-signature-check-{}.o", std::process::id()));
    let source = generate();
    // Compile against the freshly generated text, so this test is about src/lib.rs as it is
    // now, whether or not tests/c/fmi2_rust.h was regenerated.
    let dir = std::env::temp_dir().join(format!("fmi2-rust-h-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(dir.join("fmi2_rust.h"), source).expect("write header");
    // Next to it, since `#include "fmi2_rust.h"` looks in the including file's folder first.
    std::fs::copy(
        repo().join("tests/c/signature_check.c"),
        dir.join("signature_check.c"),
    )
    .expect("copy tests/c/signature_check.c");
    let result = Command::new(&compiler)
        .args(["-std=c11", "-Wall", "-Wextra", "-pedantic", "-Werror", "-c"])
        .arg(format!("-I{}", headers.display()))
        .arg(dir.join("signature_check.c"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {compiler}: {e}"));
    let _ = std::fs::remove_file(&out);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        result.status.success(),
        "tests/c/signature_check.c does not compile: the fmi2 crate disagrees with \
         fmi2Functions.h:\n{}",
        String::from_utf8_lossy(&result.stderr)
    );
}

//! An FMU whose binary is cut to half its size is refused with a message
//! (it used to kill the host with SIGBUS inside dlopen), leaves no extraction directory
//! behind, and the extraction directories of ended processes are removed by the next one.
//! One test in its own process: it points TMPDIR at a private directory.

mod support;

use std::path::Path;

fn extraction_dirs(tmp: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(tmp)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("fmi2-import-"))
        .collect();
    names.sort();
    names
}

#[test]
fn a_truncated_binary_is_refused_and_leftovers_of_ended_processes_are_removed() {
    let work = tempfile::tempdir().unwrap();
    let tmp = work.path().join("tmp");
    std::fs::create_dir(&tmp).unwrap();
    // A pid that has ended: a child that was waited for (pids are not reused at once).
    let mut child = std::process::Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let dead_dir = tmp.join(format!("fmi2-import-{dead}-AbC123"));
    std::fs::create_dir_all(dead_dir.join("binaries")).unwrap();
    // pid 1 runs as long as the system does; a name without a pid is not this crate's.
    let live_dir = tmp.join("fmi2-import-1-XyZ789");
    std::fs::create_dir(&live_dir).unwrap();
    let foreign = tmp.join("fmi2-import-noPid");
    std::fs::create_dir(&foreign).unwrap();
    std::env::set_var("TMPDIR", &tmp);

    let so = support::build_tiny_so(work.path(), "Tiny", &[]);
    let binary = std::fs::read(&so).unwrap();
    let half = &binary[..binary.len() / 2];
    let fmu = work.path().join("Half.fmu");
    support::write_zip(
        &fmu,
        &[
            support::Entry::File(
                "modelDescription.xml",
                support::tiny_model_description("Tiny", true).into_bytes(),
            ),
            support::Entry::File("binaries/linux64/Tiny.so", half.to_vec()),
        ],
    );
    let e = fmi2_import::Fmu::open(&fmu).unwrap_err().to_string();
    assert!(
        e.starts_with("Half.fmu: binaries/linux64/Tiny.so cannot be loaded: it is truncated"),
        "{e}"
    );
    assert!(
        e.contains(&format!("of a file of {} bytes", half.len())),
        "{e}"
    );
    assert_eq!(
        extraction_dirs(&tmp),
        ["fmi2-import-1-XyZ789", "fmi2-import-noPid"],
        "the failed open removed its own directory and the ended process's"
    );
    // The whole binary still loads.
    support::write_zip(
        &fmu,
        &[
            support::Entry::File(
                "modelDescription.xml",
                support::tiny_model_description("Tiny", true).into_bytes(),
            ),
            support::Entry::File("binaries/linux64/Tiny.so", binary),
        ],
    );
    let opened = fmi2_import::Fmu::open(&fmu).unwrap();
    let own = opened
        .directory()
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    assert!(
        own.starts_with(&format!("fmi2-import-{}-", std::process::id())),
        "{own}"
    );
}

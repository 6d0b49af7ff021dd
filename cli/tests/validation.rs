//! Model descriptions are checked as fmpy validates them: an FMU whose modelDescription.xml
//! breaks a rule of FMI 2.0 (sections 2.2.7 and 2.2.8) is refused with a message naming the
//! file, the line and the rule; `--lenient` runs it anyway. Each case is the project's
//! SpikingRegulator with one change to its model description (the binary is untouched, so the
//! lenient run works).

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_thermoreg");
const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn regulator() -> PathBuf {
    let dir = std::env::var_os("THERMOREG_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(ROOT).join("target/fmu"));
    let fmu = dir.join("SpikingRegulator.fmu");
    assert!(
        fmu.is_file(),
        "no FMUs in {}: run `cargo run --release -p fmu-build` or set THERMOREG_FMU_DIR",
        dir.display()
    );
    fmu
}

/// A copy of `fmu` at `out` whose modelDescription.xml is `edit` of the original.
fn with_model_description(fmu: &Path, out: &Path, edit: impl Fn(&str) -> String) {
    let mut archive = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut writer = zip::ZipWriter::new(std::fs::File::create(out).unwrap());
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o755);
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        let name = entry.name().to_string();
        if entry.is_dir() {
            writer.add_directory(name, options).unwrap();
            continue;
        }
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).unwrap();
        if name == "modelDescription.xml" {
            let text = String::from_utf8(bytes).unwrap();
            let edited = edit(&text);
            assert_ne!(edited, text, "the edit changed nothing");
            bytes = edited.into_bytes();
        }
        writer.start_file(name, options).unwrap();
        writer.write_all(&bytes).unwrap();
    }
    writer.finish().unwrap();
}

fn run(fmu: &Path, lenient: bool) -> Output {
    let mut command = Command::new(BIN);
    command
        .args([
            "cosim",
            fmu.to_str().unwrap(),
            "--stop",
            "0.01",
            "--step",
            "0.001",
        ])
        .env_remove("THERMOREG_FMU_DIR")
        .current_dir(ROOT);
    if lenient {
        command.arg("--lenient");
    }
    command.output().unwrap()
}

fn remove_model_structure(xml: &str) -> String {
    let start = xml.find("<ModelStructure>").unwrap();
    let end = xml.find("</ModelStructure>").unwrap() + "</ModelStructure>".len();
    format!("{}{}", &xml[..start], &xml[end..])
}

/// The line of the first occurrence of `needle` in the original model description.
fn line_of(xml: &str, needle: &str) -> usize {
    xml[..xml.find(needle).unwrap()].matches('\n').count() + 1
}

#[test]
fn each_forbidden_model_description_is_refused_and_runs_with_lenient() {
    let fmu = regulator();
    let original = {
        let mut archive = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
        let mut text = String::new();
        archive
            .by_name("modelDescription.xml")
            .unwrap()
            .read_to_string(&mut text)
            .unwrap();
        text
    };
    let spikes1 = r#"name="spikes1" valueReference="17" causality="output" variability="discrete""#;
    let feedforward =
        r#"name="feedforward" valueReference="129" causality="parameter" variability="fixed""#;
    let first_output = r#"<Unknown index="3" dependencies=""/>"#;
    type Edit = Box<dyn Fn(&str) -> String>;
    let cases: Vec<(&str, Edit, String, Option<usize>)> = vec![
        (
            "integer-continuous",
            Box::new(move |x| x.replacen(spikes1, &spikes1.replace("discrete", "continuous"), 1)),
            "variable \"spikes1\": Integer variables cannot be continuous".into(),
            Some(line_of(&original, spikes1)),
        ),
        (
            "parameter-continuous",
            Box::new(move |x| {
                x.replacen(feedforward, &feedforward.replace("fixed", "continuous"), 1)
            }),
            "causality=\"parameter\" with variability=\"continuous\" is not allowed".into(),
            Some(line_of(&original, feedforward)),
        ),
        (
            "output-not-listed",
            Box::new(move |x| x.replacen(first_output, "", 1)),
            "<ModelStructure><Outputs> does not list the output".into(),
            None,
        ),
        (
            "index-out-of-range",
            Box::new(move |x| x.replacen(first_output, r#"<Unknown index="999"/>"#, 1)),
            format!(
                "<Unknown index=\"999\">: not the 1-based index of one of the {} ScalarVariables",
                original.matches("<ScalarVariable ").count()
            ),
            Some(line_of(&original, first_output)),
        ),
        (
            "index-of-an-input",
            Box::new(move |x| x.replacen(first_output, r#"<Unknown index="1"/>"#, 1)),
            "<Unknown index=\"1\">: variable \"T_core\" is not an output".into(),
            Some(line_of(&original, first_output)),
        ),
        (
            "no-model-structure",
            Box::new(remove_model_structure),
            "has no <ModelStructure>, which FMI 2.0 section 2.2.8 requires".into(),
            None,
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (name, edit, message, line) in cases {
        let broken = dir.path().join(format!("{name}.fmu"));
        with_model_description(&fmu, &broken, edit);
        let refused = run(&broken, false);
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert!(!refused.status.success(), "{name}: ran\n{stderr}");
        assert!(stderr.contains(&message), "{name}: {stderr}");
        let file = format!("{name}.fmu: modelDescription.xml");
        assert!(stderr.contains(&file), "{name}: {stderr}");
        if let Some(line) = line {
            assert!(
                stderr.contains(&format!("{file}:{line}")),
                "{name}: {stderr}"
            );
        }
        assert!(stderr.contains("--lenient"), "{name}: {stderr}");
        let ran = run(&broken, true);
        let stderr = String::from_utf8_lossy(&ran.stderr);
        assert!(ran.status.success(), "{name} with --lenient: {stderr}");
        assert!(
            stderr.contains(&message),
            "{name}: the warning is missing: {stderr}"
        );
    }
}

//! `thermoreg cosim` with String variables and direct-feedthrough outputs, on the Reference
//! FMUs' Feedthrough (in `../shared/peers`; each test is skipped with a message where it is
//! absent), whose outputs copy its inputs of every type, String included.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_thermoreg");
const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn feedthrough() -> Option<PathBuf> {
    let found = [
        Path::new(ROOT).join("../shared/peers/reference-fmus-fmi2/Feedthrough.fmu"),
        PathBuf::from("/work/shared/peers/reference-fmus-fmi2/Feedthrough.fmu"),
    ]
    .into_iter()
    .find(|p| p.is_file());
    if found.is_none() {
        eprintln!("skipped: the Reference FMUs are absent (../shared/peers/reference-fmus-fmi2)");
    }
    found
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .env_remove("THERMOREG_FMU_DIR")
        .current_dir(ROOT)
        .output()
        .unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// `--set` on a single FMU takes the whole text after the first `=` as the String; the
/// String output (its direct feedthrough) is recorded in each row, quoted as RFC 4180 asks
/// for a comma and double quotes.
#[test]
fn a_string_set_on_a_single_fmu_is_recorded_and_quoted() {
    let Some(fmu) = feedthrough() else { return };
    let output = run(&[
        "cosim",
        fmu.to_str().unwrap(),
        "--stop",
        "1",
        "--step",
        "0.5",
        "--set",
        "String_input=a, \"b\" = c",
        "--vars",
        "String_output,Int32_output",
        "-q",
    ]);
    assert!(output.status.success(), "{}", text(&output.stderr));
    let csv = text(&output.stdout);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "time,String_output,Int32_output");
    for (line, t) in lines[1..].iter().zip(["0.0", "0.5", "1.0"]) {
        assert_eq!(*line, format!("{t},\"a, \"\"b\"\" = c\",0"));
    }
    assert_eq!(lines.len(), 4);
}

fn chain(dir: &Path, fmu: &Path, connector: &str) -> PathBuf {
    let ssd = dir.join("chain.ssd");
    let source = format!("file://{}", fmu.display());
    std::fs::write(
        &ssd,
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="chain">
  <ssd:System name="chain">
    <ssd:Elements>
      <ssd:Component name="a" source="{source}"/>
      <ssd:Component name="b" source="{source}"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="String_output" endElement="b" endConnector="{connector}"/>
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"#
        ),
    )
    .unwrap();
    ssd
}

/// A String connection a.String_output -> b.String_input carries the value set with
/// `--set a.String_input=...` to b, from the initial exchange on.
#[test]
fn a_string_connection_carries_the_value_to_the_next_component() {
    let Some(fmu) = feedthrough() else { return };
    let dir = tempfile::tempdir().unwrap();
    let ssd = chain(dir.path(), &fmu, "String_input");
    let output = run(&[
        "cosim",
        ssd.to_str().unwrap(),
        "--stop",
        "1",
        "--step",
        "0.25",
        "--set",
        "a.String_input=from a",
        "--vars",
        "a.String_output,b.String_output",
        "-q",
    ]);
    assert!(output.status.success(), "{}", text(&output.stderr));
    let csv = text(&output.stdout);
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 5);
    for row in rows {
        assert!(row.ends_with(",from a,from a"), "{row}");
    }
}

/// A String output cannot feed an Integer input: the connection is refused with both types.
#[test]
fn a_string_connection_to_another_type_is_refused() {
    let Some(fmu) = feedthrough() else { return };
    let dir = tempfile::tempdir().unwrap();
    let ssd = chain(dir.path(), &fmu, "Int32_input");
    let output = run(&[
        "cosim",
        ssd.to_str().unwrap(),
        "--stop",
        "1",
        "--step",
        "0.5",
    ]);
    assert!(!output.status.success());
    let stderr = text(&output.stderr);
    assert!(
        stderr.contains("type mismatch: a.String_output is String but b.Int32_input is Integer"),
        "{stderr}"
    );
}

/// An input file holds numbers (fmpy's format): a column for a String input is refused,
/// naming the file and the column.
#[test]
fn an_input_column_for_a_string_input_is_refused() {
    let Some(fmu) = feedthrough() else { return };
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.csv");
    std::fs::write(&input, "time,String_input\n0,1\n1,2\n").unwrap();
    let output = run(&[
        "cosim",
        fmu.to_str().unwrap(),
        "--stop",
        "1",
        "--step",
        "0.5",
        "--input",
        input.to_str().unwrap(),
    ]);
    assert!(!output.status.success());
    let stderr = text(&output.stderr);
    assert!(
        stderr.contains("in.csv: column '")
            && stderr.contains("String_input' feeds a String input"),
        "{stderr}"
    );
}

/// Int32_output depends directly on Int32_input (ModelStructure): each row holds the input
/// of its own time, held from the input file's rows (0 until 0.5 s, then 7), not the one the
/// last step started with (which would put 0 at 0.5 s and 7 from 0.75 s on).
#[test]
fn a_direct_feedthrough_output_holds_the_input_of_its_row() {
    let Some(fmu) = feedthrough() else { return };
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.csv");
    std::fs::write(&input, "time,Int32_input\n0,0\n0.5,7\n1,7\n").unwrap();
    let output = run(&[
        "cosim",
        fmu.to_str().unwrap(),
        "--stop",
        "1",
        "--step",
        "0.25",
        "--input",
        input.to_str().unwrap(),
        "--vars",
        "Int32_output",
        "-q",
    ]);
    assert!(output.status.success(), "{}", text(&output.stderr));
    let csv = text(&output.stdout);
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows, ["0.0,0", "0.25,0", "0.5,7", "0.75,7", "1.0,7"]);
}

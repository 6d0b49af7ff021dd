//! The feedforward gain shipped in `systems/thermoregulator.ssd` (and `thermoregulator-day.ssd`)
//! is the one `thermoreg tune` derives (DESIGN.md 3.6), and the file is exactly what
//! `thermoreg tune --write-system` writes;
//! the paper's K = 0.9 lives on in `systems/thermoregulator-k-paper.ssd`, which differs from
//! it only in that value and the system's name.

use std::path::{Path, PathBuf};
use std::process::Command;

fn systems() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../systems")
}

fn thermoreg(args: &[&str]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_thermoreg"))
        .args(args)
        .output()
        .expect("run thermoreg");
    assert!(
        out.status.success(),
        "thermoreg {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The value of the regulator's K binding (the one `<ssv:Parameter name="K">` of the file).
fn bound_k(text: &str) -> f64 {
    const KEY: &str = r#"<ssv:Parameter name="K"><ssv:Real value=""#;
    assert_eq!(text.matches(KEY).count(), 1, "one K binding");
    let at = text.find(KEY).unwrap() + KEY.len();
    text[at..at + text[at..].find('"').unwrap()]
        .parse()
        .unwrap()
}

#[test]
fn the_shipped_k_is_the_tuned_k_and_the_paper_variant_keeps_0_9() {
    let json: serde_json::Value =
        serde_json::from_slice(&thermoreg(&["tune", "--json"]).stdout).unwrap();
    let k_tuned = json["k_tuned"].as_f64().unwrap();
    let shipped = std::fs::read_to_string(systems().join("thermoregulator.ssd")).unwrap();
    // Bit for bit: the file holds the shortest decimal of the same f64.
    assert_eq!(
        bound_k(&shipped),
        k_tuned,
        "rerun `thermoreg tune --write-system systems/thermoregulator.ssd`"
    );

    let day = std::fs::read_to_string(systems().join("thermoregulator-day.ssd")).unwrap();
    assert_eq!(bound_k(&day), k_tuned, "thermoregulator-day.ssd");

    let paper = std::fs::read_to_string(systems().join("thermoregulator-k-paper.ssd")).unwrap();
    assert_eq!(bound_k(&paper), json["k_paper"].as_f64().unwrap());
    assert_eq!(bound_k(&paper), 0.9);
    // Apart from the comment, only the name and K differ.
    let body = |t: &str| t[t.find("-->").unwrap()..].to_string();
    assert_eq!(
        body(&paper)
            .replace("thermoregulator-k-paper\"", "thermoregulator\"")
            .replace(r#"value="0.9""#, &format!(r#"value="{k_tuned}""#)),
        body(&shipped)
    );
}

#[test]
fn write_system_regenerates_the_shipped_file_byte_for_byte() {
    let dir = std::env::temp_dir().join(format!("thermoreg-system-k-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // From the paper variant with the shipped file's comment and name: the command must write
    // exactly the shipped file.
    let shipped = std::fs::read_to_string(systems().join("thermoregulator.ssd")).unwrap();
    let stale = shipped.replace(
        &format!(r#"value="{}""#, bound_k(&shipped)),
        r#"value="0.9""#,
    );
    assert_ne!(stale, shipped);
    let copy = dir.join("thermoregulator.ssd");
    std::fs::write(&copy, &stale).unwrap();
    let out = thermoreg(&["tune", "--json", "--write-system", copy.to_str().unwrap()]);
    // stdout stays the JSON document; the note about the file goes to stderr.
    serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("(was 0.9)"));
    assert_eq!(std::fs::read_to_string(&copy).unwrap(), shipped);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn write_system_refuses_params() {
    let out = Command::new(env!("CARGO_BIN_EXE_thermoreg"))
        .args(["tune", "--params", "p.json", "--write-system", "x.ssd"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot be combined with --params"));
}

/// XML forbids `--` inside a comment: the master's parser lets it pass, lxml (the Python tests,
/// fmpy's SSP reader) refuses the file.
/// (The comments name command-line options without their dashes for that reason.)
#[test]
fn no_system_comment_holds_a_double_hyphen() {
    for entry in std::fs::read_dir(systems()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension() != Some(std::ffi::OsStr::new("ssd")) {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        for comment in text.split("<!--").skip(1) {
            let body = &comment[..comment.find("-->").expect("closed comment")];
            assert!(
                !body.contains("--"),
                "{}: `--` in a comment",
                path.display()
            );
        }
    }
}

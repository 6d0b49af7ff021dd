//! Hostile system files: each test reproduces an attack and
//! checks the refusal names the file, the line and the problem.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use cosim::SystemDescription;

/// A well-formed system with one component `c` whose source is `source`; `annotations` goes
/// inside `<ssd:Annotations>` of the system (line 4 opens it).
fn system(source: &str, annotations: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="s">
  <ssd:System name="s">
    <ssd:Annotations>{annotations}</ssd:Annotations>
    <ssd:Elements>
      <ssd:Component name="c" type="application/x-fmu-sharedlibrary" source="{source}"/>
    </ssd:Elements>
  </ssd:System>
</ssd:SystemStructureDescription>
"#
    )
}

fn parse(text: &str) -> Result<SystemDescription, String> {
    SystemDescription::parse(text, "hostile.ssd", PathBuf::from("."), None)
        .map_err(|e| e.to_string())
}

/// An upper bound that only catches a stall: the linear parse takes well under a second, the
/// quadratic one took 41 s for 80,000 comments.
const STALL: Duration = Duration::from_secs(20);

#[test]
fn nesting_150000_deep_is_refused_with_the_line() {
    let depth = 150_000;
    let text = system(
        "c.fmu",
        &format!("{}{}", "<a>".repeat(depth), "</a>".repeat(depth)),
    );
    // The test thread's stack (2 MiB) is smaller than the master's main thread's (8 MiB).
    let error = parse(&text).unwrap_err();
    // The element past the limit is on line 4, where the annotations open.
    assert!(error.starts_with("hostile.ssd:4: "), "{error}");
    assert!(error.contains("nested more than"), "{error}");
}

#[test]
fn nesting_at_the_limit_parses() {
    let depth = 200;
    let text = system(
        "c.fmu",
        &format!("{}{}", "<a>".repeat(depth), "</a>".repeat(depth)),
    );
    parse(&text).unwrap();
}

#[test]
fn eighty_thousand_comments_parse_in_linear_time() {
    let comments = "<!-- c -->\n".repeat(80_000);
    let text = system("c.fmu", &comments);
    let start = Instant::now();
    let d = parse(&text).unwrap();
    let took = start.elapsed();
    eprintln!(
        "80,000 comments ({} bytes): parsed in {:.3} s",
        text.len(),
        took.as_secs_f64()
    );
    assert_eq!(d.components.len(), 1);
    assert!(took < STALL, "{took:?}");
    // Lines still count every comment: an error after them names the right line.
    let bad = text.replace("<ssd:Elements>", "<ssd:Elements attr>");
    let error = parse(&bad).unwrap_err();
    assert!(error.starts_with("hostile.ssd:80005: "), "{error}");
}

#[test]
fn a_control_character_is_refused_with_its_line() {
    let text = system("c.fmu", "").replace("<ssd:Elements>", "<ssd:Elements>\u{1}");
    let error = parse(&text).unwrap_err();
    assert!(error.starts_with("hostile.ssd:5: "), "{error}");
    assert!(error.contains("U+0001"), "{error}");
    // Written as a character reference in an attribute, too.
    let text = system("c&#x1b;.fmu", "");
    let error = parse(&text).unwrap_err();
    assert!(error.starts_with("hostile.ssd:6: "), "{error}");
    assert!(error.contains("U+001B"), "{error}");
    // Tab, LF and CR are allowed.
    parse(&system("c.fmu", "\t\r\n")).unwrap();
}

/// Writes an `.ssp` holding `ssd` as SystemStructure.ssd and a dummy `resources/c.fmu`.
fn ssp(dir: &Path, ssd: &str) -> PathBuf {
    let path = dir.join("hostile.ssp");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let options = zip::write::SimpleFileOptions::default();
    zip.start_file("SystemStructure.ssd", options).unwrap();
    zip.write_all(ssd.as_bytes()).unwrap();
    zip.start_file("resources/c.fmu", options).unwrap();
    zip.write_all(b"not an fmu").unwrap();
    zip.finish().unwrap();
    path
}

#[test]
fn an_ssp_component_source_outside_the_archive_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let outside = dir.path().join("outside.fmu");
    std::fs::write(&outside, b"an FMU outside the archive").unwrap();
    let absolute = outside.display().to_string();
    let file_uri = format!("file://{absolute}");
    for source in [
        "../../../../../../outside.fmu",
        "resources/../../outside.fmu",
        absolute.as_str(),
        file_uri.as_str(),
    ] {
        let path = ssp(dir.path(), &system(source, ""));
        let error = SystemDescription::open(&path).unwrap_err().to_string();
        let prefix = format!("{}: SystemStructure.ssd:6: ", path.display());
        assert!(error.starts_with(&prefix), "{error}");
        assert!(error.contains("component 'c'"), "{error}");
        assert!(error.contains(&format!("source \"{source}\"")), "{error}");
        assert!(error.contains("outside the archive"), "{error}");
    }
    // A source inside the archive resolves inside it.
    let path = ssp(dir.path(), &system("resources/c.fmu", ""));
    let d = SystemDescription::open(&path).unwrap();
    let fmu = d.fmu_path(&d.components[0], None);
    assert!(
        fmu.starts_with(&d.dir) && fmu.is_file(),
        "{}",
        fmu.display()
    );
}

#[test]
fn an_ssp_source_through_a_symbolic_link_is_refused() {
    // Extraction refuses symbolic links, so the link is made in an extracted directory by
    // hand, as a tool that unpacked the archive itself might leave it.
    let outside = tempfile::tempdir().unwrap();
    std::fs::write(outside.path().join("c.fmu"), b"outside").unwrap();
    let extracted = tempfile::tempdir().unwrap();
    std::os::unix::fs::symlink(outside.path(), extracted.path().join("resources")).unwrap();
    let dir = extracted.path().to_path_buf();
    let error = SystemDescription::parse(
        &system("resources/c.fmu", ""),
        "hostile.ssp: SystemStructure.ssd",
        dir,
        Some(extracted),
    )
    .unwrap_err()
    .to_string();
    assert!(
        error.starts_with("hostile.ssp: SystemStructure.ssd:6: "),
        "{error}"
    );
    assert!(error.contains("symbolic link"), "{error}");
}

#[test]
fn an_ssp_parameter_file_outside_the_archive_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let ssd = system("resources/c.fmu", "").replace(
        "type=\"application/x-fmu-sharedlibrary\" source=\"resources/c.fmu\"/>",
        "type=\"application/x-fmu-sharedlibrary\" source=\"resources/c.fmu\">\n        <ssd:ParameterBindings><ssd:ParameterBinding source=\"../../p.ssv\"/></ssd:ParameterBindings>\n      </ssd:Component>",
    );
    let path = ssp(dir.path(), &ssd);
    let error = SystemDescription::open(&path).unwrap_err().to_string();
    assert!(error.contains("SystemStructure.ssd:7: "), "{error}");
    assert!(error.contains("parameter file '../../p.ssv'"), "{error}");
    assert!(error.contains("outside the archive"), "{error}");
}

#[test]
fn a_plain_ssd_still_reaches_fmus_beside_it() {
    // The shipped systems name their FMUs ../target/fmu/...: on disk that stays allowed.
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let d = SystemDescription::open(&workspace.join("systems/thermoregulator.ssd")).unwrap();
    assert_eq!(d.components.len(), 3);
    assert!(d.components.iter().all(|c| c.source.starts_with("../")));
}

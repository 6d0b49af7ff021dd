//! Test support shared by the import and master tests: builds the tiny C FMU of `tiny.c`
//! with the system C compiler and packs FMU archives, including hostile ones.
#![allow(dead_code)]

#[path = "../../../fmi2/tests/support/headers.rs"]
mod headers;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Compiles `tiny.c` into `out_dir/<name>.so` with extra `-D` defines, against the official
/// FMI 2.0 headers (fmpy's copy: see fmi2/tests/support/headers.rs).
pub fn build_tiny_so(out_dir: &Path, name: &str, defines: &[&str]) -> PathBuf {
    build_so(out_dir, "tiny.c", name, defines)
}

/// Compiles `source` (a file of this folder) into `out_dir/<name>.so` with extra `-D`
/// defines, against the official FMI 2.0 headers.
pub fn build_so(out_dir: &Path, source: &str, name: &str, defines: &[&str]) -> PathBuf {
    let source = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fmi2-import/tests/support")
        .join(source);
    let out = out_dir.join(format!("{name}.so"));
    let compiler = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let include = headers::official_headers().unwrap_or_else(|why| panic!("{why}"));
    let mut command = Command::new(&compiler);
    command
        .args(["-std=c99", "-Wall", "-Werror", "-Wno-unused-variable"])
        .arg(format!("-I{}", include.display()))
        .args(["-shared", "-fPIC", "-O1", "-fvisibility=hidden", "-o"])
        .arg(&out)
        .arg(&source);
    for define in defines {
        command.arg(format!("-D{define}"));
    }
    let status = command
        .status()
        .unwrap_or_else(|e| panic!("cannot run the C compiler {compiler}: {e}"));
    assert!(
        status.success(),
        "{compiler} failed on {}",
        source.display()
    );
    out
}

/// The model description of the tiny FMU.
pub fn tiny_model_description(model_identifier: &str, can_get_and_set_state: bool) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Tiny" guid="{{tiny-guid}}" generationTool="tiny.c" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{model_identifier}" canGetAndSetFMUstate="{can_get_and_set_state}" canHandleVariableCommunicationStepSize="true">
    <SourceFiles><File name="tiny.c"/></SourceFiles>
  </CoSimulation>
  <UnitDefinitions><Unit name="degC"/><Unit name="V"/></UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Temperature"><Real unit="degC"/></SimpleType>
  </TypeDefinitions>
  <VendorAnnotations><Tool name="someone"><anything goes="here"/></Tool></VendorAnnotations>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Temperature"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous" initial="calculated">
      <Real unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="u" valueReference="2" causality="input" variability="continuous">
      <Real start="0" unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="k" valueReference="3" causality="parameter" variability="tunable">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="x0" valueReference="4" causality="parameter" variability="fixed">
      <Real start="0" declaredType="Temperature"/>
    </ScalarVariable>
    <ScalarVariable name="fail_at" valueReference="5" causality="parameter" variability="fixed">
      <Real start="1e300"/>
    </ScalarVariable>
    <ScalarVariable name="max_step" valueReference="6" causality="parameter" variability="fixed">
      <Real start="1e300"/>
    </ScalarVariable>
    <ScalarVariable name="n" valueReference="7" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="flag" valueReference="8" causality="input" variability="discrete">
      <Boolean start="false"/>
      <Annotations><Tool name="x"/></Annotations>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1"/><Unknown index="2"/><Unknown index="8"/></Outputs>
  </ModelStructure>
</fmiModelDescription>
"#
    )
}

/// One zip entry: a file with contents, or a symbolic link to a target.
pub enum Entry<'a> {
    File(&'a str, Vec<u8>),
    Symlink(&'a str, &'a str),
}

/// Writes a zip archive with the given entries.
pub fn write_zip(path: &Path, entries: &[Entry]) {
    let file = std::fs::File::create(path).expect("create zip");
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for entry in entries {
        match entry {
            Entry::File(name, bytes) => {
                zip.start_file(*name, options).expect("zip entry");
                zip.write_all(bytes).expect("zip write");
            }
            Entry::Symlink(name, target) => zip
                .add_symlink(*name, *target, options)
                .expect("zip symlink"),
        }
    }
    zip.finish().expect("zip finish");
}

/// Builds `dir/<file_stem>.fmu`: the tiny FMU under `model_identifier`, compiled with
/// `defines`.
pub fn tiny_fmu(
    dir: &Path,
    file_stem: &str,
    model_identifier: &str,
    defines: &[&str],
    can_get_and_set_state: bool,
) -> PathBuf {
    let description = tiny_model_description(model_identifier, can_get_and_set_state);
    tiny_fmu_with_description(dir, file_stem, model_identifier, defines, &description)
}

/// Like [`tiny_fmu`] with a given model description.
pub fn tiny_fmu_with_description(
    dir: &Path,
    file_stem: &str,
    model_identifier: &str,
    defines: &[&str],
    description: &str,
) -> PathBuf {
    let so = build_tiny_so(dir, model_identifier, defines);
    let binary = std::fs::read(&so).expect("read .so");
    let path = dir.join(format!("{file_stem}.fmu"));
    let binary_name = format!("binaries/linux64/{model_identifier}.so");
    write_zip(
        &path,
        &[
            Entry::File("modelDescription.xml", description.as_bytes().to_vec()),
            Entry::File(&binary_name, binary),
            Entry::File("resources/note.txt", b"resources are here".to_vec()),
        ],
    );
    path
}

/// `dir/Threshold.fmu`: the Model-Exchange-only comparator of `threshold.c` (its indicator
/// is its input minus 0.5; its output `above` switches at events only; x' = above).
pub fn threshold_fmu(dir: &Path) -> PathBuf {
    let so = build_so(dir, "threshold.c", "Threshold", &[]);
    let description = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Threshold" guid="{threshold-guid}" generationTool="threshold.c" numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="Threshold" completedIntegratorStepNotNeeded="true"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="above" valueReference="1" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="2" causality="output" variability="continuous" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="3" causality="local" variability="continuous" initial="calculated">
      <Real derivative="3"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies="1"/><Unknown index="3" dependencies=""/></Outputs>
    <Derivatives><Unknown index="4" dependencies="2"/></Derivatives>
    <InitialUnknowns><Unknown index="2" dependencies="1"/><Unknown index="4" dependencies="1"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#;
    let binary = std::fs::read(&so).expect("read .so");
    let path = dir.join("Threshold.fmu");
    write_zip(
        &path,
        &[
            Entry::File("modelDescription.xml", description.as_bytes().to_vec()),
            Entry::File("binaries/linux64/Threshold.so", binary),
        ],
    );
    path
}

/// `dir/Events.fmu`: the Model-Exchange-only FMU of `events.c` (one state x' = -k x with a
/// settable nominal; indicators t - t_a and |t - c_b| - r_b; a time event at t_event that may
/// reset x; a_time and b_time latch the first event instant each indicator is seen crossed;
/// x_restart is the state of the first derivatives asked for after each event).
pub fn events_fmu(dir: &Path) -> PathBuf {
    let so = build_so(dir, "events.c", "Events", &[]);
    let parameter = |name: &str, vr: u32, start: &str| {
        format!(
            r#"    <ScalarVariable name="{name}" valueReference="{vr}" causality="parameter" variability="fixed">
      <Real start="{start}"/>
    </ScalarVariable>
"#
        )
    };
    let parameters: String = [
        ("k", 2, "0"),
        ("nominal", 3, "1"),
        ("t_a", 4, "1e6"),
        ("c_b", 5, "1e6"),
        ("r_b", 6, "1"),
        ("t_event", 7, "1e300"),
        ("reset", 8, "0"),
        ("x_reset", 9, "0"),
    ]
    .iter()
    .map(|&(name, vr, start)| parameter(name, vr, start))
    .collect();
    let description = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Events" guid="{{events-guid}}" generationTool="events.c" numberOfEventIndicators="2">
  <ModelExchange modelIdentifier="Events" completedIntegratorStepNotNeeded="true"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1" causality="local" variability="continuous" initial="calculated">
      <Real derivative="1"/>
    </ScalarVariable>
{parameters}    <ScalarVariable name="a_time" valueReference="10" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="b_time" valueReference="11" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="x_restart" valueReference="12" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1" dependencies=""/><Unknown index="11" dependencies=""/><Unknown index="12" dependencies=""/><Unknown index="13" dependencies=""/></Outputs>
    <Derivatives><Unknown index="2" dependencies="1"/></Derivatives>
    <InitialUnknowns><Unknown index="2"/><Unknown index="11"/><Unknown index="12"/><Unknown index="13"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#
    );
    let binary = std::fs::read(&so).expect("read .so");
    let path = dir.join("Events.fmu");
    write_zip(
        &path,
        &[
            Entry::File("modelDescription.xml", description.into_bytes()),
            Entry::File("binaries/linux64/Events.so", binary),
        ],
    );
    path
}

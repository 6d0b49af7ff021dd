//! The import layer against a foreign FMU (tests/support/tiny.c, compiled here with the
//! system C compiler) and against hostile or broken archives.

mod support;

use fmi2_import::{Fmu, ImportError, StepOutcome, VariableType};
use support::{tiny_fmu, tiny_model_description, write_zip, Entry};

fn open_error(path: &std::path::Path) -> String {
    match Fmu::open(path) {
        Ok(_) => panic!("{} opened although it should not", path.display()),
        Err(e) => e.to_string(),
    }
}

fn good_entries(model_identifier: &str, dir: &std::path::Path) -> (String, Vec<u8>) {
    let so = support::build_tiny_so(dir, model_identifier, &[]);
    (
        tiny_model_description(model_identifier, true),
        std::fs::read(so).unwrap(),
    )
}

#[test]
fn runs_the_tiny_fmu_and_routes_its_log() {
    let dir = tempfile::tempdir().unwrap();
    let path = tiny_fmu(dir.path(), "Tiny", "Tiny", &[], true);
    let fmu = Fmu::open(&path).unwrap();
    let md = fmu.model_description();
    assert_eq!(md.model_name, "Tiny");
    assert_eq!(md.variables.len(), 9);
    let x = md.variable("x").unwrap();
    assert_eq!(
        (x.value_reference, x.ty, x.unit.as_deref()),
        (0, VariableType::Real, Some("degC"))
    );
    assert_eq!(md.variable("flag").unwrap().ty, VariableType::Boolean);
    assert!(fmu.can_get_and_set_state());
    assert!(
        fmu.resource_uri().starts_with("file:///") && fmu.resource_uri().ends_with("/resources")
    );
    // The resource URI points at the extracted resources directory.
    assert!(fmu.directory().join("resources/note.txt").is_file());

    let mut tiny = fmu.instantiate("integrator", false).unwrap();
    // The C logger formatted the resource URI into the instance's log.
    let log = tiny.last_log();
    assert_eq!(log.len(), 1, "{log:?}");
    assert!(
        log[0].contains("instantiated with resources at file:///"),
        "{log:?}"
    );

    tiny.setup_experiment(None, 0.0, Some(1.0)).unwrap();
    tiny.enter_initialization_mode().unwrap();
    tiny.set_real(&[4], &[2.0]).unwrap(); // x0
    tiny.exit_initialization_mode().unwrap();
    tiny.set_real(&[2], &[3.0]).unwrap(); // u
    assert_eq!(
        tiny.do_step(0.0, 0.5, true).unwrap(),
        StepOutcome::Completed
    );
    let mut values = [0.0; 2];
    tiny.get_real(&[0, 1], &mut values).unwrap();
    assert_eq!(values, [2.0 + 3.0 * 0.5, 3.0]);

    // Roll back through the FMU state.
    let saved = tiny.get_fmu_state().unwrap();
    tiny.do_step(0.5, 0.5, false).unwrap();
    tiny.set_fmu_state(saved).unwrap();
    tiny.get_real(&[0], &mut values[..1]).unwrap();
    assert_eq!(values[0], 3.5);
    tiny.update_fmu_state(saved).unwrap();
    assert_eq!(tiny.serialize_fmu_state(saved).unwrap().len() % 8, 0);
    tiny.free_fmu_state(saved).unwrap();
    assert!(tiny
        .set_fmu_state(saved)
        .unwrap_err()
        .to_string()
        .contains("no such saved state"));

    // Integer and Boolean access.
    let mut n = [0];
    tiny.get_integer(&[7], &mut n).unwrap();
    assert_eq!(n, [1]); // the second step was rolled back
    tiny.set_boolean(&[8], &[1]).unwrap();
    let mut flag = [0];
    tiny.get_boolean(&[8], &mut flag).unwrap();
    assert_eq!(flag, [1]);

    // Mismatched buffers are refused before the call.
    let e = tiny.get_real(&[0, 1], &mut values[..1]).unwrap_err();
    assert!(
        e.to_string().contains("2 value references but 1 values"),
        "{e}"
    );
    tiny.terminate().unwrap();
}

#[test]
fn an_error_status_carries_the_fmus_last_log_messages() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(&tiny_fmu(dir.path(), "Tiny", "Tiny", &[], true)).unwrap();
    let mut tiny = fmu.instantiate("failing", false).unwrap();
    tiny.setup_experiment(None, 0.0, None).unwrap();
    tiny.enter_initialization_mode().unwrap();
    tiny.set_real(&[5, 6], &[0.5, 0.3]).unwrap(); // fail_at, max_step
    tiny.exit_initialization_mode().unwrap();
    assert_eq!(
        tiny.do_step(0.0, 0.4, true).unwrap(),
        StepOutcome::Discarded
    );
    assert_eq!(tiny.last_successful_time().unwrap(), Some(0.0));
    assert_eq!(
        tiny.do_step(0.0, 0.25, true).unwrap(),
        StepOutcome::Completed
    );
    tiny.do_step(0.25, 0.25, true).unwrap();
    let e = tiny.do_step(0.5, 0.25, true).unwrap_err();
    let message = e.to_string();
    assert_eq!(e.function, "fmi2DoStep");
    assert_eq!(e.status, Some(fmi2::fmi2Status::fmi2Error));
    assert!(
        message.starts_with(
            "Tiny.fmu (instance 'failing'): fmi2DoStep returned fmi2Error; its last log messages:"
        ),
        "{message}"
    );
    // vsnprintf in csrc/logger.c expanded %s, %g and %%.
    assert!(
        message.contains(
            "[fmi2Error] error: failing fails on purpose at t=0.5 (fail_at=0.5), 100% sure"
        ),
        "{message}"
    );
    assert!(
        message.contains("step 0.4 longer than max_step 0.3"),
        "{message}"
    );
}

/// FMI 2.0 section 2.1.3 (fmi2Fatal): after fmi2Fatal no function of the FMU may be called.
/// The calls of the stepping path (the typed get and set functions, fmi2DoStep) are not
/// tested for it on the way in; they reach stubs instead, and each answers the refusal. The
/// FMU built with FATAL_AT_FAIL logs every call it gets after its fmi2Fatal and answers
/// fmi2OK, so a call that reached it would show in both.
#[test]
fn after_fmi2_fatal_the_fmu_is_not_called_again() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(&tiny_fmu(
        dir.path(),
        "Tiny",
        "Tiny",
        &["FATAL_AT_FAIL"],
        true,
    ))
    .unwrap();
    let mut tiny = fmu.instantiate("doomed", false).unwrap();
    tiny.setup_experiment(None, 0.0, None).unwrap();
    tiny.enter_initialization_mode().unwrap();
    tiny.set_real(&[5], &[0.5]).unwrap(); // fail_at
    tiny.exit_initialization_mode().unwrap();
    assert_eq!(
        tiny.do_step(0.0, 0.5, true).unwrap(),
        StepOutcome::Completed
    );
    let e = tiny.do_step(0.5, 0.5, true).unwrap_err();
    assert_eq!(e.status, Some(fmi2::fmi2Status::fmi2Fatal));
    assert!(e.to_string().contains("doomed is beyond repair"), "{e}");

    let refused = |e: fmi2_import::FmuError, function: &str| {
        assert_eq!(e.function, function);
        assert_eq!(e.status, None, "{e}");
        assert!(
            e.to_string()
                .contains("the FMU returned fmi2Fatal before; it may not be called again"),
            "{e}"
        );
    };
    let mut real = [0.0];
    let mut int = [0];
    refused(tiny.get_real(&[0], &mut real).unwrap_err(), "fmi2GetReal");
    refused(tiny.set_real(&[2], &[1.0]).unwrap_err(), "fmi2SetReal");
    refused(
        tiny.get_integer(&[7], &mut int).unwrap_err(),
        "fmi2GetInteger",
    );
    refused(tiny.set_integer(&[], &[]).unwrap_err(), "fmi2SetInteger");
    refused(
        tiny.get_boolean(&[8], &mut int).unwrap_err(),
        "fmi2GetBoolean",
    );
    refused(tiny.set_boolean(&[8], &[1]).unwrap_err(), "fmi2SetBoolean");
    refused(tiny.get_string(&[]).unwrap_err(), "fmi2GetString");
    refused(tiny.set_string(&[], &[]).unwrap_err(), "fmi2SetString");
    refused(tiny.do_step(0.5, 0.5, true).unwrap_err(), "fmi2DoStep");
    // Arrays of unequal lengths: still the refusal, as when the flag was tested first.
    refused(
        tiny.get_real(&[0, 1], &mut real).unwrap_err(),
        "fmi2GetReal",
    );
    refused(tiny.set_real(&[0, 1], &[1.0]).unwrap_err(), "fmi2SetReal");
    // The other functions test the flag themselves.
    refused(tiny.terminate().unwrap_err(), "fmi2Terminate");
    refused(tiny.get_fmu_state().unwrap_err(), "fmi2GetFMUstate");
    // And dropping it frees nothing (tests/fatal.rs sees fmi2FreeInstance).
    let log = tiny.last_log();
    assert!(
        !log.iter()
            .any(|line| line.contains("called after fmi2Fatal")),
        "{log:?}"
    );
    assert!(
        log.iter().any(|line| line.contains("beyond repair")),
        "{log:?}"
    );
}

#[test]
fn refuses_a_zip_with_parent_directory_entries() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("Evil.fmu");
    let (xml, so) = good_entries("Tiny", dir.path());
    write_zip(
        &path,
        &[
            Entry::File("modelDescription.xml", xml.into_bytes()),
            Entry::File("binaries/linux64/Tiny.so", so),
            Entry::File("resources/../../escaped.txt", b"gotcha".to_vec()),
        ],
    );
    assert_eq!(
        open_error(&path),
        "Evil.fmu: entry 'resources/../../escaped.txt' has a '..' component that escapes the directory"
    );
    assert!(!dir.path().join("escaped.txt").exists());
}

#[test]
fn accepts_a_dot_directory_entry_and_refuses_duplicates() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("Dot.fmu");
    let (xml, so) = good_entries("Tiny", dir.path());
    let file = std::fs::File::create(&path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default();
    zip.add_directory("./", options).unwrap();
    zip.start_file("modelDescription.xml", options).unwrap();
    std::io::Write::write_all(&mut zip, xml.as_bytes()).unwrap();
    zip.start_file("binaries/linux64/Tiny.so", options).unwrap();
    std::io::Write::write_all(&mut zip, &so).unwrap();
    zip.finish().unwrap();
    assert!(Fmu::open(&path).is_ok());

    write_zip(
        &path,
        &[
            Entry::File("resources/a.txt", b"1".to_vec()),
            Entry::File("resources/./a.txt", b"2".to_vec()),
        ],
    );
    assert_eq!(open_error(&path), "Dot.fmu: holds 'resources/a.txt' twice");
}

#[test]
fn refuses_a_zip_with_an_absolute_path_entry() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("Evil.fmu");
    write_zip(
        &path,
        &[Entry::File(
            "/tmp/fmi2-import-absolute-test.txt",
            b"x".to_vec(),
        )],
    );
    assert_eq!(
        open_error(&path),
        "Evil.fmu: entry '/tmp/fmi2-import-absolute-test.txt' is an absolute path"
    );
}

#[test]
fn refuses_a_zip_with_a_drive_letter_or_backslash() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("Evil.fmu");
    write_zip(&path, &[Entry::File("C:/Windows/x.dll", b"x".to_vec())]);
    assert_eq!(
        open_error(&path),
        "Evil.fmu: entry 'C:/Windows/x.dll' starts with a drive letter"
    );
    write_zip(&path, &[Entry::File("..\\x.dll", b"x".to_vec())]);
    assert_eq!(
        open_error(&path),
        "Evil.fmu: entry '..\\x.dll' contains a backslash (a Windows path separator)"
    );
}

#[test]
fn refuses_a_zip_with_a_symlink_entry() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("Evil.fmu");
    write_zip(&path, &[Entry::Symlink("resources/passwd", "/etc/passwd")]);
    assert_eq!(
        open_error(&path),
        "Evil.fmu: entry 'resources/passwd' is a symbolic link"
    );
}

#[test]
fn refuses_archives_beyond_the_limits() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("Bomb.fmu");
    // 8 MiB of zeros deflate to a few kB: a ratio far above 1000.
    write_zip(
        &path,
        &[Entry::File("resources/zeros.bin", vec![0u8; 8 << 20])],
    );
    let message = open_error(&path);
    assert!(
        message.starts_with("Bomb.fmu: entry 'resources/zeros.bin' expands "),
        "{message}"
    );
    assert!(
        message.ends_with("more than the limit of 1000"),
        "{message}"
    );

    let many: Vec<String> = (0..20).map(|i| format!("resources/{i}.txt")).collect();
    let entries: Vec<Entry> = many.iter().map(|n| Entry::File(n, b"x".to_vec())).collect();
    write_zip(&path, &entries);
    let limits = fmi2_import::Limits {
        max_entries: 10,
        ..Default::default()
    };
    let e = Fmu::open_with_limits(&path, limits).unwrap_err();
    assert_eq!(
        e.to_string(),
        "Bomb.fmu: has 20 entries, more than the limit of 10"
    );

    let limits = fmi2_import::Limits {
        max_total_size: 15,
        ..Default::default()
    };
    let e = Fmu::open_with_limits(&path, limits).unwrap_err();
    assert_eq!(
        e.to_string(),
        "Bomb.fmu: holds more than 15 bytes uncompressed"
    );
}

#[test]
fn names_a_missing_binary() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("NoBinary.fmu");
    write_zip(
        &path,
        &[Entry::File(
            "modelDescription.xml",
            tiny_model_description("Tiny", true).into_bytes(),
        )],
    );
    assert_eq!(
        open_error(&path),
        "NoBinary.fmu: binaries/linux64/Tiny.so is missing (this master loads the linux64 binary of a Co-Simulation FMU)"
    );
}

#[test]
fn names_every_missing_symbol() {
    let dir = tempfile::tempdir().unwrap();
    let path = tiny_fmu(
        dir.path(),
        "ThermalPlant",
        "ThermalPlant",
        &["OMIT_DO_STEP", "OMIT_GET_REAL"],
        true,
    );
    let e = Fmu::open(&path).unwrap_err();
    assert!(matches!(e, ImportError::MissingSymbol { .. }));
    assert_eq!(
        e.to_string(),
        "ThermalPlant.fmu: binaries/linux64/ThermalPlant.so lacks fmi2GetReal, fmi2DoStep"
    );
}

#[test]
fn a_model_exchange_only_binary_need_not_export_fmi2_do_step() {
    let dir = tempfile::tempdir().unwrap();
    let description = tiny_model_description("Tiny", false)
        .replace("<CoSimulation ", "<ModelExchange ")
        .replace("</CoSimulation>", "</ModelExchange>");
    let path = support::tiny_fmu_with_description(
        dir.path(),
        "Tiny",
        "Tiny",
        &["OMIT_DO_STEP"],
        &description,
    );
    let fmu = Fmu::open(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(!fmu.has_co_simulation() && fmu.has_model_exchange());
    // A Co-Simulation instance is refused before fmi2Instantiate is called.
    let Err(e) = fmu.instantiate("cs", false) else {
        panic!("a Co-Simulation instance of a Model Exchange FMU");
    };
    let e = e.to_string();
    assert!(
        e.contains("fmi2Instantiate") && e.contains("no <CoSimulation> element"),
        "{e}"
    );
}

#[test]
fn optional_state_functions_are_not_required() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(&tiny_fmu(dir.path(), "Tiny", "Tiny", &[], false)).unwrap();
    // The binary has them but the model description does not declare the capability.
    assert!(!fmu.can_get_and_set_state());
}

fn xml_error(xml: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let (_, so) = good_entries("Tiny", dir.path());
    let path = dir.path().join("Broken.fmu");
    write_zip(
        &path,
        &[
            Entry::File("modelDescription.xml", xml.as_bytes().to_vec()),
            Entry::File("binaries/linux64/Tiny.so", so),
        ],
    );
    open_error(&path)
}

#[test]
fn malformed_xml_is_reported_with_its_line() {
    let good = tiny_model_description("Tiny", true);
    // Break the end tag of the third ScalarVariable's type element (line 17).
    let broken = good.replacen(
        "<Real unit=\"V\"/>\n    </ScalarVariable>",
        "<Real unit=\"V\"/>\n    </ScalarVariabel>",
        1,
    );
    let line = broken
        .lines()
        .position(|l| l.contains("</ScalarVariabel>"))
        .unwrap()
        + 1;
    assert_eq!(line, 17);
    let message = xml_error(&broken);
    assert!(
        message.starts_with("Broken.fmu: modelDescription.xml:17: malformed XML: "),
        "{message}"
    );
    assert!(message.contains("ScalarVariabel"), "{message}");

    let unclosed = good.replace("</fmiModelDescription>\n", "");
    let message = xml_error(&unclosed);
    assert!(
        message.contains("the document ends inside <fmiModelDescription> opened on line 2"),
        "{message}"
    );

    let bad_attribute = good.replacen(
        "name=\"y\" valueReference=\"1\"",
        "name=\"y\" valueReference=1",
        1,
    );
    let message = xml_error(&bad_attribute);
    assert!(
        message.starts_with("Broken.fmu: modelDescription.xml:15: malformed XML attribute"),
        "{message}"
    );
}

#[test]
fn a_byte_order_mark_is_accepted() {
    let xml = format!("\u{feff}{}", tiny_model_description("Tiny", true));
    let md = fmi2_import::ModelDescription::parse(&xml, "Bom.fmu: modelDescription.xml").unwrap();
    assert_eq!(md.variable("u").unwrap().line, 18);
}

#[test]
fn fmi_requirements_are_checked_with_lines() {
    let good = tiny_model_description("Tiny", true);
    assert_eq!(
        xml_error(&good.replace("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"")),
        "Broken.fmu: modelDescription.xml:2: fmiVersion is \"3.0\"; this master imports FMI 2.0 FMUs only"
    );
    assert_eq!(
        xml_error(&good.replace(" guid=\"{tiny-guid}\"", "")),
        "Broken.fmu: modelDescription.xml:2: <fmiModelDescription> lacks the required attribute guid"
    );
    assert_eq!(
        xml_error(&good.replace("modelIdentifier=\"Tiny\"", "modelIdentifier=\"../Tiny\"")),
        "Broken.fmu: modelDescription.xml:3: modelIdentifier \"../Tiny\" is not a C identifier"
    );
    assert_eq!(
        xml_error(&good.replace("name=\"u\" valueReference=\"2\"", "name=\"u\"")),
        "Broken.fmu: modelDescription.xml:18: variable \"u\" lacks the required attribute valueReference"
    );
    assert_eq!(
        xml_error(&good.replace("causality=\"input\" variability=\"continuous\"", "causality=\"inlet\"")),
        "Broken.fmu: modelDescription.xml:18: variable \"u\": causality=\"inlet\" is not an FMI 2.0 causality"
    );
    assert_eq!(
        xml_error(&good.replace("<Real start=\"1\"/>", "<Real start=\"1\"/><Integer/>")),
        "Broken.fmu: modelDescription.xml:21: variable \"k\" has 2 type elements (Real, Integer, Boolean, String or Enumeration); FMI 2.0 requires exactly one"
    );
    assert_eq!(
        xml_error(&good.replace("name=\"y\"", "name=\"x\"")),
        "Broken.fmu: modelDescription.xml:15: variable \"x\" is declared twice (first on line 12)"
    );
    assert_eq!(
        xml_error(&good.replace("<CoSimulation ", "<Simulation ").replace("</CoSimulation>", "</Simulation>")),
        "Broken.fmu: modelDescription.xml:2: has neither <CoSimulation> nor <ModelExchange>: an FMU offers at least one of the two interfaces (FMI 2.0 section 2.2.1)"
    );
    // Model Exchange alone is an FMU (section 2.2.1): read, without Co-Simulation.
    let me_only = good
        .replace("<CoSimulation ", "<ModelExchange ")
        .replace("</CoSimulation>", "</ModelExchange>");
    let md =
        fmi2_import::ModelDescription::parse(&me_only, "MeOnly.fmu: modelDescription.xml").unwrap();
    assert!(md.co_simulation.is_none());
    assert_eq!(md.model_identifier(), "Tiny");
}

/// A bomb whose headers lie about its size: the declared uncompressed size is patched down to
/// 100 bytes (local header and central directory), so the first pass sees nothing wrong. The
/// bytes actually produced are counted against the expansion limit while extracting.
#[test]
fn a_bomb_with_lying_headers_is_stopped_while_extracting() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("Liar.fmu");
    write_zip(
        &path,
        &[Entry::File("resources/zeros.bin", vec![0u8; 8 << 20])],
    );
    let mut bytes = std::fs::read(&path).unwrap();
    let actual = (8u32 << 20).to_le_bytes();
    let fake = 100u32.to_le_bytes();
    let mut patched = 0;
    // The uncompressed size field holds 8 MiB in both headers; rewrite each occurrence.
    for i in 0..bytes.len().saturating_sub(4) {
        if bytes[i..i + 4] == actual {
            bytes[i..i + 4].copy_from_slice(&fake);
            patched += 1;
        }
    }
    assert!(patched >= 2, "found {patched} size fields");
    std::fs::write(&path, &bytes).unwrap();
    let message = open_error(&path);
    // The zip reader itself does not stop at the declared size: the expansion limit on the
    // bytes produced is what refuses it.
    assert!(
        message.starts_with("Liar.fmu: entry 'resources/zeros.bin' expands to more than "),
        "{message}"
    );
    assert!(
        message.ends_with("more than the limit of 1000 times"),
        "{message}"
    );
}

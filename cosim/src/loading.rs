//! Loading a system for a run: the one place where a tool of this project turns a system file,
//! an FMU directory and the `--set` overrides into a checked [`SystemStructure`]. The command
//! line (`thermoreg cosim`) and the studies (`paper`, `coupling`) all load through
//! [`load_system`], so they resolve FMUs and report a missing build the same way.

use std::fmt;
use std::path::{Path, PathBuf};

use crate::error::RunError;
use crate::options::Options;
use crate::system_structure::Override;
use crate::{SystemDescription, SystemError, SystemStructure};

/// The environment variable that names the folder of the built FMUs (where
/// `cargo run --release -p fmu-build` writes them: `<cargo target dir>/fmu`).
pub const FMU_DIR_VAR: &str = "THERMOREG_FMU_DIR";

/// The FMU folder to search first: the one given, else `$THERMOREG_FMU_DIR`, else none (the
/// paths written in the system file are used as they stand).
pub fn fmu_dir_or_env(given: Option<&Path>) -> Option<PathBuf> {
    given
        .map(Path::to_path_buf)
        .or_else(|| std::env::var_os(FMU_DIR_VAR).map(PathBuf::from))
}

/// A system that could not be loaded, with a hint when the reason is likely an FMU that was
/// never built.
#[derive(Debug)]
pub struct LoadError {
    pub error: SystemError,
    /// FMU files the system refers to that do not exist (after the FMU folder is applied).
    pub missing_fmus: Vec<PathBuf>,
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.error)?;
        if !self.missing_fmus.is_empty() {
            write!(
                f,
                "\n(hint: `cargo run --release -p fmu-build` builds this project's FMUs into \
                 <target dir>/fmu; point --fmu-dir or {FMU_DIR_VAR} there if it is not ./target)"
            )?;
        }
        Ok(())
    }
}

impl std::error::Error for LoadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.error)
    }
}

/// Opens the system file (`.ssd` or `.ssp`), finds each FMU in `fmu_dir` first (by its file
/// name) and else at the path the system file gives, applies the overrides and checks the
/// whole, as [`SystemStructure::load`] does.
pub fn load_system(
    system: &Path,
    fmu_dir: Option<&Path>,
    overrides: &[Override],
) -> Result<SystemStructure, LoadError> {
    let description = SystemDescription::open(system).map_err(|error| LoadError {
        error,
        missing_fmus: Vec::new(),
    })?;
    if let Some(dir) = fmu_dir {
        check_fmu_dir(&description, dir).map_err(|message| LoadError {
            error: SystemError::one(&dir.display().to_string(), None, message),
            missing_fmus: Vec::new(),
        })?;
    }
    SystemStructure::load(&description, fmu_dir, overrides).map_err(|error| LoadError {
        error,
        missing_fmus: description
            .components
            .iter()
            .map(|c| description.fmu_path(c, fmu_dir))
            .filter(|p| !p.exists())
            .collect(),
    })
}

/// Opens a single `.fmu` as a system of one component, named after its modelIdentifier (the
/// instance name fmpy gives it too). `settings` are (variable, value) pairs of that
/// component; the DefaultExperiment's start and stop times become the system's.
pub fn load_fmu(path: &Path, settings: &[(String, String)]) -> Result<SystemStructure, LoadError> {
    let label = path.display().to_string();
    let fmu = fmi2_import::Fmu::open(path).map_err(|e| {
        // The importer's message may begin with the path already.
        let message = e.to_string();
        let message = message
            .strip_prefix(&format!("{label}: "))
            .map_or(message.clone(), str::to_string);
        LoadError {
            error: SystemError::one(&label, None, message),
            // The user named this file: no hint about building the project's FMUs.
            missing_fmus: Vec::new(),
        }
    })?;
    let md = fmu.model_description();
    let name = md.model_identifier().to_string();
    let experiment = md.default_experiment.as_ref();
    let description = SystemDescription::single_fmu(
        path,
        &name,
        experiment.and_then(|e| e.start_time),
        experiment.and_then(|e| e.stop_time),
    );
    let overrides: Vec<Override> = settings
        .iter()
        .map(|(variable, value)| Override {
            component: name.clone(),
            variable: variable.clone(),
            value: value.clone(),
        })
        .collect();
    let component = crate::system_structure::Component { name, fmu };
    SystemStructure::check(&description, vec![component], &overrides).map_err(|error| LoadError {
        error,
        missing_fmus: Vec::new(),
    })
}

/// The rules of FMI 2.0 that each component's FMU breaks ([`fmi2_import::Fmu::violations`]:
/// its model description as fmpy validates it, and `fmi2GetVersion`), all at once, each
/// naming the FMU's modelDescription.xml and the line. Strict by default, as the standard
/// says "must"; `lenient` turns them into warnings (logged) and runs anyway.
pub fn check_model_descriptions(
    system: &SystemStructure,
    lenient: bool,
) -> Result<(), SystemError> {
    let mut problems = Vec::new();
    for c in &system.components {
        for v in c.fmu.violations() {
            problems.push(crate::Problem {
                file: format!("{}: modelDescription.xml", c.fmu.label()),
                line: v.line,
                message: format!("component '{}': {}", c.name, v.message),
            });
        }
    }
    if problems.is_empty() {
        return Ok(());
    }
    if lenient {
        for p in &problems {
            log::warn!("{p} (run anyway: --lenient)");
        }
        return Ok(());
    }
    let count = problems.len();
    problems.push(crate::Problem {
        file: "command line".into(),
        line: None,
        message: format!(
            "{count} violation(s) of FMI 2.0 above; --lenient runs the FMU anyway, with warnings"
        ),
    });
    Err(SystemError { problems })
}

/// An FMU folder that was asked for explicitly (`--fmu-dir` or `$THERMOREG_FMU_DIR`) must
/// exist and hold at least one of the system's FMUs: otherwise it is a mistake (a typo, a
/// build that went elsewhere), and falling back silently to the paths of the system file
/// would run other FMUs than the user meant. A folder that holds some of the FMUs is used
/// for those; the others come from the system file's paths (a foreign FMU beside the
/// project's), and `-v` names the file of each component.
/// The start and stop time of a run: the values given, else the system's (or, for a single
/// FMU, its modelDescription's) DefaultExperiment; start 0 when neither says. Remembers
/// which came from the file, so that a message about them names it ([`RunTimes::check`]).
#[derive(Debug, Clone)]
pub struct RunTimes {
    pub start: f64,
    pub stop: f64,
    /// `startTime="…"` / `stopTime="…"` for the values taken from the file.
    from_file: Vec<String>,
    single_fmu: bool,
}

impl RunTimes {
    /// `stop_option` is how the caller's user gives a stop time (`--stop`, `stop`), for the
    /// message when there is none.
    pub fn resolve(
        system: &SystemStructure,
        start: Option<f64>,
        stop: Option<f64>,
        single_fmu: bool,
        stop_option: &str,
    ) -> Result<RunTimes, String> {
        let chosen_start = start.or(system.start_time).unwrap_or(0.0);
        let chosen_stop = stop.or(system.stop_time).ok_or_else(|| {
            let what = if single_fmu { "the FMU" } else { "the system" };
            format!("no {stop_option} given and {what} has no DefaultExperiment stopTime")
        })?;
        let from_file = [
            (
                "startTime",
                start.is_none() && system.start_time.is_some(),
                chosen_start,
            ),
            (
                "stopTime",
                stop.is_none() && system.stop_time.is_some(),
                chosen_stop,
            ),
        ]
        .into_iter()
        .filter(|(_, taken, _)| *taken)
        .map(|(name, _, value)| format!("{name}=\"{}\"", crate::number::number(value)))
        .collect();
        Ok(RunTimes {
            start: chosen_start,
            stop: chosen_stop,
            from_file,
            single_fmu,
        })
    }

    /// [`crate::options::check_times`], with the file and its DefaultExperiment named when a
    /// refused time came from there.
    pub fn check(&self, system: &SystemStructure, options: &Options) -> Result<(), String> {
        match crate::options::check_times(options) {
            Err(RunError::Setup(message)) if !self.from_file.is_empty() => {
                let element = if self.single_fmu {
                    "modelDescription.xml <DefaultExperiment>"
                } else {
                    "<ssd:DefaultExperiment>"
                };
                Err(format!(
                    "{message}\n(from {}: {element} {})",
                    system.file,
                    self.from_file.join(" ")
                ))
            }
            result => result.map_err(|e| e.to_string()),
        }
    }
}

fn check_fmu_dir(description: &SystemDescription, dir: &Path) -> Result<(), String> {
    let origin = format!("(--fmu-dir or ${FMU_DIR_VAR})");
    if !dir.is_dir() {
        return Err(format!(
            "the FMU folder {origin} does not exist or is not a folder"
        ));
    }
    let names: Vec<String> = description
        .components
        .iter()
        .filter_map(|c| {
            let source = c.source.strip_prefix("file://").unwrap_or(&c.source);
            Path::new(source)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
        })
        .collect();
    if !names.is_empty() && !names.iter().any(|n| dir.join(n).is_file()) {
        return Err(format!(
            "the FMU folder {origin} holds none of the system's FMUs ({}); build them with `cargo run --release -p fmu-build` or point it at the folder that has them",
            names.join(", ")
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The project's feedforward system, copied where its relative FMU paths resolve to
    /// nothing: every FMU is missing, and the error says how to build them.
    #[test]
    fn a_missing_build_is_named_with_the_hint() {
        let dir = tempfile::tempdir().unwrap();
        let ssd = dir.path().join("thermoregulator.ssd");
        std::fs::copy(
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../systems/thermoregulator.ssd"
            ),
            &ssd,
        )
        .unwrap();
        let e = load_system(&ssd, None, &[]).unwrap_err();
        assert_eq!(e.missing_fmus.len(), 3, "{e}");
        let text = e.to_string();
        assert!(text.contains("cargo run --release -p fmu-build"), "{text}");
        assert!(text.contains(FMU_DIR_VAR), "{text}");
        // The message names the file each component was looked for at.
        assert!(text.contains("opened as /"), "{text}");
    }

    /// An explicit FMU folder that does not exist, or holds none of the system's
    /// FMUs, is an error naming it; it is not silently replaced by the system file's paths.
    #[test]
    fn an_explicit_fmu_folder_must_exist_and_hold_the_fmus() {
        let dir = tempfile::tempdir().unwrap();
        let ssd = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../systems/thermoregulator.ssd"
        );
        let nowhere = dir.path().join("nowhere");
        let e = load_system(ssd.as_ref(), Some(&nowhere), &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains(&nowhere.display().to_string()), "{e}");
        assert!(e.contains("does not exist"), "{e}");
        let empty = dir.path().join("empty");
        std::fs::create_dir(&empty).unwrap();
        let e = load_system(ssd.as_ref(), Some(&empty), &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains(&empty.display().to_string()), "{e}");
        assert!(e.contains("holds none of the system's FMUs"), "{e}");
        assert!(e.contains("ThermalPlant.fmu"), "{e}");
    }

    #[test]
    fn an_unreadable_system_file_has_no_build_hint() {
        let e = load_system(Path::new("/nonexistent/system.ssd"), None, &[]).unwrap_err();
        assert!(e.missing_fmus.is_empty());
        assert!(!e.to_string().contains("fmu-build"), "{e}");
    }
}

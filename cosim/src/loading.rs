//! Loading a system for a run: the one place where a tool of this project turns a system file,
//! an FMU directory and the `--set` overrides into a checked [`SystemStructure`]. The command
//! line (`thermoreg cosim`) and the studies (`paper`, `coupling`) all load through
//! [`load_system`], so they resolve FMUs and report a missing build the same way.

use std::fmt;
use std::path::{Path, PathBuf};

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
        let empty = dir.path().join("fmu");
        std::fs::create_dir(&empty).unwrap();
        let e = load_system(&ssd, Some(&empty), &[]).unwrap_err();
        assert_eq!(e.missing_fmus.len(), 3, "{e}");
        let text = e.to_string();
        assert!(text.contains("cargo run --release -p fmu-build"), "{text}");
        assert!(text.contains(FMU_DIR_VAR), "{text}");
    }

    #[test]
    fn an_unreadable_system_file_has_no_build_hint() {
        let e = load_system(Path::new("/nonexistent/system.ssd"), None, &[]).unwrap_err();
        assert!(e.missing_fmus.is_empty());
        assert!(!e.to_string().contains("fmu-build"), "{e}");
    }
}

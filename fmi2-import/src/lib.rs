//! Import of FMI 2.0 Co-Simulation and Model Exchange FMUs made by any tool, through their published interface
//! only: the zip archive, `modelDescription.xml` and the C symbols of
//! `binaries/linux64/<modelIdentifier>.so`.
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let fmu = fmi2_import::Fmu::open("target/fmu/ThermalPlant.fmu".as_ref())?;
//! let t = fmu.model_description().variable("T").ok_or("no T")?.value_reference;
//! let mut plant = fmu.instantiate("plant", false)?;
//! plant.setup_experiment(None, 0.0, Some(1.0))?;
//! plant.enter_initialization_mode()?;
//! plant.exit_initialization_mode()?;
//! plant.do_step(0.0, 0.001, true)?;
//! let mut value = [0.0];
//! plant.get_real(&[t], &mut value)?;
//! # Ok(()) }
//! ```
//!
//! Layers: `archive` (safe unzip) and `model_description` (XML) are safe Rust; `ffi` holds
//! every unsafe line (library loading, callbacks, calls). The logger callback of FMI is a C
//! variadic function, which stable Rust cannot define; it lives in `csrc/logger.c`, compiled
//! by the `cc` crate, formats the message and passes it to Rust (see that file).

// The documentation is written for the maintainers too: it links private items, which
// `cargo doc --document-private-items` resolves (a link from public docs to a private
// item is then wanted, not a mistake).
#![allow(rustdoc::private_intra_doc_links)]

pub mod archive;
mod elf;
mod error;
mod ffi;
pub mod model_description;

use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use archive::Limits;
pub use error::{FmuError, FmuFailure, ImportError};
pub use ffi::{preload_global, EventInfo, FmuState, Instance, StepCompleted, StepOutcome};
pub use model_description::{
    Causality, Initial, ModelDescription, ModelExchange, ScalarVariable, Unknown, Value,
    Variability, VariableType,
};

/// How many log messages each instance keeps for error reports.
pub const LOG_LINES_KEPT: usize = 16;

/// An opened FMU: extracted, its model description read and its binary loaded. Instances
/// keep the binary loaded; the extraction directory is removed when the `Fmu` is dropped, so
/// it must outlive its instances (the master keeps both together).
pub struct Fmu {
    label: String,
    root: PathBuf,
    model_description: ModelDescription,
    /// The binary of Co-Simulation's modelIdentifier, else (a Model-Exchange-only FMU) of
    /// Model Exchange's.
    binary: Arc<ffi::Binary>,
    /// The Model Exchange binary when its modelIdentifier differs from Co-Simulation's
    /// (`Err`: why it could not be loaded, reported when Model Exchange is instantiated).
    me_binary: Option<Result<Arc<ffi::Binary>, String>>,
    _extracted: Option<tempfile::TempDir>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("label", &self.label)
            .field("root", &self.root)
            .finish_non_exhaustive()
    }
}

impl Fmu {
    /// Opens an `.fmu` archive with the default [`Limits`].
    pub fn open(path: &Path) -> Result<Fmu, ImportError> {
        Self::open_with_limits(path, Limits::default())
    }

    /// Extracts `path` into a private temporary directory and loads it.
    pub fn open_with_limits(path: &Path, limits: Limits) -> Result<Fmu, ImportError> {
        let label = file_label(path);
        remove_leftovers_once();
        let dir = tempfile::Builder::new()
            .prefix(&format!("{TEMP_PREFIX}{}-", std::process::id()))
            .tempdir()
            .map_err(|source| ImportError::Io {
                path: std::env::temp_dir(),
                source,
            })?;
        archive::extract(path, dir.path(), &label, limits)?;
        let root = dir.path().to_path_buf();
        Self::load(label, root, Some(dir))
    }

    /// Loads an FMU that is already extracted into `dir`.
    pub fn from_directory(dir: &Path) -> Result<Fmu, ImportError> {
        let root = dir.canonicalize().map_err(|source| ImportError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        Self::load(file_label(dir), root, None)
    }

    fn load(
        label: String,
        root: PathBuf,
        extracted: Option<tempfile::TempDir>,
    ) -> Result<Fmu, ImportError> {
        let xml_path = root.join("modelDescription.xml");
        let file = format!("{label}: modelDescription.xml");
        let bytes = std::fs::read(&xml_path).map_err(|e| ImportError::ModelDescription {
            file: file.clone(),
            line: None,
            problem: format!("cannot be read ({e})"),
        })?;
        let xml = String::from_utf8(bytes).map_err(|e| ImportError::ModelDescription {
            file: file.clone(),
            line: None,
            problem: format!("is not UTF-8 (byte {})", e.utf8_error().valid_up_to()),
        })?;
        let model_description = ModelDescription::parse(&xml, &file)?;
        let identifier = model_description.model_identifier();
        let binary_name = format!("binaries/linux64/{identifier}.so");
        let co_simulation = model_description.co_simulation.is_some();
        let binary = ffi::Binary::load(
            &root.join(&binary_name),
            &label,
            &binary_name,
            co_simulation,
        )?;
        let me_binary = model_description
            .model_exchange
            .as_ref()
            .filter(|me| me.model_identifier != identifier)
            .map(|me| {
                let name = format!("binaries/linux64/{}.so", me.model_identifier);
                ffi::Binary::load(&root.join(&name), &label, &name, false)
                    .map(Arc::new)
                    .map_err(|e| e.to_string())
            });
        Ok(Fmu {
            label,
            root,
            model_description,
            binary: Arc::new(binary),
            me_binary,
            _extracted: extracted,
        })
    }

    /// The FMU's file name, used in every message about it.
    pub fn label(&self) -> &str {
        &self.label
    }

    pub fn model_description(&self) -> &ModelDescription {
        &self.model_description
    }

    /// The directory the FMU was extracted to.
    pub fn directory(&self) -> &Path {
        &self.root
    }

    /// The `file://` URI of the FMU's `resources` directory, percent-encoded (RFC 3986), as
    /// `fmi2Instantiate` expects it; the same form fmpy passes.
    pub fn resource_uri(&self) -> String {
        file_uri(&self.root.join("resources"))
    }

    /// Whether the master may roll this FMU back: the model description declares
    /// canGetAndSetFMUstate and the binary exports the three functions.
    pub fn can_get_and_set_state(&self) -> bool {
        self.model_description
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.can_get_and_set_fmu_state)
            && self.binary.has_fmu_state_functions()
    }

    /// What FMI 2.0 forbids in this FMU but a master can run anyway: the model description's
    /// [`ModelDescription::violations`], then an `fmi2GetVersion` other than "2.0" (section
    /// 2.1.4), named with line 0 (it is the binary's, not the file's).
    pub fn violations(&self) -> Vec<model_description::Violation> {
        let mut all = self.model_description.violations.clone();
        match self.binary.version() {
            Some(v) if v == "2.0" => {}
            Some(v) => all.push(model_description::Violation {
                line: None,
                message: format!("fmi2GetVersion() returns \"{v}\", not \"2.0\" (FMI 2.0 section 2.1.4)"),
            }),
            None => all.push(model_description::Violation {
                line: None,
                message: "the binary does not export fmi2GetVersion, or it returns NULL (FMI 2.0 section 2.1.4)".into(),
            }),
        }
        all
    }

    /// Instantiates a Co-Simulation instance named `name` (not visible); an FMU without
    /// `<CoSimulation>` is refused before anything is called.
    pub fn instantiate(&self, name: &str, logging_on: bool) -> Result<Instance, FmuError> {
        if !self.has_co_simulation() {
            return Err(self.refused(
                name,
                "not called: the model description has no <CoSimulation> element (the FMU offers Model Exchange only)".into(),
            ));
        }
        Instance::instantiate(
            Arc::clone(&self.binary),
            &self.label,
            name,
            &self.model_description.guid,
            &self.resource_uri(),
            false,
            logging_on,
            LOG_LINES_KEPT,
            false,
        )
    }

    /// Whether the FMU declares Co-Simulation (`<CoSimulation>`).
    pub fn has_co_simulation(&self) -> bool {
        self.model_description.co_simulation.is_some()
    }

    /// Whether the FMU declares Model Exchange (`<ModelExchange>`).
    pub fn has_model_exchange(&self) -> bool {
        self.model_description.model_exchange.is_some()
    }

    /// Instantiates a Model Exchange instance named `name` (`fmi2Instantiate` with
    /// `fmi2ModelExchange`); the Model Exchange functions are resolved now, and an FMU
    /// without `<ModelExchange>` or without them is refused before anything is called.
    pub fn instantiate_model_exchange(
        &self,
        name: &str,
        logging_on: bool,
    ) -> Result<Instance, FmuError> {
        let refused = |detail: String| self.refused(name, detail);
        if !self.has_model_exchange() {
            return Err(refused(
                "not called: the model description has no <ModelExchange> element (the FMU offers Co-Simulation only)".into(),
            ));
        }
        let binary = match &self.me_binary {
            None => Arc::clone(&self.binary),
            Some(Ok(binary)) => Arc::clone(binary),
            Some(Err(e)) => return Err(refused(format!("not called: {e}"))),
        };
        Instance::instantiate(
            binary,
            &self.label,
            name,
            &self.model_description.guid,
            &self.resource_uri(),
            false,
            logging_on,
            LOG_LINES_KEPT,
            true,
        )
    }

    /// The error of an `fmi2Instantiate` that was not called, for `detail`.
    fn refused(&self, name: &str, detail: String) -> FmuError {
        FmuError::new(FmuFailure {
            fmu: self.label.clone(),
            instance: name.into(),
            function: "fmi2Instantiate",
            status: None,
            raw_status: None,
            detail: Some(detail),
            last_log: Vec::new(),
        })
    }
}

/// Extraction directories are `$TMPDIR/fmi2-import-<pid>-<random>`: the process that made
/// one removes it when its `Fmu` is dropped, and a process that died first (a crash, a
/// SIGKILL, a second Ctrl-C) leaves it behind for the next one to remove.
const TEMP_PREFIX: &str = "fmi2-import-";

/// Removes, once per process, the extraction directories of processes that no longer run
/// (their pid has no `/proc/<pid>`). Directories of live processes, and any other name, are
/// left alone; failures are ignored (another process may be removing the same directory).
fn remove_leftovers_once() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let Ok(entries) = std::fs::read_dir(std::env::temp_dir()) else {
            return;
        };
        for entry in entries.flatten() {
            let name = entry.file_name();
            let Some(pid) = leftover_pid(&name.to_string_lossy()) else {
                continue;
            };
            if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
                log::debug!("removing {} of ended process {pid}", entry.path().display());
                let _ = std::fs::remove_dir_all(entry.path());
            }
        }
    });
}

/// The pid in an extraction directory's name `fmi2-import-<pid>-<random>`.
fn leftover_pid(name: &str) -> Option<u32> {
    let (pid, _random) = name.strip_prefix(TEMP_PREFIX)?.split_once('-')?;
    pid.parse().ok()
}

fn file_label(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// `file:///...` for an absolute path; every byte outside RFC 3986's unreserved set and `/`
/// is percent-encoded.
pub fn file_uri(path: &Path) -> String {
    use std::os::unix::ffi::OsStrExt;
    let mut uri = String::from("file://");
    for &byte in path.as_os_str().as_bytes() {
        if byte.is_ascii_alphanumeric() || matches!(byte, b'/' | b'-' | b'.' | b'_' | b'~') {
            uri.push(byte as char);
        } else {
            uri.push_str(&format!("%{byte:02X}"));
        }
    }
    uri
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leftover_names_carry_the_pid() {
        assert_eq!(leftover_pid("fmi2-import-1234-aBc9"), Some(1234));
        assert_eq!(leftover_pid("fmi2-import-aBc9xy"), None);
        assert_eq!(leftover_pid("other-1234-x"), None);
    }

    #[test]
    fn file_uri_percent_encodes_spaces_and_non_ascii() {
        assert_eq!(
            file_uri(Path::new("/tmp/a b/ü/resources")),
            "file:///tmp/a%20b/%C3%BC/resources"
        );
    }

    #[test]
    fn entry_names_that_escape_are_refused() {
        use archive::checked_entry_path as check;
        assert!(check("../evil.so").unwrap_err().contains("'..'"));
        assert!(check("a/../../evil").unwrap_err().contains("'..'"));
        assert!(check("/etc/passwd").unwrap_err().contains("absolute"));
        assert!(check("C:/x").unwrap_err().contains("drive letter"));
        assert!(check("binaries\\win64\\x.dll")
            .unwrap_err()
            .contains("backslash"));
        assert_eq!(
            check("./binaries/linux64/x.so").unwrap(),
            PathBuf::from("binaries/linux64/x.so")
        );
    }
}

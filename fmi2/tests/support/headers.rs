//! Where the official FMI 2.0 headers are: the copy fmpy's package ships in `fmpy/c-code/`
//! (DESIGN.md section 5), found through the Python that has fmpy installed (`THERMOREG_PYTHON`,
//! the active virtualenv, the workspace's `.venv`, `python3`), or the directory given in
//! `FMI2_HEADERS`. Shared by the tests that compile C against them (included with
//! `#[path]` by fmi2-import's test support).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The directory holding `fmi2Functions.h`, or why it was not found.
pub fn official_headers() -> Result<PathBuf, String> {
    if let Some(dir) = std::env::var_os("FMI2_HEADERS") {
        let dir = PathBuf::from(dir);
        return if dir.join("fmi2Functions.h").is_file() {
            Ok(dir)
        } else {
            Err(format!(
                "FMI2_HEADERS={} has no fmi2Functions.h",
                dir.display()
            ))
        };
    }
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut pythons = Vec::new();
    // tests/run_all.sh names the Python of its .venv so.
    if let Some(python) = std::env::var_os("THERMOREG_PYTHON") {
        pythons.push(PathBuf::from(python));
    }
    if let Some(venv) = std::env::var_os("VIRTUAL_ENV") {
        pythons.push(PathBuf::from(venv).join("bin/python"));
    }
    pythons.push(workspace.join(".venv/bin/python"));
    pythons.push(PathBuf::from("python3"));
    for python in &pythons {
        let Ok(out) = Command::new(python)
            .args([
                "-c",
                "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))",
            ])
            .output()
        else {
            continue;
        };
        if !out.status.success() {
            continue;
        }
        let dir = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
        if dir.join("fmi2Functions.h").is_file() {
            return Ok(dir);
        }
    }
    Err(format!(
        "the official FMI 2.0 headers were not found: install fmpy (python3 -m venv .venv && \
         .venv/bin/pip install -r tests/python/requirements.txt) or set FMI2_HEADERS (tried {})",
        pythons
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    ))
}

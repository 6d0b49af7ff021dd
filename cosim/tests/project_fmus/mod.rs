//! Where the project's FMUs are for the master's tests (`thermoregulator.rs`,
//! `allocations_thermoregulator.rs`): `$THERMOREG_FMU_DIR`, `$CARGO_TARGET_DIR/fmu`, then
//! `target/fmu`, as `cargo run --release -p fmu-build` writes them.

use std::path::{Path, PathBuf};

pub const FMUS: [&str; 3] = [
    "AmbientProfile.fmu",
    "SpikingRegulator.fmu",
    "ThermalPlant.fmu",
];

pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub fn fmu_dir() -> Option<PathBuf> {
    let candidates = [
        std::env::var_os("THERMOREG_FMU_DIR").map(PathBuf::from),
        std::env::var_os("CARGO_TARGET_DIR").map(|d| PathBuf::from(d).join("fmu")),
        Some(workspace().join("target/fmu")),
    ];
    let found = candidates
        .into_iter()
        .flatten()
        .find(|d| FMUS.iter().all(|f| d.join(f).is_file()));
    if found.is_none() {
        // The project's test command (tests/run_all.sh) builds the FMUs first and says where:
        // there a missing FMU is a failure, never a silent pass.
        if let Some(dir) = std::env::var_os("THERMOREG_FMU_DIR") {
            panic!(
                "THERMOREG_FMU_DIR={} lacks the FMUs {FMUS:?}: run `cargo run --release -p fmu-build`",
                PathBuf::from(dir).display()
            );
        }
        eprintln!(
            "skipped: the project's FMUs are not built (run `cargo run --release -p fmu-build`)"
        );
    }
    found
}

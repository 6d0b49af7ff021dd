//! `cargo bench -p cosim`: the paper's ramp experiment through the master, the work of the
//! README's speed comparison: 800 s with feedforward at a 1 ms step through the three FMUs,
//! output every 0.1 s, in times faster than real time (simulated time / wall time of the
//! stepping loop; unzipping and instantiation excluded). Best and median of five runs per
//! algorithm. Needs the FMUs of `cargo run --release -p fmu-build` (found as the tests find
//! them: `$THERMOREG_FMU_DIR`, `$CARGO_TARGET_DIR/fmu`, `target/fmu`).

use std::path::{Path, PathBuf};

use cosim::{Algorithm, CsvObserver, Execution, Options, SystemDescription, SystemStructure};

fn fmu_dir() -> Option<PathBuf> {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    [
        std::env::var_os("THERMOREG_FMU_DIR").map(PathBuf::from),
        std::env::var_os("CARGO_TARGET_DIR").map(|d| PathBuf::from(d).join("fmu")),
        Some(workspace.join("target/fmu")),
    ]
    .into_iter()
    .flatten()
    .find(|d| d.join("SpikingRegulator.fmu").is_file())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(dir) = fmu_dir() else {
        eprintln!(
            "ramp benchmark skipped: build the FMUs first (cargo run --release -p fmu-build)"
        );
        return Ok(());
    };
    let ssd = Path::new(env!("CARGO_MANIFEST_DIR")).join("../systems/thermoregulator.ssd");
    let description = SystemDescription::open(&ssd)?;
    let system = SystemStructure::load(&description, Some(&dir), &[])?;
    for algorithm in [Algorithm::Jacobi, Algorithm::GaussSeidel] {
        let mut factors = Vec::new();
        for _ in 0..5 {
            let options = Options {
                start: 0.0,
                stop: 800.0,
                step: 0.001,
                algorithm,
                output_interval: Some(0.1),
                variables: Vec::new(),
                fmu_logging: false,
            };
            let mut execution = Execution::new(&system, None, options)?;
            let mut sink = CsvObserver::new(std::io::sink());
            let summary = execution.run(&mut sink)?;
            factors.push(summary.real_time_factor());
        }
        factors.sort_by(f64::total_cmp);
        println!(
            "ramp 800 s, 1 ms, {:<12} best {:>6.0}x, median {:>6.0}x faster than real time",
            algorithm.name(),
            factors[4],
            factors[2]
        );
    }
    Ok(())
}

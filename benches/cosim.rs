//! `cargo bench --bench cosim`: the speed target for the master. The paper's ramp
//! experiment with feedforward (`systems/thermoregulator.ssd`: 800 s, T_amb 0 -> 80 degC) at a
//! 1 ms communication step through the three FMUs (AmbientProfile, SpikingRegulator,
//! ThermalPlant), one output row every 0.1 s, run through the `cosim` crate's API as
//! `thermoreg paper` runs it. Prints the factor faster than real time (simulated time over the
//! wall time of `Execution::run`, i.e. stepping, recording and terminating; unzipping, loading
//! and initialization are timed separately and printed too), best and median over the runs.
//!
//! A plain bench binary, not criterion: one sample is a whole 800 s run (a fraction of a
//! second), and the number of interest is the real-time factor of that run, not a
//! per-iteration time. `THERMOREG_BENCH_RUNS` sets the number of runs (default 5).
//!
//! FMUs: `$THERMOREG_FMU_DIR`, else `<target dir>/fmu` (the target dir found from this
//! binary's path, `<target>/release/deps/cosim-*`, or `$CARGO_TARGET_DIR`), else `target/fmu`.
//! Build them first with `cargo run --release -p fmu-build`. The same run through fmpy and Ecos,
//! for the ratios: `tests/python/bench_peers.py`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use cosim::{Algorithm, CsvObserver, Execution, Options, SystemDescription, SystemStructure};

const STOP: f64 = 800.0;
const STEP: f64 = 1e-3;
const OUTPUT_INTERVAL: f64 = 0.1;
/// The speed the issue asks of the master on this run.
const TARGET_FACTOR: f64 = 2000.0;

fn fmu_dir() -> Option<PathBuf> {
    let from_exe = std::env::current_exe()
        .ok()
        .and_then(|exe| exe.ancestors().nth(3).map(|target| target.join("fmu")));
    [
        std::env::var_os("THERMOREG_FMU_DIR").map(PathBuf::from),
        from_exe,
        std::env::var_os("CARGO_TARGET_DIR").map(|d| PathBuf::from(d).join("fmu")),
        Some(Path::new(env!("CARGO_MANIFEST_DIR")).join("target/fmu")),
    ]
    .into_iter()
    .flatten()
    .find(|d| {
        ["AmbientProfile", "SpikingRegulator", "ThermalPlant"]
            .iter()
            .all(|n| d.join(format!("{n}.fmu")).is_file())
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(dir) = fmu_dir() else {
        eprintln!("cosim bench skipped: no FMUs found; build them with `cargo run --release -p fmu-build` (or set THERMOREG_FMU_DIR)");
        return Ok(());
    };
    let runs: usize = std::env::var("THERMOREG_BENCH_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .filter(|&n| n > 0)
        .unwrap_or(5);
    let ssd = Path::new(env!("CARGO_MANIFEST_DIR")).join("systems/thermoregulator.ssd");
    let loading = Instant::now();
    let description = SystemDescription::open(&ssd)?;
    let system = SystemStructure::load(&description, Some(&dir), &[])?;
    let loading = loading.elapsed();
    println!(
        "cosim bench: {} ({} s ramp with feedforward, step {} ms, output every {} s), FMUs from {}; loading {:.1} ms",
        ssd.display(),
        STOP,
        STEP * 1e3,
        OUTPUT_INTERVAL,
        dir.display(),
        loading.as_secs_f64() * 1e3
    );
    for algorithm in [Algorithm::Jacobi, Algorithm::GaussSeidel] {
        let mut factors = Vec::with_capacity(runs);
        let mut init_ms = Vec::with_capacity(runs);
        for _ in 0..runs {
            let options = Options {
                start: 0.0,
                stop: STOP,
                step: STEP,
                algorithm,
                output_interval: Some(OUTPUT_INTERVAL),
                // Every output of every FMU, as `thermoreg cosim` without --vars records.
                variables: Vec::new(),
                fmu_logging: false,
            };
            let init = Instant::now();
            let mut execution = Execution::new(&system, None, options)?;
            init_ms.push(init.elapsed().as_secs_f64() * 1e3);
            // The CSV is formatted in full and thrown away: the cost of writing the rows
            // stays in the measurement, the disk does not.
            let mut sink = CsvObserver::new(std::io::sink());
            let summary = execution.run(&mut sink)?;
            assert_eq!(summary.rows, (STOP / OUTPUT_INTERVAL) as u64 + 1);
            factors.push(summary.real_time_factor());
        }
        factors.sort_by(f64::total_cmp);
        init_ms.sort_by(f64::total_cmp);
        let best = factors[runs - 1];
        let median = factors[runs / 2];
        println!(
            "{:<12} best {:>7.0}x, median {:>7.0}x faster than real time ({} runs; instantiate+initialize {:.1} ms; target {:.0}x: {})",
            algorithm.name(),
            best,
            median,
            runs,
            init_ms[runs / 2],
            TARGET_FACTOR,
            if median >= TARGET_FACTOR { "met" } else { "NOT met" }
        );
    }
    Ok(())
}

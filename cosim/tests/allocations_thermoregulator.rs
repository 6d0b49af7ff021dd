//! The master loop with the project's three FMUs (`systems/thermoregulator-k-paper.ssd`)
//! makes no heap allocation after the first step: 10,000 steps of 1 ms with a row every step,
//! for each algorithm, counted by a global allocator in this test binary.
//!
//! What is seen and what is not: the counter sees every allocation of the master (this
//! process's Rust code: cosim, fmi2-import, the CSV observer). The FMUs are Rust `cdylib`s
//! loaded with `dlopen`; each links its own standard library, whose allocator is libc's
//! `malloc`, not this binary's global allocator, so their allocations are not seen here. The
//! FMU side is covered by each FMU crate's `tests/allocations.rs`, where the FMU is linked as an
//! `rlib` under the same kind of counter (`fmi2_export::testing::check_no_allocation_per_step`).
//!
//! Counted per thread (`counting/`): the master runs the whole loop on the calling thread (it
//! starts no thread), so the calling thread's count is exactly the master's.
//!
//! The FMUs are built by `cargo run --release -p fmu-build`; found as in `tests/thermoregulator.rs`
//! (a missing FMU fails when `THERMOREG_FMU_DIR` is set, else the test says so and passes).

use std::io;

use cosim::{
    Algorithm, CsvObserver, Execution, Observer, Options, SystemDescription, SystemStructure,
    TimeGrid, VariableType,
};

mod counting;
use counting::allocations;

mod project_fmus;
use project_fmus::{fmu_dir, workspace};

/// The allocation count at every row, and the allocations made inside the CSV observer, which
/// writes each row as it comes (to a sink: the text is made, the bytes go nowhere).
struct Counting {
    csv: CsvObserver<io::Sink>,
    /// The thread's allocation count when each row arrived, less the CSV observer's own.
    at_row: Vec<u64>,
    /// Allocations inside `CsvObserver::record`, over all rows.
    csv_rows: u64,
}

impl Counting {
    fn new(rows: usize) -> Self {
        Counting {
            csv: CsvObserver::new(io::sink()),
            // Reserved up front: pushing a row's count allocates nothing.
            at_row: Vec::with_capacity(rows),
            csv_rows: 0,
        }
    }
}

impl Observer for Counting {
    fn layout(&mut self, types: &[VariableType], grid: TimeGrid) {
        self.csv.layout(types, grid)
    }
    fn start(&mut self, columns: &[String]) -> io::Result<()> {
        self.csv.start(columns)
    }
    fn record(&mut self, time: f64, values: &[f64]) -> io::Result<()> {
        let before = allocations();
        assert!(
            self.at_row.len() < self.at_row.capacity(),
            "more rows than expected"
        );
        self.at_row.push(before - self.csv_rows);
        self.csv.record(time, values)?;
        let made = allocations() - before;
        self.csv_rows += made;
        Ok(())
    }
    fn finish(&mut self) -> io::Result<()> {
        self.csv.finish()
    }
}

const STEPS: u32 = 10_000;
const STEP: f64 = 1e-3;

/// Runs the ramp system for `STEPS` steps with a row at every step (for the adaptive
/// algorithm: at every accepted step); returns the observer.
fn run(system: &SystemStructure, algorithm: Algorithm) -> Counting {
    let options = Options {
        start: 0.0,
        stop: f64::from(STEPS) * STEP,
        step: STEP,
        algorithm,
        output_interval: None,
        variables: Vec::new(),
        fmu_logging: false,
    };
    let mut execution = Execution::new(system, None, options).unwrap();
    // The adaptive algorithm may take steps longer than STEP (fewer rows), never more than
    // one row per STEP: room for all, and some.
    let mut observer = Counting::new(STEPS as usize + 16);
    execution.run(&mut observer).unwrap();
    observer
}

#[test]
fn the_master_loop_with_the_three_fmus_allocates_nothing_after_the_first_step() {
    let Some(dir) = fmu_dir() else { return };
    let ssd = workspace().join("systems/thermoregulator-k-paper.ssd");
    let description = SystemDescription::open(&ssd).unwrap();
    let system = SystemStructure::load(&description, Some(&dir), &[]).unwrap();
    for algorithm in [
        Algorithm::Jacobi,
        Algorithm::GaussSeidel,
        Algorithm::Adaptive { tolerance: 1e-3 },
    ] {
        let observer = run(&system, algorithm);
        let rows = &observer.at_row;
        let name = algorithm.name();
        // Row 0 is t0 (before any step), row 1 follows the first step.
        assert!(rows.len() > 100, "{name}: only {} rows", rows.len());
        if matches!(algorithm, Algorithm::Adaptive { .. }) {
            // Its first accepted step also saved the FMU states for the rollback; its rows
            // are accepted steps, never more than STEPS.
            assert!(
                rows.len() <= STEPS as usize + 1,
                "{name}: {} rows",
                rows.len()
            );
        } else {
            assert_eq!(rows.len(), STEPS as usize + 1, "{name}");
        }
        let after_first = rows[rows.len() - 1] - rows[1];
        assert_eq!(
            after_first,
            0,
            "{name}: {after_first} allocations in the master over the {} steps after the first",
            rows.len() - 2
        );
        // The CSV rows, counted apart. The line buffer (256 bytes at first) and the 64 KiB
        // writer are reused; the line doubles when a row is longer than it, which with rows of
        // at most about 360 bytes (22 columns) happens once, not per row.
        assert!(
            observer.csv_rows <= 1,
            "{name}: the CSV observer allocated {} times in {} rows",
            observer.csv_rows,
            rows.len()
        );
        eprintln!(
            "{name}: {} rows; allocations after the first step: master {after_first}; \
             CSV observer, all rows: {}",
            rows.len(),
            observer.csv_rows
        );
    }
}

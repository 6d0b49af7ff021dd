//! The Model Exchange master's solver loop with the project's three FMUs
//! (`systems/thermoregulator-k-paper.ssd`, `--interface me`) makes no heap allocation once
//! warm: over 10 s of the ramp (about 1,900 DOPRI5 steps, each ended by a located spike:
//! a bracket, an event iteration and a restart), with a row every 0.1 s, counted by a global
//! allocator in this test binary between the row at 1 s and the last one. The CSV observer's
//! own allocations (it writes each row as it comes, to a sink) are counted apart.
//!
//! What is seen and what is not: as in `allocations_thermoregulator.rs`, the counter sees
//! the master (cosim, thermoreg-hybrid, fmi2-import: this process's Rust code); the FMUs are
//! `cdylib`s with their own allocator, covered by each FMU crate's `tests/allocations.rs`.
//! Counted per thread (`counting/`): the master runs the whole loop on the calling thread.
//!
//! The FMUs are built by `cargo run --release -p fmu-build`; found as in `tests/thermoregulator.rs`
//! (a missing FMU fails when `THERMOREG_FMU_DIR` is set, else the test says so and passes).

use std::io;

use cosim::{
    model_exchange, Algorithm, CsvObserver, ModelExchangeOptions, Observer, Options,
    SystemDescription, SystemStructure, TimeGrid, VariableType,
};

mod counting;
use counting::allocations;

mod project_fmus;
use project_fmus::{fmu_dir, workspace};

/// The allocation count at every row, less the CSV observer's own.
struct Counting {
    csv: CsvObserver<io::Sink>,
    at_row: Vec<u64>,
    /// Allocations inside `CsvObserver::record`, over all rows.
    csv_rows: u64,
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
        self.csv_rows += allocations() - before;
        Ok(())
    }
    fn finish(&mut self) -> io::Result<()> {
        self.csv.finish()
    }
}

const STOP: f64 = 10.0;
const ROW: f64 = 0.1;

#[test]
fn the_model_exchange_loop_with_the_three_fmus_allocates_nothing_once_warm() {
    let Some(dir) = fmu_dir() else { return };
    let ssd = workspace().join("systems/thermoregulator-k-paper.ssd");
    let description = SystemDescription::open(&ssd).unwrap();
    let system = SystemStructure::load(&description, Some(&dir), &[]).unwrap();
    let options = Options {
        start: 0.0,
        stop: STOP,
        step: ROW,
        algorithm: Algorithm::Jacobi,
        output_interval: None,
        variables: Vec::new(),
        fmu_logging: false,
    };
    let rows = (STOP / ROW).round() as usize + 1;
    let mut observer = Counting {
        csv: CsvObserver::new(io::sink()),
        // Reserved up front: pushing a row's count allocates nothing.
        at_row: Vec::with_capacity(rows),
        csv_rows: 0,
    };
    let summary = model_exchange::simulate(
        &system,
        None,
        options,
        ModelExchangeOptions::default(),
        &mut observer,
    )
    .unwrap();
    let at_row = &observer.at_row;
    assert_eq!(at_row.len(), rows);
    // Model B's neurons spike every few milliseconds: many steps, nearly each ended by an
    // event, so the event location and the event iteration are in the count.
    assert!(summary.steps > 1_000, "{} steps", summary.steps);
    // Row 10 is t = 1 s: the first steps, events and restarts are behind.
    let warm = at_row[rows - 1] - at_row[10];
    assert_eq!(
        warm,
        0,
        "{warm} allocations in the master over the {} s after the first second ({} steps in all)",
        STOP - 1.0,
        summary.steps
    );
    // The line buffer and the writer are reused (allocations_thermoregulator.rs).
    assert!(
        observer.csv_rows <= 1,
        "the CSV observer allocated {} times in {rows} rows",
        observer.csv_rows
    );
    eprintln!(
        "{} steps, {rows} rows; allocations before the row at 1 s: {}, after: {warm}",
        summary.steps, at_row[10]
    );
}

//! The stepping loop allocates nothing per step: a run of 1000 steps makes exactly as many
//! heap allocations (through Rust's allocator) as a run of 10. The tiny C FMU allocates with
//! libc's malloc, which this counter does not see, so only the master is measured.

#[path = "../../fmi2-import/tests/support/mod.rs"]
mod support;

use cosim::{Algorithm, CsvObserver, Execution, Options, SystemDescription, SystemStructure};

mod counting;
use counting::allocations;

const SSD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="loop">
  <ssd:System name="loop">
    <ssd:Elements>
      <ssd:Component name="integrator" source="Tiny.fmu"/>
      <ssd:Component name="gain" source="Tiny.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="integrator" startConnector="x" endElement="gain" endConnector="u"/>
      <ssd:Connection startElement="gain" startConnector="y" endElement="integrator" endConnector="u"/>
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"#;

fn allocations_of_a_run(system: &SystemStructure, steps: u32, algorithm: Algorithm) -> u64 {
    let options = Options {
        start: 0.0,
        stop: f64::from(steps) * 0.125,
        step: 0.125,
        algorithm,
        output_interval: None,
        variables: vec![
            "integrator.x".into(),
            "gain.y".into(),
            "integrator.n".into(),
        ],
        fmu_logging: false,
    };
    let mut execution = Execution::new(system, None, options).unwrap();
    let mut observer = CsvObserver::new(std::io::sink());
    let before = allocations();
    execution.run(&mut observer).unwrap();
    allocations() - before
}

#[test]
fn the_stepping_loop_does_not_allocate_per_step() {
    let dir = tempfile::tempdir().unwrap();
    support::tiny_fmu(dir.path(), "Tiny", "Tiny", &[], true);
    let ssd = dir.path().join("loop.ssd");
    std::fs::write(&ssd, SSD).unwrap();
    let description = SystemDescription::open(&ssd).unwrap();
    let system = SystemStructure::load(&description, None, &[]).unwrap();
    for algorithm in [
        Algorithm::Jacobi,
        Algorithm::GaussSeidel,
        Algorithm::Adaptive { tolerance: 1e-3 },
    ] {
        let short = allocations_of_a_run(&system, 10, algorithm);
        let long = allocations_of_a_run(&system, 1000, algorithm);
        assert_eq!(
            short,
            long,
            "{}: {short} allocations for 10 steps, {long} for 1000",
            algorithm.name()
        );
    }
}

//! The single-file reference loop: the closed loop of `systems/thermoregulator.ssd`
//! run by the master's Jacobi algorithm, written out by hand with no FMI in between. It is the
//! practical limit for the co-simulation hot path: the same physics, nothing else.
//!
//! - Regulator: the exact engine's model B ([`ExactEngine`], feedforward on, gain K) with
//!   `T_core` and `T_amb` held over each 1 ms step, `advance_to(t_n + h)` exactly as the
//!   SpikingRegulator FMU's `fmi2DoStep` calls it.
//! - Plant: eq. 1 in closed form over the step ([`plant::advance_exact_with`] and the one-entry
//!   [`plant::StepFactor`] of its factor, as the ThermalPlant FMU calls them) with `V_out` and
//!   `T_amb` held.
//! - Ambient: the AmbientProfile FMU's ramp, T_amb from 0 to 80 degC over 800 s, evaluated at
//!   the end of each step as its `fmi2DoStep` does.
//! - Coupling: Jacobi (algorithm.rs): at t_n = n h every block takes the outputs all blocks
//!   had at t_n, then all step to t_{n+1}; every coupling lags one step.
//! - Output: T and V_out every 0.05 s into a buffer allocated before the loop.
//!
//! Usage: `cargo bench --bench reference_loop -- [--stop S] [--k K] [--runs N]
//! [--compare MASTER.csv]`. Without `--k`, K is tuned by `ubar` exactly as `thermoreg
//! reproduce` does (outside the timed loop). `--compare` checks T at every output point
//! against the column `plant.T` of a master CSV of the same run (`thermoreg cosim
//! systems/thermoregulator.ssd --step 0.001 --output-interval 0.05 --set regulator.K=K`) bit
//! for bit and exits 1 on the first difference. `--runs 0` skips the timing (used under
//! callgrind by `benches/instructions.sh`).

use std::time::Instant;

use thermoreg::averaged::{self, UbarOptions};
use thermoreg::circuit::plant;
use thermoreg::exact::ExactEngine;
use thermoreg::{PlantParams, RegulatorParams, SpikeModel};

/// Communication step (s; `compare` uses its decimal, 10^-3) and output interval in steps
/// (0.05 s).
const H: f64 = 1e-3;
const EVERY: u64 = 50;
/// The ssd's ramp: AmbientProfile mode 1 with T_start = 0, T_end = 80 degC, t_start = 0,
/// t_end = 800 s; the plant's T_start = 20 degC (DESIGN.md 4, scenario `ramp`).
const RAMP: (f64, f64, f64, f64) = (0.0, 800.0, 0.0, 80.0);
const T_START: f64 = 20.0;

/// T_amb(t) with the AmbientProfile FMU's operations in its order (`Profile::value`, ramp):
/// `v_start + (v_end - v_start) (t - t_start) / (t_end - t_start)`, so the bits agree.
#[inline]
fn ramp(t: f64) -> f64 {
    let (t_start, t_end, v_start, v_end) = RAMP;
    if t <= t_start {
        v_start
    } else if t >= t_end {
        v_end
    } else {
        v_start + (v_end - v_start) * (t - t_start) / (t_end - t_start)
    }
}

/// One output row: the step count n and t = n h, T (degC), V_out (V).
#[derive(Debug, Clone, Copy, Default)]
struct Row {
    step: u64,
    t: f64,
    t_core: f64,
    v_out: f64,
}

/// Runs the closed loop to `stop` and fills `rows` (cleared first; its capacity is enough,
/// so nothing is allocated inside the loop).
fn run(k: f64, stop: f64, rows: &mut Vec<Row>) -> u64 {
    let p = RegulatorParams {
        feedforward: true,
        k,
        ..RegulatorParams::default()
    };
    let plant_params = PlantParams::default();
    let mut plant_factor = plant::StepFactor::default();
    let mut engine = ExactEngine::new(p, SpikeModel::B).expect("default parameters are valid");
    // The outputs at t_0 after initialization: T_start, the ramp at 0, V_out = 0 (V_LP = 0).
    let mut t_core = T_START;
    let mut t_amb = ramp(0.0);
    let mut v_out = engine.outputs().v_out;
    rows.clear();
    rows.push(Row {
        step: 0,
        t: 0.0,
        t_core,
        v_out,
    });
    // Steps as the master counts them (Options::steps): the stop is a whole number of steps.
    let steps = (stop / H).round() as u64;
    let mut spikes = 0;
    for n in 0..steps {
        // t_n = t0 + n h from the counter, and t_n + h passed on, as the master and the FMUs
        // compute them (the FMUs receive t_n and h and form t_n + h themselves).
        let t = n as f64 * H;
        let t_next = t + H;
        // Jacobi: every block sees the outputs at t_n.
        spikes += engine
            .advance_to(t_core, t_amb, t_next)
            .expect("inputs stay in range");
        let factor = plant_factor.get(plant_params.alpha, H);
        let t_core_next = plant::advance_exact_with(&plant_params, t_core, t_amb, v_out, factor);
        t_amb = ramp(t_next);
        t_core = t_core_next;
        v_out = engine.outputs().v_out;
        if (n + 1) % EVERY == 0 || n + 1 == steps {
            debug_assert!(rows.len() < rows.capacity());
            rows.push(Row {
                step: n + 1,
                t: (n + 1) as f64 * H,
                t_core,
                v_out,
            });
        }
    }
    spikes
}

/// Compares T at the output points with the master's CSV (column `plant.T`), bit for bit.
fn compare(rows: &[Row], path: &str) -> Result<usize, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or("empty CSV")?.split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or(format!("{path}: no column `{name}`"))
    };
    let (c_time, c_t) = (col("time")?, col("plant.T")?);
    let mut n = 0;
    for (line, row) in lines.zip(rows) {
        let fields: Vec<&str> = line.split(',').collect();
        let parse = |c: usize| -> Result<f64, String> {
            fields[c]
                .parse::<f64>()
                .map_err(|e| format!("{path}: `{}`: {e}", fields[c]))
        };
        let (t, temp) = (parse(c_time)?, parse(c_t)?);
        // The master writes a row's time as its decimal grid point (`cosim::observer`: 0.35,
        // not 350 * 0.001 = 0.35000000000000003), so the time is compared with the f64
        // nearest to that decimal, n h with h = 10^-3 (n the row's step count); T bit for bit.
        let grid_point: f64 = format!("{}e-3", row.step)
            .parse()
            .map_err(|e| format!("grid point of {}: {e}", row.t))?;
        if t.to_bits() != grid_point.to_bits() || temp.to_bits() != row.t_core.to_bits() {
            return Err(format!(
                "row {n}: master t = {t:?}, T = {temp:?}; reference t = {:?}, T = {:?}",
                row.t, row.t_core
            ));
        }
        n += 1;
    }
    if n != rows.len() {
        return Err(format!("master CSV has {n} rows, reference {}", rows.len()));
    }
    Ok(n)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut stop, mut k, mut runs, mut against) = (800.0, None, 5, None);
    while let Some(a) = args.next() {
        let mut value = || args.next().expect("option needs a value");
        match a.as_str() {
            "--stop" => stop = value().parse().expect("--stop S"),
            "--k" => k = Some(value().parse::<f64>().expect("--k K")),
            "--runs" => runs = value().parse().expect("--runs N"),
            "--compare" => against = Some(value()),
            // cargo bench passes --bench; criterion-style filters are ignored.
            _ => {}
        }
    }
    let k = k.unwrap_or_else(|| {
        let p = RegulatorParams::default();
        let curve =
            averaged::ubar_curve(&p, &UbarOptions::default(), &mut |_, _| {}).expect("ubar curve");
        averaged::tune(&curve, &p, &PlantParams::default(), 10.0)
            .expect("tuning")
            .k_tuned
    });
    let mut rows = Vec::with_capacity((stop / H / EVERY as f64).ceil() as usize + 2);
    let spikes = run(k, stop, &mut rows);
    let last = rows.last().copied().unwrap_or_default();
    println!(
        "reference loop: K = {k:?}, {stop} s, {} rows, {spikes} spikes, T({}) = {:?}, V_out = {:?}",
        rows.len(),
        last.t,
        last.t_core,
        last.v_out
    );
    if let Some(path) = against {
        match compare(&rows, &path) {
            Ok(n) => println!("T at all {n} output points equals {path} bit for bit"),
            Err(e) => {
                eprintln!("differs from the master: {e}");
                std::process::exit(1);
            }
        }
    }
    if runs > 0 {
        let mut times: Vec<f64> = (0..runs)
            .map(|_| {
                let start = Instant::now();
                std::hint::black_box(run(std::hint::black_box(k), stop, &mut rows));
                start.elapsed().as_secs_f64()
            })
            .collect();
        times.sort_by(f64::total_cmp);
        println!(
            "wall time for {stop} s: best {:.1} ms, median {:.1} ms ({runs} runs)",
            times[0] * 1e3,
            times[runs / 2] * 1e3
        );
    }
}

//! `thermoreg._native`: the co-simulation master (crate `cosim`) and the averaged model
//! (crate `thermoreg`, paper section IV) for Python. The Python package (`thermoreg/`) wraps
//! these functions; this module keeps to plain types (str, float, bytes, dict) so that the
//! NumPy arrays are made on the Python side from the raw little-endian f64 buffers, without a
//! second crate whose version must follow NumPy's.

use std::path::{Path, PathBuf};

use pyo3::create_exception;
use pyo3::exceptions::{PyKeyError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use ::cosim::{Algorithm, Observer, Options, Override, SystemDescription, SystemStructure};
use thermoreg::averaged::{self, UbarOptions};
use thermoreg::{PlantParams, RegulatorParams, SpikeModel};

create_exception!(
    _native,
    CosimError,
    PyRuntimeError,
    "The co-simulation master refused the system or the run failed; the message is the master's."
);
create_exception!(
    _native,
    AveragedModelError,
    PyValueError,
    "The averaged model could not be evaluated for this parameter set (invalid part, no set point)."
);

/// Rows in one flat buffer (row-major: time is kept apart), so the Python side gets one
/// contiguous (rows x columns) array.
#[derive(Default)]
struct FlatObserver {
    columns: Vec<String>,
    times: Vec<f64>,
    values: Vec<f64>,
}

impl Observer for FlatObserver {
    fn start(&mut self, columns: &[String]) -> std::io::Result<()> {
        self.columns = columns.to_vec();
        Ok(())
    }
    fn record(&mut self, time: f64, values: &[f64]) -> std::io::Result<()> {
        self.times.push(time);
        self.values.extend_from_slice(values);
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn f64_bytes<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyBytes> {
    let mut bytes = Vec::with_capacity(v.len() * 8);
    for x in v {
        bytes.extend_from_slice(&x.to_le_bytes());
    }
    PyBytes::new(py, &bytes)
}

struct RunResult {
    columns: Vec<String>,
    times: Vec<f64>,
    values: Vec<f64>,
    steps: u64,
    rows: u64,
    wall_time: f64,
    real_time_factor: f64,
}

/// Everything `thermoreg cosim` does for a run, in the same order with the same options, so
/// the same settings give the same numbers (src/cli/cosim.rs).
#[allow(clippy::too_many_arguments)]
fn run_system(
    system: &Path,
    start: Option<f64>,
    stop: Option<f64>,
    step: f64,
    algorithm: Algorithm,
    overrides: &[Override],
    vars: Vec<String>,
    output_interval: Option<f64>,
    fmu_dir: Option<&Path>,
) -> Result<RunResult, String> {
    let description = SystemDescription::open(system).map_err(|e| e.to_string())?;
    let structure =
        SystemStructure::load(&description, fmu_dir, overrides).map_err(|e| e.to_string())?;
    let start = start.or(structure.start_time).unwrap_or(0.0);
    let stop = stop
        .or(structure.stop_time)
        .ok_or("no stop given and the system has no DefaultExperiment stopTime")?;
    let options = Options {
        start,
        stop,
        step,
        algorithm,
        output_interval,
        variables: vars,
        fmu_logging: false,
    };
    let mut observer = FlatObserver::default();
    let summary =
        ::cosim::simulate(&structure, None, options, &mut observer).map_err(|e| e.to_string())?;
    Ok(RunResult {
        columns: observer.columns,
        times: observer.times,
        values: observer.values,
        steps: summary.steps,
        rows: summary.rows,
        wall_time: summary.wall_time.as_secs_f64(),
        real_time_factor: summary.real_time_factor(),
    })
}

/// Runs an SSP system through the master with the GIL released. Returns a dict with
/// `columns` (list of str), `time` and `values` (bytes of little-endian f64, `values` row-major
/// rows x columns) and the run summary.
#[pyfunction(name = "cosim")]
#[pyo3(signature = (system, step, stop=None, start=None, algorithm="jacobi", tolerance=1e-4,
                    set=Vec::new(), vars=Vec::new(), output_interval=None, fmu_dir=None))]
#[allow(clippy::too_many_arguments)]
fn run_cosim<'py>(
    py: Python<'py>,
    system: PathBuf,
    step: f64,
    stop: Option<f64>,
    start: Option<f64>,
    algorithm: &str,
    tolerance: f64,
    set: Vec<String>,
    vars: Vec<String>,
    output_interval: Option<f64>,
    fmu_dir: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let algorithm = match algorithm {
        "jacobi" => Algorithm::Jacobi,
        "gauss-seidel" | "gauss_seidel" => Algorithm::GaussSeidel,
        "adaptive" => Algorithm::Adaptive { tolerance },
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown algorithm '{other}' (jacobi, gauss-seidel or adaptive)"
            )))
        }
    };
    // The same parser as `--set` on the command line, so a malformed entry gets its message.
    let overrides = set
        .iter()
        .map(|s| s.parse::<Override>())
        .collect::<Result<Vec<_>, _>>()
        .map_err(PyValueError::new_err)?;
    let result = py
        .allow_threads(|| {
            run_system(
                &system,
                start,
                stop,
                step,
                algorithm,
                &overrides,
                vars,
                output_interval,
                fmu_dir.as_deref(),
            )
        })
        .map_err(CosimError::new_err)?;
    let out = PyDict::new(py);
    out.set_item("columns", result.columns)?;
    out.set_item("time", f64_bytes(py, &result.times))?;
    out.set_item("values", f64_bytes(py, &result.values))?;
    out.set_item("steps", result.steps)?;
    out.set_item("rows", result.rows)?;
    out.set_item("wall_time", result.wall_time)?;
    out.set_item("real_time_factor", result.real_time_factor)?;
    Ok(out)
}

/// The parameter names accepted by `tune` and `set_point`: the SpikingRegulator FMU's names
/// for the regulator (Table I, the thermistor) and the ThermalPlant's for the plant.
const PARAMETER_NAMES: &[&str] = &[
    "R1", "R2", "R3", "R4", "R5", "R6", "R7", "R8", "R9", "R10", "C1", "C2", "C3", "C4", "C_fb",
    "C_ff", "C_LP", "Vcc", "V_A", "V_B", "V_on", "V_off", "Kp", "V_th", "V_switch", "R25", "B",
    "T_ref", "alpha", "gain",
];

fn set_parameter(
    regulator: &mut RegulatorParams,
    plant: &mut PlantParams,
    name: &str,
    value: f64,
) -> bool {
    let slot: &mut f64 = match name {
        "R1" | "R2" | "R3" | "R4" | "R5" | "R6" | "R7" | "R8" | "R9" | "R10" => {
            let i: usize = name[1..].parse().unwrap_or(0);
            &mut regulator.r[i - 1]
        }
        "C1" | "C2" | "C3" | "C4" => {
            let i: usize = name[1..].parse().unwrap_or(0);
            &mut regulator.c[i - 1]
        }
        "C_fb" => &mut regulator.c_fb,
        "C_ff" => &mut regulator.c_ff,
        "C_LP" => &mut regulator.c_lp,
        "Vcc" => &mut regulator.vcc,
        "V_A" => &mut regulator.v_a,
        "V_B" => &mut regulator.v_b,
        "V_on" => &mut regulator.v_on,
        "V_off" => &mut regulator.v_off,
        "Kp" => &mut regulator.kp,
        "V_th" => &mut regulator.v_th,
        "V_switch" => &mut regulator.v_switch,
        "R25" => &mut regulator.thermistor.r25,
        "B" => &mut regulator.thermistor.b,
        "T_ref" => &mut regulator.thermistor.t_ref_c,
        "alpha" => &mut plant.alpha,
        "gain" => &mut plant.gain,
        _ => return false,
    };
    *slot = value;
    true
}

/// Table I with the given parameters replaced, validated with the core's rules.
fn parameters(params: Option<Vec<(String, f64)>>) -> PyResult<(RegulatorParams, PlantParams)> {
    let mut regulator = RegulatorParams::default();
    let mut plant = PlantParams::default();
    for (name, value) in params.unwrap_or_default() {
        if !set_parameter(&mut regulator, &mut plant, &name, value) {
            return Err(PyKeyError::new_err(format!(
                "unknown parameter '{name}' (known: {})",
                PARAMETER_NAMES.join(", ")
            )));
        }
    }
    regulator
        .validate()
        .map_err(|e| AveragedModelError::new_err(e.to_string()))?;
    plant
        .validate()
        .map_err(|e| AveragedModelError::new_err(e.to_string()))?;
    Ok((regulator, plant))
}

fn spike_model(name: &str) -> PyResult<SpikeModel> {
    match name {
        "A" => Ok(SpikeModel::A),
        "B" => Ok(SpikeModel::B),
        other => Err(PyValueError::new_err(format!(
            "unknown model '{other}' (A or B)"
        ))),
    }
}

/// Measures u~(T) on the levels t_min, t_min + t_step, ..., t_max and derives T_set, c and
/// K = alpha/c (paper section IV; `thermoreg tune` with the same options gives the same
/// numbers). Returns a dict with the curve (`t`, `u_mean`) and the tuning.
#[pyfunction]
#[pyo3(signature = (params=None, t_min=0.0, t_max=80.0, t_step=1.0, dwell=20.0,
                    sample_dt=1e-4, model="B", fit_half_width=10.0))]
#[allow(clippy::too_many_arguments)]
fn tune<'py>(
    py: Python<'py>,
    params: Option<Vec<(String, f64)>>,
    t_min: f64,
    t_max: f64,
    t_step: f64,
    dwell: f64,
    sample_dt: f64,
    model: &str,
    fit_half_width: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let (regulator, plant) = parameters(params)?;
    let opts = UbarOptions {
        t_min,
        t_max,
        t_step,
        dwell,
        sample_dt,
        model: spike_model(model)?,
    };
    let (curve, tuning) = py
        .allow_threads(|| {
            let curve = averaged::ubar_curve(&regulator, &opts, &mut |_, _| {})?;
            let tuning = averaged::tune(&curve, &regulator, &plant, fit_half_width)?;
            Ok::<_, averaged::AveragedError>((curve, tuning))
        })
        .map_err(|e| AveragedModelError::new_err(e.to_string()))?;
    let out = PyDict::new(py);
    out.set_item("t_set", tuning.t_set_c)?;
    out.set_item("slope_u_per_degc", tuning.slope_u_per_degc)?;
    out.set_item("local_slope_u_per_degc", tuning.local_slope_u_per_degc)?;
    out.set_item("c", tuning.c_per_s)?;
    out.set_item("K", tuning.k_tuned)?;
    out.set_item("K_paper", tuning.k_paper)?;
    out.set_item("fit_half_width", tuning.fit_half_width)?;
    out.set_item(
        "gate_crossing",
        averaged::gate_crossing(&regulator, 0.0, 100.0),
    )?;
    out.set_item("alpha", plant.alpha)?;
    out.set_item("t", curve.t)?;
    out.set_item("u_mean", curve.u_mean)?;
    Ok(out)
}

/// The analytic crossing V_G1(T) = V_G2(T) (eqs. gate1, gate2) in [lo, hi], or None.
#[pyfunction]
#[pyo3(signature = (params=None, lo=-50.0, hi=150.0))]
fn gate_crossing(params: Option<Vec<(String, f64)>>, lo: f64, hi: f64) -> PyResult<Option<f64>> {
    let (regulator, _) = parameters(params)?;
    Ok(averaged::gate_crossing(&regulator, lo, hi))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_cosim, m)?)?;
    m.add_function(wrap_pyfunction!(tune, m)?)?;
    m.add_function(wrap_pyfunction!(gate_crossing, m)?)?;
    m.add("CosimError", m.py().get_type::<CosimError>())?;
    m.add(
        "AveragedModelError",
        m.py().get_type::<AveragedModelError>(),
    )?;
    m.add("PARAMETER_NAMES", PARAMETER_NAMES.to_vec())?;
    Ok(())
}

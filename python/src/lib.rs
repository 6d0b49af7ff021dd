//! `thermoreg._native`: the co-simulation master (crate `cosim`) and the averaged model
//! (crate `thermoreg`, paper section IV) for Python. The Python package (`thermoreg/`) wraps
//! these functions; this module keeps to plain types (str, float, bytes, dict) so that the
//! NumPy arrays are made on the Python side from the raw little-endian f64 buffers, without a
//! second crate whose version must follow NumPy's.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use pyo3::create_exception;
use pyo3::exceptions::{PyKeyError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use ::cosim::{
    Algorithm, InputTable, ModelExchangeOptions, Observer, Options, Override, Summary,
    SystemDescription, SystemStructure, TimeGrid, VariableType,
};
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
/// contiguous (rows x columns) array; the String columns' texts apart, row-major too. A
/// single FMU's columns lose their component's prefix, as the CLI's CSV names them.
#[derive(Default)]
struct FlatObserver {
    prefix: String,
    columns: Vec<String>,
    types: Vec<VariableType>,
    times: Vec<f64>,
    values: Vec<f64>,
    strings: Vec<String>,
}

impl Observer for FlatObserver {
    fn layout(&mut self, types: &[VariableType], _grid: TimeGrid) {
        self.types = types.to_vec();
    }
    fn start(&mut self, columns: &[String]) -> std::io::Result<()> {
        self.columns = columns
            .iter()
            .map(|c| c.strip_prefix(&self.prefix).unwrap_or(c).to_string())
            .collect();
        Ok(())
    }
    fn record(&mut self, time: f64, values: &[f64]) -> std::io::Result<()> {
        self.times.push(time);
        self.values.extend_from_slice(values);
        Ok(())
    }
    /// What the master calls: `strings` holds the text of each String column, in column
    /// order (cosim/src/observer.rs); `values` has NaN there.
    fn record_row(&mut self, time: f64, values: &[f64], strings: &[String]) -> std::io::Result<()> {
        self.strings.extend_from_slice(strings);
        self.record(time, values)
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

/// Top-level inputs: a CSV file (read by the master's reader, as `--input`) or a table the
/// Python side took from a DataFrame or a structured array.
enum Input {
    File(PathBuf),
    Table(InputTable),
}

/// What a run is asked to do: the options of `thermoreg cosim`, with `None` where the CLI
/// leaves an option out.
struct Request {
    system: PathBuf,
    start: Option<f64>,
    stop: Option<f64>,
    step: Option<f64>,
    algorithm: Algorithm,
    /// Given by the caller (for the CLI's refusal of a tolerance without the adaptive
    /// algorithm).
    tolerance_given: bool,
    /// `C.V=X` for a system, `V=X` for a single FMU (checked to hold a `=`).
    set: Vec<String>,
    vars: Vec<String>,
    output_interval: Option<f64>,
    fmu_dir: Option<PathBuf>,
    /// The FMU folder was given by the caller, not the package's default.
    fmu_dir_given: bool,
    model_exchange: bool,
    rtol: Option<f64>,
    atol: Option<f64>,
    max_step: Option<f64>,
    input: Option<Input>,
    lenient: bool,
}

struct RunResult {
    columns: Vec<String>,
    types: Vec<VariableType>,
    times: Vec<f64>,
    values: Vec<f64>,
    strings: Vec<String>,
    summary: Summary,
}

fn has_extension(path: &Path, extension: &str) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(extension))
}

/// The CLI's refusals of options that do not go together (cli/src/cosim.rs), worded for the
/// Python keywords: raised as ValueError before anything is loaded.
fn check_request(r: &Request) -> Result<(), String> {
    if r.tolerance_given && !matches!(r.algorithm, Algorithm::Adaptive { .. }) {
        return Err(format!(
            "tolerance is the error tolerance of algorithm='adaptive'; the {} algorithm takes fixed steps and has none",
            r.algorithm.name()
        ));
    }
    for (name, given) in [("rtol", r.rtol), ("atol", r.atol), ("max_step", r.max_step)] {
        if given.is_some() && !r.model_exchange {
            return Err(format!(
                "{name} is an option of the Model Exchange solver; give interface='me' (Co-Simulation FMUs integrate themselves)"
            ));
        }
    }
    if r.step.is_none() && !has_extension(&r.system, "fmu") {
        return Err("step is needed to run a system".into());
    }
    if r.fmu_dir_given && has_extension(&r.system, "fmu") {
        return Err(format!(
            "fmu_dir tells where a system's FMUs are; {} is a single FMU, run as it is",
            r.system.display()
        ));
    }
    Ok(())
}

/// Everything `thermoreg cosim` does for a run (cli/src/cosim.rs, `run`), in the same order
/// with the same options and the master's same calls, so the same settings give the same
/// numbers. The checks of the CLI's own options are worded for the Python keywords.
/// How often the calling thread asks Python for a pending signal while a run goes on.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Stack of the thread a run goes on: the master's own needs are small, but an FMU's code
/// runs on it too, and a host's main thread usually has 8 MiB.
const RUN_STACK: usize = 8 << 20;

/// Runs `request` on a thread of its own, so that Ctrl-C reaches a long run: the calling
/// thread waits with the GIL released and, every [`SIGNAL_POLL`], asks Python to run its
/// signal handlers (`PyErr_CheckSignals`; SIGINT's raises KeyboardInterrupt). On a signal the
/// run is told to stop after its current step (`Execution::stop_on`, as the CLI's SIGINT
/// handler does), so it ends cleanly: rows kept, FMUs terminated and freed. Returns the run's
/// result and the signal's exception, if one came. Python runs handlers on its main thread
/// only, so on another thread (a Dask worker's) this never interrupts, as Python's own
/// blocking calls there do not.
fn run_interruptible(
    py: Python<'_>,
    request: Request,
) -> PyResult<(Result<RunResult, String>, Option<PyErr>)> {
    let stop = Arc::new(AtomicBool::new(false));
    let finished = AtomicBool::new(false);
    let caller = std::thread::current();
    std::thread::scope(|scope| {
        let run_stop = Arc::clone(&stop);
        let run_finished = &finished;
        let run = std::thread::Builder::new()
            .name("thermoreg-cosim".into())
            .stack_size(RUN_STACK)
            .spawn_scoped(scope, move || {
                let result = run_system(request, run_stop);
                run_finished.store(true, Ordering::Release);
                caller.unpark();
                result
            })
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start the run's thread: {e}")))?;
        let mut signal = None;
        // A spurious or early wake-up only costs one more look at `finished`.
        while !finished.load(Ordering::Acquire) {
            py.allow_threads(|| std::thread::park_timeout(SIGNAL_POLL));
            if signal.is_none() && !finished.load(Ordering::Acquire) {
                if let Err(e) = py.check_signals() {
                    stop.store(true, Ordering::Relaxed);
                    signal = Some(e);
                }
            }
        }
        let result = py.allow_threads(|| run.join()).unwrap_or_else(|panic| {
            let text = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(format!(
                "the master panicked (a bug, please report it): {text}"
            ))
        });
        Ok((result, signal))
    })
}

fn run_system(request: Request, stop_flag: Arc<AtomicBool>) -> Result<RunResult, String> {
    let r = request;
    let mut solver = ModelExchangeOptions::default();
    for (given, value) in [
        (r.rtol, &mut solver.rtol),
        (r.atol, &mut solver.atol),
        (r.max_step, &mut solver.max_step),
    ] {
        if let Some(given) = given {
            *value = given;
        }
    }
    let single_fmu = has_extension(&r.system, "fmu");
    let (system, step) = if single_fmu {
        // VARIABLE=VALUE: the whole text before the first `=` is the variable's name (it may
        // hold dots).
        let settings: Vec<(String, String)> = r
            .set
            .iter()
            .filter_map(|s| s.split_once('='))
            .map(|(variable, value)| (variable.to_string(), value.to_string()))
            .collect();
        let system = ::cosim::loading::load_fmu(&r.system, &settings).map_err(|e| e.to_string())?;
        let experiment = system.components[0]
            .fmu
            .model_description()
            .default_experiment
            .as_ref()
            .and_then(|e| e.step_size);
        let step = r.step.or(experiment).ok_or_else(|| {
            format!(
                "no step given and {} has no <DefaultExperiment stepSize> in its modelDescription.xml",
                r.system.display()
            )
        })?;
        (system, step)
    } else {
        // Refused before (check_request) when missing.
        let step = r.step.ok_or("step is needed to run a system")?;
        let overrides = r
            .set
            .iter()
            .map(|s| s.parse::<Override>())
            .collect::<Result<Vec<_>, _>>()?;
        let system = if r.fmu_dir_given {
            ::cosim::loading::load_system(&r.system, r.fmu_dir.as_deref(), &overrides)
                .map_err(|e| e.to_string())?
        } else {
            // The package's own FMU folder by default: each FMU is looked for there first and
            // else at the system file's path, without the check that an explicit folder holds
            // one of them (a system of foreign FMUs runs from its own paths).
            let description = SystemDescription::open(&r.system).map_err(|e| e.to_string())?;
            SystemStructure::load(&description, r.fmu_dir.as_deref(), &overrides)
                .map_err(|e| e.to_string())?
        };
        (system, step)
    };
    ::cosim::loading::check_model_descriptions(&system, r.lenient).map_err(|e| e.to_string())?;
    // A single FMU's variables are named without their component (fmpy's names).
    let prefix = if single_fmu {
        format!("{}.", system.components[0].name)
    } else {
        String::new()
    };
    let times = ::cosim::loading::RunTimes::resolve(&system, r.start, r.stop, single_fmu, "stop")?;
    let (start, stop) = (times.start, times.stop);
    let mut inputs = match r.input {
        None => None,
        Some(Input::File(path)) => Some(InputTable::read(&path)?),
        Some(Input::Table(table)) => Some(table),
    };
    if let Some(table) = inputs.as_mut() {
        for name in &mut table.names {
            name.insert_str(0, &prefix);
        }
    }
    let options = Options {
        start,
        stop,
        step,
        algorithm: r.algorithm,
        output_interval: r.output_interval,
        variables: r
            .vars
            .iter()
            .map(|v| format!("{prefix}{}", v.trim()))
            .collect(),
        fmu_logging: false,
    };
    times.check(&system, &options)?;
    let mut observer = FlatObserver {
        prefix,
        ..FlatObserver::default()
    };
    let summary = if r.model_exchange {
        let mut execution =
            ::cosim::model_exchange::Execution::new(&system, inputs.as_ref(), options, solver)
                .map_err(|e| e.to_string())?;
        execution.stop_on(stop_flag);
        execution.run(&mut observer)
    } else {
        let mut execution = ::cosim::Execution::new(&system, inputs.as_ref(), options)
            .map_err(|e| e.to_string())?;
        execution.stop_on(stop_flag);
        execution.run(&mut observer)
    }
    .map_err(|e| e.to_string())?;
    Ok(RunResult {
        columns: observer.columns,
        types: observer.types,
        times: observer.times,
        values: observer.values,
        strings: observer.strings,
        summary,
    })
}

/// An input table from the columns the Python side took out of a DataFrame or a structured
/// array, checked by the rules the master's CSV reader applies to `--input` (cosim/src/input.rs):
/// at least one row, finite numbers, time non-decreasing. `label` stands for the file name in
/// messages; rows are counted from 0, as the DataFrame's positions.
fn input_table(
    label: String,
    names: Vec<String>,
    times: Vec<f64>,
    columns: Vec<Vec<f64>>,
) -> Result<InputTable, String> {
    if times.is_empty() {
        return Err(format!("{label}: has no data rows"));
    }
    for (i, pair) in times.windows(2).enumerate() {
        if pair[1] < pair[0] {
            return Err(format!(
                "{label}: row {}: time {} goes back (rows must be in non-decreasing time)",
                i + 1,
                pair[1]
            ));
        }
    }
    for (name, column) in
        std::iter::once(("time", &times)).chain(names.iter().map(String::as_str).zip(&columns))
    {
        if column.len() != times.len() {
            return Err(format!(
                "{label}: column '{name}' has {} rows, time has {}",
                column.len(),
                times.len()
            ));
        }
        if let Some(i) = column.iter().position(|x| !x.is_finite()) {
            return Err(format!(
                "{label}: row {i}: column '{name}' is {}, not a finite number",
                column[i]
            ));
        }
    }
    if names.len() != columns.len() {
        return Err(format!(
            "{label}: {} column names for {} columns",
            names.len(),
            columns.len()
        ));
    }
    Ok(InputTable {
        file: label,
        names,
        times,
        columns,
    })
}

/// Runs an SSP system or a single FMU through the master with the GIL released, as
/// `thermoreg cosim` does. Returns a dict with `columns` (list of str), `types` (the FMI type
/// of each column), `time` and `values` (bytes of little-endian f64, `values` row-major rows x
/// columns, NaN in String columns), `strings` (the String columns' texts, row-major) and the
/// run summary.
#[pyfunction(name = "cosim")]
#[pyo3(signature = (system, step=None, stop=None, start=None, algorithm="jacobi", tolerance=None,
                    set=Vec::new(), vars=Vec::new(), output_interval=None, fmu_dir=None,
                    fmu_dir_given=false, interface="cs", rtol=None, atol=None, max_step=None,
                    input_file=None, input_label=None, input_names=None, input_time=None,
                    input_columns=None, lenient=false))]
#[allow(clippy::too_many_arguments)]
fn run_cosim<'py>(
    py: Python<'py>,
    system: PathBuf,
    step: Option<f64>,
    stop: Option<f64>,
    start: Option<f64>,
    algorithm: &str,
    tolerance: Option<f64>,
    set: Vec<String>,
    vars: Vec<String>,
    output_interval: Option<f64>,
    fmu_dir: Option<PathBuf>,
    fmu_dir_given: bool,
    interface: &str,
    rtol: Option<f64>,
    atol: Option<f64>,
    max_step: Option<f64>,
    input_file: Option<PathBuf>,
    input_label: Option<String>,
    input_names: Option<Vec<String>>,
    input_time: Option<Vec<f64>>,
    input_columns: Option<Vec<Vec<f64>>>,
    lenient: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let algorithm = match algorithm {
        "jacobi" => Algorithm::Jacobi,
        "gauss-seidel" | "gauss_seidel" => Algorithm::GaussSeidel,
        "adaptive" => Algorithm::Adaptive {
            tolerance: tolerance.unwrap_or(1e-4),
        },
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown algorithm '{other}' (jacobi, gauss-seidel or adaptive)"
            )))
        }
    };
    let model_exchange = match interface {
        "cs" => false,
        "me" => true,
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown interface '{other}' (cs: Co-Simulation, me: Model Exchange)"
            )))
        }
    };
    // The same parsers as `--set` on the command line, so a malformed entry gets its message
    // before anything is loaded: COMPONENT.VARIABLE=VALUE for a system, VARIABLE=VALUE for a
    // single FMU.
    if has_extension(&system, "fmu") {
        if let Some(bad) = set.iter().find(|s| !s.contains('=')) {
            return Err(PyValueError::new_err(format!(
                "'{bad}' is not COMPONENT.VARIABLE=VALUE (or VARIABLE=VALUE for a single FMU)"
            )));
        }
    } else if let Err(e) = set.iter().try_for_each(|s| s.parse::<Override>().map(drop)) {
        return Err(PyValueError::new_err(e));
    }
    let input = match (input_file, input_names, input_time, input_columns) {
        (Some(path), None, None, None) => Some(Input::File(path)),
        (None, Some(names), Some(times), Some(columns)) => Some(Input::Table(
            input_table(
                input_label.unwrap_or_else(|| "input".into()),
                names,
                times,
                columns,
            )
            .map_err(PyValueError::new_err)?,
        )),
        (None, None, None, None) => None,
        _ => {
            return Err(PyValueError::new_err(
                "give input_file, or input_names, input_time and input_columns together",
            ))
        }
    };
    let request = Request {
        system,
        start,
        stop,
        step,
        algorithm,
        tolerance_given: tolerance.is_some(),
        set,
        vars,
        output_interval,
        fmu_dir,
        fmu_dir_given,
        model_exchange,
        rtol,
        atol,
        max_step,
        input,
        lenient,
    };
    check_request(&request).map_err(PyValueError::new_err)?;
    let (result, signal) = run_interruptible(py, request)?;
    let out = match result {
        Ok(result) => result_dict(py, result)?,
        // A run that failed after a signal reports the signal; its message would be about
        // the interruption's consequences.
        Err(message) => return Err(signal.unwrap_or_else(|| CosimError::new_err(message))),
    };
    match signal {
        None => Ok(out),
        Some(signal) => {
            // The rows so far ride on the exception (`KeyboardInterrupt.partial`); the
            // Python side turns them into `.result`.
            signal.value(py).setattr("partial", out)?;
            Err(signal)
        }
    }
}

/// What `run_cosim` returns: the plain-typed result the Python side's `Result` reads.
fn result_dict(py: Python<'_>, result: RunResult) -> PyResult<Bound<'_, PyDict>> {
    let summary = &result.summary;
    let out = PyDict::new(py);
    out.set_item("columns", result.columns)?;
    out.set_item(
        "types",
        result.types.iter().map(|t| t.name()).collect::<Vec<_>>(),
    )?;
    out.set_item("time", f64_bytes(py, &result.times))?;
    out.set_item("values", f64_bytes(py, &result.values))?;
    out.set_item("strings", result.strings)?;
    out.set_item("steps", summary.steps)?;
    out.set_item("rejected_steps", summary.rejected_steps)?;
    out.set_item("rows", summary.rows)?;
    out.set_item("wall_time", summary.wall_time.as_secs_f64())?;
    out.set_item("real_time_factor", summary.real_time_factor())?;
    out.set_item(
        "ended",
        summary
            .ended
            .as_ref()
            .map(|e| (e.component.clone(), e.time)),
    )?;
    out.set_item("interrupted_at", summary.interrupted_at)?;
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

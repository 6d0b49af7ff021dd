//! `thermoreg cosim`: runs an SSP system of FMI 2.0 Co-Simulation FMUs through the master of
//! the `cosim` crate and writes a CSV of the chosen variables. A single `.fmu` runs as a
//! system of one component, as fmusim and fmpy run it: its variables are named without a
//! component (`--set h=2`, `--vars h,v`, input and output columns `h`), and its
//! DefaultExperiment gives the times and the step that the options leave out.

use std::io::IsTerminal;
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use cosim::{number, Algorithm, CsvObserver, InputTable, Observer, Options, Override, RunError};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AlgorithmArg {
    /// Fixed step; every FMU takes its inputs from the outputs of the last point.
    Jacobi,
    /// Fixed step; FMUs step one after another in the order of the connection graph.
    GaussSeidel,
    /// Step doubling with rollback (fmi2Get/SetFMUstate); needs every FMU to support it.
    Adaptive,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum InterfaceArg {
    /// FMI Co-Simulation: each FMU integrates itself (fmi2DoStep).
    Cs,
    /// FMI Model Exchange for every FMU that offers it: the master integrates them together
    /// (DOPRI5 with event location, docs/master.md); the others through Co-Simulation.
    Me,
}

#[derive(Debug, Args)]
// FMI start and stop times may be negative: `--start -5` is a value, not an option.
#[command(allow_negative_numbers = true)]
pub struct CosimArgs {
    /// The system: a SystemStructure.ssd file, an .ssp archive, or a single FMU (.fmu).
    pub system: PathBuf,
    /// Stop time in s [default: the system's DefaultExperiment stopTime].
    #[arg(long)]
    pub stop: Option<f64>,
    /// Communication step in s (for --algorithm adaptive: the largest step); needed to run a
    /// system [default for a single FMU: its DefaultExperiment stepSize].
    #[arg(long)]
    pub step: Option<f64>,
    /// Start time in s [default: the system's DefaultExperiment startTime, or 0].
    #[arg(long)]
    pub start: Option<f64>,
    #[arg(long, value_enum, default_value = "jacobi")]
    pub algorithm: AlgorithmArg,
    /// The FMI interface to run the FMUs through.
    #[arg(long, value_enum, default_value = "cs")]
    pub interface: InterfaceArg,
    /// Relative tolerance of the Model Exchange solver [default: 1e-8]; only for --interface me.
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of the Model Exchange solver [default: 1e-10]; only for --interface me.
    #[arg(long)]
    pub atol: Option<f64>,
    /// Largest step of the Model Exchange solver in s [default: 0.1]; only for --interface me.
    #[arg(long)]
    pub max_step: Option<f64>,
    /// Tolerance of the adaptive algorithm's error estimate (mixed absolute/relative)
    /// [default: 1e-4]; only for --algorithm adaptive.
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// Top-level inputs: a CSV in fmpy's format (time, then columns named like the inputs).
    #[arg(long)]
    pub input: Option<PathBuf>,
    /// Output CSV [default: standard output].
    #[arg(long, short)]
    pub output: Option<PathBuf>,
    /// Time between output rows, a whole multiple of the step [default: every step].
    #[arg(long)]
    pub output_interval: Option<f64>,
    /// Variables to record, comma separated, as COMPONENT.VARIABLE (for a single FMU:
    /// VARIABLE) [default: every output].
    #[arg(long, value_delimiter = ',')]
    pub vars: Vec<String>,
    /// Write a second header line with each column's unit (from the model descriptions);
    /// off by default, as readers that expect one header line would read it as a row.
    #[arg(long)]
    pub units: bool,
    /// Run even when the run would write more than 10 million output rows.
    #[arg(long)]
    pub force: bool,
    /// Set a parameter or input before initialization (repeatable; wins over the system file);
    /// for a single FMU: VARIABLE=VALUE.
    #[arg(long = "set", value_name = "COMPONENT.VARIABLE=VALUE", value_parser = parse_set)]
    pub set: Vec<String>,
    /// Look for each FMU here first, by its file name, before the path in the system file
    /// [default: $THERMOREG_FMU_DIR if set].
    #[arg(long)]
    pub fmu_dir: Option<PathBuf>,
    /// Load this shared library globally before the FMUs (repeatable), for FMUs that expect
    /// their host to provide it: pythonfmu FMUs need libpython (e.g. the `LDLIBRARY` in the
    /// `LIBDIR` of `python3 -m sysconfig` of the Python that built them).
    #[arg(long, value_name = "LIB")]
    pub preload: Vec<PathBuf>,
    /// Write the system (an .ssd) as a self-contained .ssp archive (FMUs inside) and exit;
    /// the FMUs and settings are those of the system file (--fmu-dir chooses the FMUs).
    #[arg(long, value_name = "SSP")]
    pub pack: Option<PathBuf>,
    /// Run FMUs whose model description breaks a rule of FMI 2.0 (a combination of
    /// causality, variability and initial it forbids, a ModelStructure that misses outputs,
    /// an fmi2GetVersion other than "2.0"; with --interface me also its Model Exchange rules:
    /// derivatives and their states), with a warning for each instead of an error.
    #[arg(long)]
    pub lenient: bool,
    /// Turn the FMUs' own logging on (fmi2Instantiate loggingOn); see them with -v.
    #[arg(long)]
    pub fmu_logging: bool,
    /// More messages (-v: FMU information messages).
    #[arg(short, long, action = clap::ArgAction::Count)]
    pub verbose: u8,
    /// No progress bar and no summary.
    #[arg(short, long)]
    pub quiet: bool,
}

/// `--set` needs a `=`; what stands before it is checked once the system is known (a single
/// FMU's variables have no component, and their names may hold dots).
fn parse_set(text: &str) -> Result<String, String> {
    if text.contains('=') {
        Ok(text.to_string())
    } else {
        Err(format!(
            "'{text}' is not COMPONENT.VARIABLE=VALUE (or VARIABLE=VALUE for a single FMU)"
        ))
    }
}

/// The `--set` values for a system: COMPONENT.VARIABLE=VALUE.
fn system_overrides(set: &[String]) -> Result<Vec<Override>, String> {
    set.iter().map(|s| s.parse()).collect()
}

/// The `--set` values for a single FMU: VARIABLE=VALUE, the whole text before the first `=`
/// being the variable's name.
fn fmu_settings(set: &[String]) -> Vec<(String, String)> {
    set.iter()
        .filter_map(|s| s.split_once('='))
        .map(|(variable, value)| (variable.to_string(), value.to_string()))
        .collect()
}

/// The CSV of a single FMU names its columns as fmpy does, by the variable alone: the
/// component's prefix is removed on the way to the CSV.
struct Unprefixed<'a> {
    inner: &'a mut dyn Observer,
    prefix: String,
}

impl Observer for Unprefixed<'_> {
    fn start(&mut self, columns: &[String]) -> std::io::Result<()> {
        let names: Vec<String> = columns
            .iter()
            .map(|c| c.strip_prefix(&self.prefix).unwrap_or(c).to_string())
            .collect();
        self.inner.start(&names)
    }
    fn record(&mut self, time: f64, values: &[f64]) -> std::io::Result<()> {
        self.inner.record(time, values)
    }
    fn record_row(&mut self, time: f64, values: &[f64], strings: &[String]) -> std::io::Result<()> {
        self.inner.record_row(time, values, strings)
    }
    fn layout(&mut self, types: &[cosim::VariableType], grid: cosim::TimeGrid) {
        self.inner.layout(types, grid)
    }
    fn progress(&mut self, time: f64) {
        self.inner.progress(time)
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.inner.finish()
    }
}

/// Shows the simulated time on a progress bar (only on a terminal).
struct Progress {
    bar: indicatif::ProgressBar,
    start: f64,
}

impl Observer for Progress {
    fn start(&mut self, _columns: &[String]) -> std::io::Result<()> {
        Ok(())
    }
    fn record(&mut self, _time: f64, _values: &[f64]) -> std::io::Result<()> {
        Ok(())
    }
    fn progress(&mut self, time: f64) {
        self.bar.set_position(((time - self.start) * 1000.0) as u64);
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.bar.finish_and_clear();
        Ok(())
    }
}

/// Above this many output rows a run needs `--force` (`--step 1e-9 --stop 1`
/// would write a billion rows and fill the disk).
pub const MAX_ROWS: f64 = 1e7;

/// Bytes of one CSV value as `{:?}` prints an f64 of full precision, with its comma.
const BYTES_PER_VALUE: f64 = 20.0;

/// The options that `--pack` cannot honour: it writes the system file as it stands.
fn refuse_with_pack(args: &CosimArgs) -> Result<(), String> {
    let given: Vec<&str> = [
        ("--set", !args.set.is_empty()),
        ("--step", args.step.is_some()),
        ("--stop", args.stop.is_some()),
        ("--start", args.start.is_some()),
        ("--output", args.output.is_some()),
        ("--output-interval", args.output_interval.is_some()),
        ("--vars", !args.vars.is_empty()),
        ("--input", args.input.is_some()),
        ("--tolerance", args.tolerance.is_some()),
    ]
    .into_iter()
    .filter_map(|(name, given)| given.then_some(name))
    .collect();
    if !given.is_empty() {
        return Err(format!(
            "--pack writes the system file as it stands (its parameters and DefaultExperiment) and runs nothing, so {} would be lost: give them when running the .ssp (`thermoreg cosim FILE.ssp --step ...`), or write them into the .ssd",
            given.join(", ")
        ));
    }
    for (extension, what) in [("ssp", "already an .ssp archive"), ("fmu", "a single FMU")] {
        if has_extension(&args.system, extension) {
            return Err(format!(
                "{} is {what}; --pack packs a SystemStructure.ssd and the FMUs it names",
                args.system.display()
            ));
        }
    }
    Ok(())
}

fn has_extension(path: &std::path::Path, extension: &str) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(extension))
}

/// SIGINT and SIGTERM set `stop`: the run ends after the current step, writes what it has
/// and reports where it stopped (exit status 130). A second signal ends the process at once
/// (status 130): the handler registered first exits when the flag is already set.
fn stop_on_signals() -> std::io::Result<Arc<AtomicBool>> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [SIGINT, SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(signal, 130, Arc::clone(&stop))?;
        signal_hook::flag::register(signal, Arc::clone(&stop))?;
    }
    Ok(stop)
}

pub fn run(args: CosimArgs) -> super::CliResult {
    cosim::log_to_stderr(args.verbose);
    let fmu_dir = cosim::loading::fmu_dir_or_env(args.fmu_dir.as_deref());
    let fmu_dir = fmu_dir.as_deref();
    if let Some(out) = &args.pack {
        refuse_with_pack(&args)?;
        cosim::pack_ssp(&args.system, fmu_dir, out)?;
        if !args.quiet {
            eprintln!("wrote {}", out.display());
        }
        return Ok(());
    }
    if args.tolerance.is_some() && args.algorithm != AlgorithmArg::Adaptive {
        return Err(format!(
            "--tolerance is the error tolerance of --algorithm adaptive; the {} algorithm takes fixed steps and has none",
            args.algorithm
                .to_possible_value()
                .map_or("fixed-step".into(), |v| v.get_name().to_string())
        )
        .into());
    }
    let model_exchange = args.interface == InterfaceArg::Me;
    let mut solver = cosim::ModelExchangeOptions {
        lenient: args.lenient,
        ..cosim::ModelExchangeOptions::default()
    };
    for (name, given, value) in [
        ("--rtol", args.rtol, &mut solver.rtol),
        ("--atol", args.atol, &mut solver.atol),
        ("--max-step", args.max_step, &mut solver.max_step),
    ] {
        if let Some(given) = given {
            if !model_exchange {
                return Err(format!(
                    "{name} is an option of the Model Exchange solver; give --interface me (Co-Simulation FMUs integrate themselves)"
                )
                .into());
            }
            *value = given;
        }
    }
    let stop_flag = stop_on_signals()?;
    for library in &args.preload {
        cosim::preload_global(library)?;
    }
    let single_fmu = has_extension(&args.system, "fmu");
    let loading = std::time::Instant::now();
    let (system, step) = if single_fmu {
        if args.fmu_dir.is_some() {
            return Err(format!(
                "--fmu-dir tells where a system's FMUs are; {} is a single FMU, run as it is",
                args.system.display()
            )
            .into());
        }
        let system = cosim::loading::load_fmu(&args.system, &fmu_settings(&args.set))?;
        let experiment = system.components[0]
            .fmu
            .model_description()
            .default_experiment
            .as_ref()
            .and_then(|e| e.step_size);
        let step = args.step.or(experiment).ok_or_else(|| {
            format!(
                "no --step given and {} has no <DefaultExperiment stepSize> in its modelDescription.xml",
                args.system.display()
            )
        })?;
        (system, step)
    } else {
        let step = args.step.ok_or("--step is needed to run a system")?;
        let overrides = system_overrides(&args.set)?;
        (
            cosim::loading::load_system(&args.system, fmu_dir, &overrides)?,
            step,
        )
    };
    cosim::loading::check_model_descriptions(&system, args.lenient)?;
    // A single FMU's variables are named without their component (fmpy's names).
    let prefix = if single_fmu {
        format!("{}.", system.components[0].name)
    } else {
        String::new()
    };
    let times =
        cosim::loading::RunTimes::resolve(&system, args.start, args.stop, single_fmu, "--stop")?;
    let (start, stop) = (times.start, times.stop);
    let mut inputs = args.input.as_deref().map(InputTable::read).transpose()?;
    if let Some(table) = inputs.as_mut() {
        for name in &mut table.names {
            name.insert_str(0, &prefix);
        }
    }
    let algorithm = match args.algorithm {
        AlgorithmArg::Jacobi => Algorithm::Jacobi,
        AlgorithmArg::GaussSeidel => Algorithm::GaussSeidel,
        AlgorithmArg::Adaptive => Algorithm::Adaptive {
            tolerance: args.tolerance.unwrap_or(1e-4),
        },
    };
    let options = Options {
        start,
        stop,
        step,
        algorithm,
        output_interval: args.output_interval,
        variables: args
            .vars
            .iter()
            .map(|v| format!("{prefix}{}", v.trim()))
            .collect(),
        fmu_logging: args.fmu_logging,
    };
    times.check(&system, &options)?;
    let rows = options.expected_rows();
    let mut execution = if model_exchange {
        Run::Me(cosim::model_exchange::Execution::new(
            &system,
            inputs.as_ref(),
            options,
            solver,
        )?)
    } else {
        Run::Cs(cosim::Execution::new(&system, inputs.as_ref(), options)?)
    };
    let setup = loading.elapsed();
    if rows > MAX_ROWS && !args.force {
        let bytes = rows * (execution.columns().len() + 1) as f64 * BYTES_PER_VALUE;
        return Err(format!(
            "this run would write {} output rows of {} columns (about {}) to {}: more than the {} a run writes without --force. Write fewer rows with --output-interval (e.g. --output-interval {}), or give --force",
            number(rows.round()),
            execution.columns().len() + 1,
            human_bytes(bytes),
            args.output.as_ref().map_or("standard output".into(), |p| p.display().to_string()),
            number(MAX_ROWS),
            number(suggested_interval(start, stop, step))
        )
        .into());
    }
    execution.stop_on(stop_flag);

    let sink: Box<dyn std::io::Write> = match &args.output {
        Some(path) => Box::new(
            std::fs::File::create(path)
                .map_err(|e| format!("{}: cannot be created ({e})", path.display()))?,
        ),
        None => Box::new(std::io::stdout().lock()),
    };
    let mut csv = CsvObserver::new(sink);
    if args.units {
        let units = execution
            .columns()
            .iter()
            .map(|c| {
                system
                    .find_variable(c)
                    .ok()
                    .and_then(|(_, v)| v.unit.clone())
                    .unwrap_or_default()
            })
            .collect();
        csv = csv.with_units(units);
    }
    let show_bar = !args.quiet && std::io::stderr().is_terminal();
    let mut progress = Progress {
        bar: if show_bar {
            let bar = indicatif::ProgressBar::new(((stop - start) * 1000.0) as u64);
            if let Ok(style) =
                indicatif::ProgressStyle::with_template("{bar:40} {msg} {percent}% ({eta} left)")
            {
                bar.set_style(style);
            }
            bar.set_message(format!("{} to t = {} s", system.name, number(stop)));
            bar
        } else {
            indicatif::ProgressBar::hidden()
        },
        start,
    };
    let mut named = Unprefixed {
        inner: &mut csv,
        prefix: prefix.clone(),
    };
    let mut observers = cosim::observer::Observers(vec![&mut named, &mut progress]);
    let summary = execution.run(&mut observers)?;
    drop(observers);
    drop(named);
    drop(csv);
    let output = args
        .output
        .as_ref()
        .map_or("standard output".to_string(), |p| p.display().to_string());
    if !args.quiet {
        eprintln!(
            "{}: {} steps ({}, order {}), {} rejected, step {}..{} s; {} rows to {output}",
            system.name,
            summary.steps,
            summary.algorithm,
            summary.order.join(" -> "),
            summary.rejected_steps,
            number(summary.smallest_step),
            number(summary.largest_step),
            summary.rows,
        );
        eprintln!(
            "simulated {} s in {:.3} s wall time: {:.0} times faster than real time (stepping loop; loading and initializing the FMUs took {:.3} s)",
            number(summary.simulated_time),
            summary.wall_time.as_secs_f64(),
            summary.real_time_factor(),
            setup.as_secs_f64()
        );
    }
    if let Some(ended) = &summary.ended {
        // Not a failure: FMI 2.0 section 4.2.3 lets an FMU end the simulation this way.
        if !args.quiet {
            eprintln!(
                "note: component '{}' ended the simulation at t = {} s ({}), before the stop time {} s; {} rows in {output}",
                ended.component,
                number(ended.time),
                ended.how.calls(),
                number(stop),
                summary.rows
            );
        }
    }
    if let Some(t) = summary.interrupted_at {
        // The FMUs are terminated; they are freed and their directories removed when the
        // execution and the system are dropped, before the process exits.
        drop(execution);
        drop(system);
        return Err(super::Interrupted(format!(
            "interrupted at t = {} s, {} rows in {output}",
            number(t),
            summary.rows
        ))
        .into());
    }
    Ok(())
}

/// A run through either interface (`--interface`); one per process, so its size is of no
/// matter.
#[allow(clippy::large_enum_variant)]
enum Run<'a> {
    Cs(cosim::Execution<'a>),
    Me(cosim::model_exchange::Execution<'a>),
}

impl Run<'_> {
    fn columns(&self) -> &[String] {
        match self {
            Run::Cs(e) => e.columns(),
            Run::Me(e) => e.columns(),
        }
    }
    fn stop_on(&mut self, stop: Arc<AtomicBool>) {
        match self {
            Run::Cs(e) => e.stop_on(stop),
            Run::Me(e) => e.stop_on(stop),
        }
    }
    fn run(&mut self, observer: &mut dyn Observer) -> Result<cosim::Summary, RunError> {
        match self {
            Run::Cs(e) => e.run(observer),
            Run::Me(e) => e.run(observer),
        }
    }
}

/// An output interval that keeps a run under [`MAX_ROWS`]: a power of ten times the step.
fn suggested_interval(start: f64, stop: f64, step: f64) -> f64 {
    let mut interval = step;
    while (stop - start) / interval > MAX_ROWS / 10.0 && interval < stop - start {
        interval *= 10.0;
    }
    // The decimal the user would write (1e-9 * 10^6 = 0.0010000000000000002 reads as 0.001).
    format!("{interval:.12e}").parse().unwrap_or(interval)
}

fn human_bytes(bytes: f64) -> String {
    const UNITS: [&str; 5] = ["bytes", "kB", "MB", "GB", "TB"];
    let mut value = bytes;
    let mut unit = 0;
    while value >= 1000.0 && unit + 1 < UNITS.len() {
        value /= 1000.0;
        unit += 1;
    }
    format!("{} {}", number((value * 10.0).round() / 10.0), UNITS[unit])
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct Command {
        #[command(flatten)]
        args: CosimArgs,
    }

    #[test]
    fn parses_the_documented_options() {
        let command = Command::try_parse_from([
            "cosim",
            "systems/thermoregulator.ssd",
            "--stop",
            "800",
            "--step",
            "0.001",
            "--algorithm",
            "gauss-seidel",
            "--vars",
            "plant.T,regulator.u",
            "--set",
            "regulator.K=1.2",
            "--set",
            "plant.T_start=25",
            "--output-interval",
            "0.1",
        ])
        .unwrap();
        let a = command.args;
        assert_eq!(a.algorithm, AlgorithmArg::GaussSeidel);
        assert_eq!(
            (a.stop, a.step, a.output_interval),
            (Some(800.0), Some(0.001), Some(0.1))
        );
        assert_eq!(a.vars, ["plant.T", "regulator.u"]);
        let overrides = system_overrides(&a.set).unwrap();
        let first = &overrides[0];
        assert_eq!(
            (
                first.component.as_str(),
                first.variable.as_str(),
                first.value.as_str()
            ),
            ("regulator", "K", "1.2")
        );
        assert_eq!(a.set.len(), 2);
    }

    #[test]
    fn refuses_a_malformed_set() {
        let e = Command::try_parse_from(["cosim", "x.ssd", "--set", "K"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("'K' is not COMPONENT.VARIABLE=VALUE"), "{e}");
        // VARIABLE=VALUE is a single FMU's form; a system needs the component.
        let a = Command::try_parse_from(["cosim", "x.ssd", "--set", "K=1"])
            .unwrap()
            .args;
        let e = system_overrides(&a.set).unwrap_err();
        assert!(e.contains("'K' is not COMPONENT.VARIABLE"), "{e}");
    }

    #[test]
    fn a_single_fmus_set_takes_the_whole_name_before_the_first_equals_sign() {
        let set = ["der(x)=1".to_string(), "a.b=c=d".to_string()];
        assert_eq!(
            fmu_settings(&set),
            [
                ("der(x)".to_string(), "1".to_string()),
                ("a.b".to_string(), "c=d".to_string())
            ]
        );
    }
}

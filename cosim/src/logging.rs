//! A minimal `log` backend writing to standard error, for command line tools that run the
//! master: FMU log messages arrive here with the instance name (target `fmu`).

use log::{Level, LevelFilter, Log, Metadata, Record};

struct StderrLogger {
    level: LevelFilter,
}

impl StderrLogger {
    /// An FMU's error messages come back in the report of the call that failed (its last
    /// log lines), so at the default verbosity they are not printed as they arrive too
    ///; `-v` prints every message as it arrives.
    fn shown_in_the_report(&self, record: &Record) -> bool {
        self.level < LevelFilter::Info && record.target() == "fmu" && record.level() == Level::Error
    }
}

impl Log for StderrLogger {
    fn enabled(&self, metadata: &Metadata) -> bool {
        metadata.level() <= self.level
    }

    fn log(&self, record: &Record) {
        if self.enabled(record.metadata()) && !self.shown_in_the_report(record) {
            let level = match record.level() {
                Level::Error => "error",
                Level::Warn => "warning",
                Level::Info => "info",
                Level::Debug => "debug",
                Level::Trace => "trace",
            };
            eprintln!("{level}: {}", record.args());
        }
    }

    fn flush(&self) {}
}

/// Installs the logger (once; later calls only change nothing). `verbosity` 0 shows
/// warnings and errors, 1 adds information (FMU messages with status fmi2OK), 2 debug.
pub fn log_to_stderr(verbosity: u8) {
    let level = match verbosity {
        0 => LevelFilter::Warn,
        1 => LevelFilter::Info,
        _ => LevelFilter::Debug,
    };
    // One logger per process, alive until exit: leaking it is what `set_logger` asks for.
    if log::set_logger(Box::leak(Box::new(StderrLogger { level }))).is_ok() {
        log::set_max_level(level);
    }
}

//! Observers: told the values of the observed variables at each output point, as libcosim's
//! observers are told at `step_complete`.

use std::fmt::Write as _;
use std::io::{self, Write};
use std::time::{Duration, Instant};

use crate::connections::Probe;
use crate::coupling::Coupling;
use crate::error::RunError;
use crate::slave::Slave;

pub trait Observer {
    /// Called once before the first row with the column names (time excluded).
    fn start(&mut self, columns: &[String]) -> io::Result<()>;
    /// One row: the values of the observed variables at `time`.
    fn record(&mut self, time: f64, values: &[f64]) -> io::Result<()>;
    /// Called now and then with the simulated time, for progress displays.
    fn progress(&mut self, _time: f64) {}
    /// Called at the end of a run, also after a failure, so buffered rows reach the disk.
    fn finish(&mut self) -> io::Result<()>;
}

/// Writes rows as CSV (`time` first). Rows are buffered and flushed at least every 50 ms of
/// wall time and at `finish`, which the master calls on failure too: every row computed
/// before an FMU fails is on disk, without a system call per row.
pub struct CsvObserver<W: Write> {
    out: io::BufWriter<W>,
    line: String,
    last_flush: Instant,
}

const FLUSH_EVERY: Duration = Duration::from_millis(50);

impl<W: Write> CsvObserver<W> {
    pub fn new(out: W) -> Self {
        CsvObserver {
            out: io::BufWriter::with_capacity(1 << 16, out),
            line: String::with_capacity(256),
            last_flush: Instant::now(),
        }
    }
}

/// Quotes a CSV header field when it needs it (RFC 4180).
fn csv_field(name: &str) -> String {
    if name.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", name.replace('"', "\"\""))
    } else {
        name.to_string()
    }
}

impl<W: Write> Observer for CsvObserver<W> {
    fn start(&mut self, columns: &[String]) -> io::Result<()> {
        let mut header = String::from("time");
        for c in columns {
            header.push(',');
            header.push_str(&csv_field(c));
        }
        header.push('\n');
        self.out.write_all(header.as_bytes())?;
        self.out.flush()
    }

    fn record(&mut self, time: f64, values: &[f64]) -> io::Result<()> {
        // `{:?}` prints the shortest text that reads back to the same f64 (exponent for very
        // large or small values), so a CSV round trip loses nothing.
        self.line.clear();
        let _ = write!(self.line, "{time:?}");
        for v in values {
            let _ = write!(self.line, ",{v:?}");
        }
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())?;
        if self.last_flush.elapsed() >= FLUSH_EVERY {
            self.out.flush()?;
            self.last_flush = Instant::now();
        }
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

/// Keeps every row in memory (tests, and callers that post-process).
#[derive(Debug, Default, Clone)]
pub struct MemoryObserver {
    pub columns: Vec<String>,
    pub times: Vec<f64>,
    pub rows: Vec<Vec<f64>>,
}

impl MemoryObserver {
    /// The column of `name` (without time).
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}

impl Observer for MemoryObserver {
    fn start(&mut self, columns: &[String]) -> io::Result<()> {
        self.columns = columns.to_vec();
        Ok(())
    }
    fn record(&mut self, time: f64, values: &[f64]) -> io::Result<()> {
        self.times.push(time);
        self.rows.push(values.to_vec());
        Ok(())
    }
    fn finish(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// Tells several observers.
pub struct Observers<'a>(pub Vec<&'a mut dyn Observer>);

impl Observer for Observers<'_> {
    fn start(&mut self, columns: &[String]) -> io::Result<()> {
        self.0.iter_mut().try_for_each(|o| o.start(columns))
    }
    fn record(&mut self, time: f64, values: &[f64]) -> io::Result<()> {
        self.0.iter_mut().try_for_each(|o| o.record(time, values))
    }
    fn progress(&mut self, time: f64) {
        self.0.iter_mut().for_each(|o| o.progress(time))
    }
    fn finish(&mut self) -> io::Result<()> {
        let mut result = Ok(());
        for o in self.0.iter_mut() {
            if let Err(e) = o.finish() {
                result = Err(e);
            }
        }
        result
    }
}

/// The master's side of observing: reads the observed variables into one row and tells the
/// observer, counting the rows.
pub(crate) struct Recorder<'o> {
    pub(crate) observer: &'o mut dyn Observer,
    probes: &'o [Probe],
    row: &'o mut [f64],
    pub(crate) rows: u64,
}

impl<'o> Recorder<'o> {
    pub(crate) fn new(
        observer: &'o mut dyn Observer,
        probes: &'o [Probe],
        row: &'o mut [f64],
    ) -> Self {
        Recorder {
            observer,
            probes,
            row,
            rows: 0,
        }
    }

    /// Writes the row at `t`: the coupled outputs as the last step left them, the other
    /// observed variables read now.
    pub(crate) fn record<S: Slave>(
        &mut self,
        coupling: &mut Coupling<'_, S>,
        t: f64,
    ) -> Result<(), RunError> {
        for s in 0..coupling.simulators.len() {
            if !coupling.simulators[s].observed.is_empty() {
                coupling.get_observed(s, t)?;
            }
        }
        for (value, p) in self.row.iter_mut().zip(self.probes) {
            let simulator = &coupling.simulators[p.slave];
            let batch = if p.coupled {
                &simulator.outputs
            } else {
                &simulator.observed
            };
            *value = batch.get(p.ty, p.index);
        }
        self.observer
            .record(t, self.row)
            .map_err(|error| RunError::Output {
                time: t,
                error,
                rows: self.rows,
            })?;
        self.rows += 1;
        Ok(())
    }

    /// Tells the observer how far the run is (the algorithms call it now and then).
    pub(crate) fn progress(&mut self, t: f64) {
        self.observer.progress(t);
    }
}

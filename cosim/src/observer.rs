//! Observers: told the values of the observed variables at each output point, as libcosim's
//! observers are told at `step_complete`.

use std::io::{self, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use fmi2_import::VariableType;

use crate::connections::Probe;
use crate::coupling::Coupling;
use crate::error::RunError;
use crate::slave::Slave;

pub trait Observer {
    /// Called once before the first row with the column names (time excluded).
    fn start(&mut self, columns: &[String]) -> io::Result<()>;
    /// One row: the values of the observed variables at `time` (NaN for a String column).
    fn record(&mut self, time: f64, values: &[f64]) -> io::Result<()>;
    /// One row with the values of its String columns too, in column order (`strings` has one
    /// entry per String column): what the master calls. An observer that keeps no Strings
    /// leaves it to [`Observer::record`].
    fn record_row(&mut self, time: f64, values: &[f64], strings: &[String]) -> io::Result<()> {
        let _ = strings;
        self.record(time, values)
    }
    /// Called once before [`Observer::start`]: the type of each column (Real, Integer,
    /// Boolean, Enumeration or String; the values of `record` are f64 whatever the type, the
    /// Strings come in `record_row`) and the grid the row times lie on.
    fn layout(&mut self, _types: &[VariableType], _grid: TimeGrid) {}
    /// Called now and then with the simulated time, for progress displays.
    fn progress(&mut self, _time: f64) {}
    /// Called at the end of a run, also after a failure, so buffered rows reach the disk.
    fn finish(&mut self) -> io::Result<()>;
}

/// Writes rows as CSV (`time` first).
///
/// Rows are buffered, and the buffer is written out (one `write` system call):
/// - when a row is recorded at least [`FLUSH_EVERY`] (50 ms) of wall time after the last
///   write;
/// - when a row is recorded at least [`SLOW_ROW`] (1 ms) after the row before it: the run is
///   slow, a system call per row costs little beside it, and the row is on disk before the
///   next (possibly long, possibly fatal) step begins;
/// - at `finish`, which the master calls on failure and on interruption too.
///
/// So if an FMU crashes the process, the file holds every row recorded up to 50 ms of wall
/// time before the last row, and after a step slower than 1 ms the last row too
/// (docs/master.md, "Output"). The clock is read once per row (`clock_gettime` of the vDSO,
/// no system call); rows are not steps: with an output interval the clock is read once per
/// interval.
pub struct CsvObserver<W: Write> {
    out: io::BufWriter<W>,
    /// The row being written: bytes, so that a digit or a comma is one push (UTF-8: ASCII
    /// and the String columns' text).
    line: Vec<u8>,
    last_flush: Instant,
    last_row: Instant,
    types: Vec<VariableType>,
    time: Option<DecimalGrid>,
    units: Option<Vec<String>>,
}

/// The grid of a run's row times: t0 + n*h.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeGrid {
    pub start: f64,
    pub step: f64,
}

/// A [`TimeGrid`] in exact decimals: t0 = `start` / 10^`decimals`, h = `step` / 10^`decimals`,
/// the shortest decimals of the f64 values (what a user writes: `--step 0.1`).
#[derive(Debug, Clone, Copy)]
struct DecimalGrid {
    grid: TimeGrid,
    start: i128,
    step: i128,
    decimals: u32,
    /// 10^`decimals`.
    scale: u128,
}

/// The shortest decimal of `x` as digits and a power of ten: `x = digits * 10^exponent`.
fn shortest_decimal(x: f64) -> Option<(i128, i32)> {
    let text = format!("{x:e}");
    let (mantissa, exponent) = text.split_once('e')?;
    let exponent: i32 = exponent.parse().ok()?;
    let fraction = mantissa.split_once('.').map_or(0, |(_, f)| f.len()) as i32;
    let digits: i128 = mantissa.replace('.', "").parse().ok()?;
    Some((digits, exponent - fraction))
}

impl DecimalGrid {
    fn new(grid: TimeGrid) -> Option<DecimalGrid> {
        let (start, start_exp) = shortest_decimal(grid.start)?;
        let (step, step_exp) = shortest_decimal(grid.step)?;
        let decimals = (-start_exp.min(step_exp).min(0)) as u32;
        // 30 decimals keep 10^decimals and the products below in an i128 for any run of at
        // most MAX_STEPS steps with 17-digit values.
        if decimals > 30 || grid.step.is_nan() || grid.step <= 0.0 {
            return None;
        }
        let scale = |digits: i128, exp: i32| {
            digits.checked_mul(10i128.checked_pow((exp + decimals as i32) as u32)?)
        };
        Some(DecimalGrid {
            grid,
            start: scale(start, start_exp)?,
            step: scale(step, step_exp)?,
            decimals,
            scale: 10u128.pow(decimals),
        })
    }

    /// Writes `t` as the decimal grid point t0 + n*h it lies on (within a millionth of a
    /// step: the f64 arithmetic of the master is a few ulps off the decimal grid), e.g. `0.7`
    /// for 7 * 0.1 = 0.7000000000000001; the text reads back as the f64 nearest to the grid
    /// point. False if `t` is not on the grid.
    fn write(&self, line: &mut Vec<u8>, t: f64) -> bool {
        let n = ((t - self.grid.start) / self.grid.step).round();
        if n.is_nan() || n.abs() >= 9e15 {
            return false;
        }
        // |n| < 9e15 < 2^63: through i64, without the f64 -> i128 conversion of the
        // compiler's runtime.
        let Some(units) = i128::from(n as i64)
            .checked_mul(self.step)
            .and_then(|u| u.checked_add(self.start))
        else {
            return false;
        };
        let on_grid = self.grid.start + n * self.grid.step;
        if (on_grid - t).abs() > 1e-6 * self.grid.step {
            return false;
        }
        if units < 0 {
            line.push(b'-');
        }
        let magnitude = units.unsigned_abs();
        // At least one decimal ("1.0", as `{:?}` prints a whole f64), no trailing zeros.
        let mut digits = self.decimals.max(1);
        // In u64 where the time's units and 10^decimals fit, as nearly always (a u128
        // division is a call into the compiler's runtime).
        if let (Ok(magnitude), Ok(scale)) = (u64::try_from(magnitude), u64::try_from(self.scale)) {
            let (whole, mut fraction) = (magnitude / scale, magnitude % scale);
            crate::number::push_digits(line, u128::from(whole), 1);
            line.push(b'.');
            while digits > 1 && fraction % 10 == 0 {
                fraction /= 10;
                digits -= 1;
            }
            crate::number::push_digits(line, u128::from(fraction), digits as usize);
            return true;
        }
        let (whole, mut fraction) = (magnitude / self.scale, magnitude % self.scale);
        crate::number::push_digits(line, whole, 1);
        line.push(b'.');
        while digits > 1 && fraction % 10 == 0 {
            fraction /= 10;
            digits -= 1;
        }
        crate::number::push_digits(line, fraction, digits as usize);
        true
    }
}

/// Wall time after which buffered rows are written out at the next row.
pub const FLUSH_EVERY: Duration = Duration::from_millis(50);
/// Wall time between two rows above which each row is written out at once.
pub const SLOW_ROW: Duration = Duration::from_millis(1);

impl<W: Write> CsvObserver<W> {
    pub fn new(out: W) -> Self {
        let now = Instant::now();
        CsvObserver {
            out: io::BufWriter::with_capacity(1 << 16, out),
            line: Vec::with_capacity(256),
            last_flush: now,
            last_row: now,
            types: Vec::new(),
            time: None,
            units: None,
        }
    }

    /// Writes a second header line with the unit of each column (`s` for time, empty where
    /// the model description gives none). Off by default: readers that take the first line
    /// as the header (pandas, fmpy) would read the units as a row.
    pub fn with_units(mut self, units: Vec<String>) -> Self {
        self.units = Some(units);
        self
    }
}

/// Quotes a CSV header field when it needs it (RFC 4180).
fn csv_field(name: &str) -> String {
    let mut field = Vec::with_capacity(name.len());
    push_csv_field(&mut field, name);
    // `name` is UTF-8 and only ASCII quotes were added around and inside it.
    String::from_utf8_lossy(&field).into_owned()
}

/// Appends `text` as one CSV field, in double quotes (inner ones doubled) when it holds a
/// comma, a double quote or a line break (RFC 4180 section 2), else as it is. By bytes: no
/// byte of a multi-byte UTF-8 character is ASCII, so the quotes land where they would by
/// characters.
fn push_csv_field(line: &mut Vec<u8>, text: &str) {
    if text.contains([',', '"', '\n', '\r']) {
        line.push(b'"');
        for &b in text.as_bytes() {
            if b == b'"' {
                line.push(b'"');
            }
            line.push(b);
        }
        line.push(b'"');
    } else {
        line.extend_from_slice(text.as_bytes());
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
        if let Some(units) = &self.units {
            header.push('s');
            for u in units {
                header.push(',');
                header.push_str(&csv_field(u));
            }
            header.push('\n');
        }
        self.out.write_all(header.as_bytes())?;
        self.out.flush()
    }

    fn layout(&mut self, types: &[VariableType], grid: TimeGrid) {
        self.types = types.to_vec();
        self.time = DecimalGrid::new(grid);
    }

    fn record(&mut self, time: f64, values: &[f64]) -> io::Result<()> {
        self.record_row(time, values, &[])
    }

    fn record_row(&mut self, time: f64, values: &[f64], strings: &[String]) -> io::Result<()> {
        // Time as the decimal grid point (`0.7`, not `0.7000000000000001`). Reals with `{:?}`:
        // the shortest text that reads back to the same f64 (exponent for very large or small
        // values), so a CSV round trip loses nothing. Integers as integers, Booleans as 0/1,
        // so that readers (pandas, fmpy) give their columns an integer type. Strings as CSV
        // fields, quoted where RFC 4180 requires it.
        self.line.clear();
        let mut strings = strings.iter();
        let on_grid = self
            .time
            .as_ref()
            .is_some_and(|grid| grid.write(&mut self.line, time));
        if !on_grid {
            // Writing into a Vec cannot fail.
            let _ = write!(self.line, "{time:?}");
        }
        for (i, v) in values.iter().enumerate() {
            match self.types.get(i) {
                Some(VariableType::Integer | VariableType::Enumeration) => {
                    self.line.push(b',');
                    crate::number::push_integer(&mut self.line, *v as i64);
                }
                Some(VariableType::Boolean) => {
                    self.line
                        .extend_from_slice(if *v != 0.0 { b",1" } else { b",0" });
                }
                Some(VariableType::String) => {
                    self.line.push(b',');
                    push_csv_field(&mut self.line, strings.next().map_or("", |s| s.as_str()));
                }
                _ => {
                    crate::number::push_real_field(&mut self.line, *v);
                }
            }
        }
        self.line.push(b'\n');
        self.out.write_all(&self.line)?;
        let now = Instant::now();
        if now - self.last_flush >= FLUSH_EVERY || now - self.last_row >= SLOW_ROW {
            self.out.flush()?;
            self.last_flush = now;
        }
        self.last_row = now;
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
    /// The String columns' values of each row, in column order.
    pub strings: Vec<Vec<String>>,
    /// The type of each column and the time grid, as the master told them.
    pub types: Vec<VariableType>,
    pub grid: Option<TimeGrid>,
}

impl MemoryObserver {
    /// The column of `name` (without time).
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// The String column of `name`.
    pub fn string_column(&self, name: &str) -> Option<Vec<String>> {
        let i = self.columns.iter().position(|c| c == name)?;
        if self.types.get(i) != Some(&VariableType::String) {
            return None;
        }
        let k = self.types[..i]
            .iter()
            .filter(|&&t| t == VariableType::String)
            .count();
        Some(self.strings.iter().map(|r| r[k].clone()).collect())
    }
}

impl MemoryObserver {
    /// Writes the rows kept as a CSV file, exactly as a [`CsvObserver`] would have.
    pub fn write_csv<W: Write>(&self, out: W) -> io::Result<()> {
        let mut csv = CsvObserver::new(out);
        if let Some(grid) = self.grid {
            csv.layout(&self.types, grid);
        }
        csv.start(&self.columns)?;
        for (k, (t, row)) in self.times.iter().zip(&self.rows).enumerate() {
            let strings = self.strings.get(k).map_or(&[][..], |s| s.as_slice());
            csv.record_row(*t, row, strings)?;
        }
        csv.finish()
    }
}

impl Observer for MemoryObserver {
    fn layout(&mut self, types: &[VariableType], grid: TimeGrid) {
        self.types = types.to_vec();
        self.grid = Some(grid);
    }
    fn start(&mut self, columns: &[String]) -> io::Result<()> {
        self.columns = columns.to_vec();
        Ok(())
    }
    fn record(&mut self, time: f64, values: &[f64]) -> io::Result<()> {
        self.record_row(time, values, &[])
    }
    fn record_row(&mut self, time: f64, values: &[f64], strings: &[String]) -> io::Result<()> {
        self.times.push(time);
        self.rows.push(values.to_vec());
        self.strings.push(strings.to_vec());
        Ok(())
    }
    fn finish(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// Tells several observers.
pub struct Observers<'a>(pub Vec<&'a mut dyn Observer>);

impl Observer for Observers<'_> {
    fn layout(&mut self, types: &[VariableType], grid: TimeGrid) {
        self.0.iter_mut().for_each(|o| o.layout(types, grid))
    }
    fn start(&mut self, columns: &[String]) -> io::Result<()> {
        self.0.iter_mut().try_for_each(|o| o.start(columns))
    }
    fn record(&mut self, time: f64, values: &[f64]) -> io::Result<()> {
        self.0.iter_mut().try_for_each(|o| o.record(time, values))
    }
    fn record_row(&mut self, time: f64, values: &[f64], strings: &[String]) -> io::Result<()> {
        self.0
            .iter_mut()
            .try_for_each(|o| o.record_row(time, values, strings))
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

/// The stop flag of a run that nobody can stop (no signal handler): never set.
static NEVER: AtomicBool = AtomicBool::new(false);

/// The master's side of observing: reads the observed variables into one row and tells the
/// observer, counting the rows.
pub(crate) struct Recorder<'o> {
    pub(crate) observer: &'o mut dyn Observer,
    probes: &'o [Probe],
    row: &'o mut [f64],
    /// The String columns' values of the row, kept from row to row (each reuses its
    /// capacity).
    strings: Vec<String>,
    /// The slaves with a direct-feedthrough output among the probes, whose inputs are set
    /// before a row is read (`connections.rs`, module doc).
    feedthrough: Vec<usize>,
    /// The Real columns (column, probe), read straight from their batch's Reals; `others`:
    /// the columns of the other types, in column order (the Strings' order). Split once
    /// here, so that a row tests no Real column's type (20 instructions per Real column
    /// against 25, callgrind).
    reals: Vec<(usize, Probe)>,
    others: Vec<usize>,
    pub(crate) rows: u64,
    /// Set (by a signal handler) to end the run after the current step; [`NEVER`] when
    /// nothing can set it, so the test per step is a load and a branch.
    stop: &'o AtomicBool,
    /// Where the run was stopped, if it was.
    pub(crate) interrupted_at: Option<f64>,
    /// Set when an FMU ended the simulation (fmi2Terminated after fmi2Discard).
    pub(crate) ended: Option<crate::execution::Ended>,
}

impl<'o> Recorder<'o> {
    pub(crate) fn new(
        observer: &'o mut dyn Observer,
        probes: &'o [Probe],
        row: &'o mut [f64],
    ) -> Self {
        let strings = probes
            .iter()
            .filter(|p| p.ty == VariableType::String)
            .map(|_| String::new())
            .collect();
        let mut feedthrough: Vec<usize> = probes
            .iter()
            .filter(|p| p.feedthrough)
            .map(|p| p.slave)
            .collect();
        feedthrough.sort_unstable();
        feedthrough.dedup();
        let reals = (0..probes.len())
            .filter(|&k| probes[k].ty == VariableType::Real)
            .map(|k| (k, probes[k]))
            .collect();
        let others = (0..probes.len())
            .filter(|&k| probes[k].ty != VariableType::Real)
            .collect();
        Recorder {
            observer,
            probes,
            row,
            strings,
            feedthrough,
            reals,
            others,
            rows: 0,
            stop: &NEVER,
            interrupted_at: None,
            ended: None,
        }
    }

    /// The run ends after the step during which `stop` became true.
    pub(crate) fn stop_on(&mut self, stop: Option<&'o AtomicBool>) {
        self.stop = stop.unwrap_or(&NEVER);
    }

    /// Whether the run is to end now, the last step having reached `t` (then remembered).
    /// One relaxed load per step: no system call, no fence.
    #[inline(always)]
    pub(crate) fn interrupted(&mut self, t: f64) -> bool {
        if self.stop.load(Ordering::Relaxed) {
            self.interrupted_at = Some(t);
            return true;
        }
        false
    }

    /// Writes the row at `t`: the coupled outputs as the last step left them, the other
    /// observed variables read now, direct-feedthrough outputs after their slave's inputs
    /// were set to their values at `t` (FMI 2.0 section 4.2.4 allows fmi2Get* after fmi2Set*
    /// in slaveInitialized; the step that follows sets the same values again).
    pub(crate) fn record<S: Slave>(
        &mut self,
        coupling: &mut Coupling<'_, S>,
        t: f64,
    ) -> Result<(), RunError> {
        self.record_mixed(coupling, t, &[])
    }

    /// [`Self::record`] in a Model Exchange run, where `model_exchange[s]` tells the slaves
    /// integrated through Model Exchange: their inputs were propagated at `t` already (the
    /// row is read at a point of the ODE), and in continuous-time mode they may take only
    /// continuous inputs (FMI 2.0 section 3.2.3), so only the other feedthrough slaves get
    /// their inputs again.
    pub(crate) fn record_mixed<S: Slave>(
        &mut self,
        coupling: &mut Coupling<'_, S>,
        t: f64,
        model_exchange: &[bool],
    ) -> Result<(), RunError> {
        for &s in &self.feedthrough {
            if model_exchange.get(s) != Some(&true) {
                coupling.feed(s, t);
                coupling.set_inputs(s, t)?;
            }
        }
        self.write_row(coupling, t)
    }

    /// Writes the row at `t` after a slave discarded its step and said it terminated: FMI 2.0
    /// (section 4.2.4, state stepFailed) allows fmi2Get* there but no fmi2Set*, so every
    /// output is the value the FMU has, direct feedthrough or not.
    pub(crate) fn record_after_discard<S: Slave>(
        &mut self,
        coupling: &mut Coupling<'_, S>,
        t: f64,
    ) -> Result<(), RunError> {
        self.write_row(coupling, t)
    }

    fn write_row<S: Slave>(
        &mut self,
        coupling: &mut Coupling<'_, S>,
        t: f64,
    ) -> Result<(), RunError> {
        for s in 0..coupling.simulators().len() {
            if !coupling.simulators()[s].observed().is_empty() {
                coupling.get_observed(s, t)?;
            }
        }
        for (column, p) in &self.reals {
            let simulator = &coupling.simulators()[p.slave];
            let batch = if p.coupled {
                simulator.outputs()
            } else {
                simulator.observed()
            };
            self.row[*column] = batch.real[p.index];
        }
        let mut strings = self.strings.iter_mut();
        for &column in &self.others {
            let p = &self.probes[column];
            let simulator = &coupling.simulators()[p.slave];
            let batch = if p.coupled {
                simulator.outputs()
            } else {
                simulator.observed()
            };
            self.row[column] = batch.get(p.ty, p.index);
            if p.ty == VariableType::String {
                if let Some(text) = strings.next() {
                    text.clone_from(&batch.string[p.index]);
                }
            }
        }
        self.observer
            .record_row(t, self.row, &self.strings)
            .map_err(|error| RunError::Output {
                time: t,
                error,
                rows: self.rows,
            })?;
        self.rows += 1;
        Ok(())
    }

    /// The type of each column.
    pub(crate) fn types(&self) -> Vec<VariableType> {
        self.probes.iter().map(|p| p.ty).collect()
    }

    /// Tells the observer how far the run is (the algorithms call it now and then).
    pub(crate) fn progress(&mut self, t: f64) {
        self.observer.progress(t);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv(types: &[VariableType], grid: TimeGrid, rows: &[(f64, Vec<f64>)]) -> String {
        let mut out = Vec::new();
        {
            let mut csv = CsvObserver::new(&mut out);
            let names: Vec<String> = (0..types.len()).map(|i| format!("c{i}")).collect();
            csv.layout(types, grid);
            csv.start(&names).unwrap();
            for (t, values) in rows {
                csv.record(*t, values).unwrap();
            }
            csv.finish().unwrap();
        }
        String::from_utf8(out).unwrap()
    }

    /// The time column reads as the grid the user asked for, Integers as
    /// integers, Booleans as 0/1, Reals in full precision.
    #[test]
    fn times_print_as_the_grid_and_integers_as_integers() {
        let grid = TimeGrid {
            start: 0.0,
            step: 0.1,
        };
        let types = [
            VariableType::Real,
            VariableType::Integer,
            VariableType::Boolean,
        ];
        let rows: Vec<(f64, Vec<f64>)> = (0..=10)
            .map(|n| (n as f64 * 0.1, vec![0.1 * 3.0, 2.0, 1.0]))
            .collect();
        assert_eq!(rows[7].0, 0.7000000000000001);
        let text = csv(&types, grid, &rows);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "time,c0,c1,c2");
        assert_eq!(lines[1], "0.0,0.30000000000000004,2,1");
        assert_eq!(lines[8], "0.7,0.30000000000000004,2,1");
        assert_eq!(lines[11], "1.0,0.30000000000000004,2,1");
        // Each printed time reads back as the f64 nearest the decimal grid point.
        for (n, line) in lines[1..].iter().enumerate() {
            let t: f64 = line.split(',').next().unwrap().parse().unwrap();
            assert_eq!(t, format!("{}", n as f64 / 10.0).parse::<f64>().unwrap());
        }
    }

    /// RFC 4180 section 2: a field with a comma, a double quote or a line break is quoted,
    /// its double quotes doubled; other text (the empty String too) is written as it is.
    #[test]
    fn string_fields_are_quoted_where_csv_requires() {
        let mut out = Vec::new();
        {
            let mut csv = CsvObserver::new(&mut out);
            let types = [
                VariableType::String,
                VariableType::Real,
                VariableType::String,
            ];
            csv.layout(
                &types,
                TimeGrid {
                    start: 0.0,
                    step: 1.0,
                },
            );
            csv.start(&["s, 1".to_string(), "x".into(), "s2".into()])
                .unwrap();
            let rows: [[&str; 2]; 4] = [
                ["plain", ""],
                ["a,b", "say \"hi\""],
                ["two\nlines", "cr\r"],
                [" spaced ", "ünïcode"],
            ];
            for (n, row) in rows.iter().enumerate() {
                let strings: Vec<String> = row.iter().map(|s| s.to_string()).collect();
                csv.record_row(n as f64, &[f64::NAN, 0.5, f64::NAN], &strings)
                    .unwrap();
            }
            csv.finish().unwrap();
        }
        let text = String::from_utf8(out).unwrap();
        assert_eq!(
            text,
            "time,\"s, 1\",x,s2\n0.0,plain,0.5,\n1.0,\"a,b\",0.5,\"say \"\"hi\"\"\"\n\
             2.0,\"two\nlines\",0.5,\"cr\r\"\n3.0, spaced ,0.5,ünïcode\n"
        );
    }

    #[test]
    fn odd_grids_print_exactly_or_fall_back_to_the_f64() {
        let grid = TimeGrid {
            start: -5.0,
            step: 1e-3,
        };
        let text = csv(
            &[],
            grid,
            &[
                (-5.0, vec![]),
                (-5.0 + 4999.0 * 1e-3, vec![]),
                (1e-3 * 5003.0 - 5.0, vec![]),
                (0.12345678, vec![]),
            ],
        );
        let times: Vec<&str> = text.lines().skip(1).collect();
        assert_eq!(times, ["-5.0", "-0.001", "0.003", "0.12345678"]);
        // A quantum of the adaptive algorithm: many decimals, still exact.
        let q = 0.001 / 65536.0;
        let text = csv(
            &[],
            TimeGrid {
                start: 0.0,
                step: q,
            },
            &[(3.0 * q, vec![])],
        );
        let t = text.lines().nth(1).unwrap();
        assert_eq!(t.parse::<f64>().unwrap(), 3.0 * q, "{t}");
    }
}

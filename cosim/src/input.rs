//! Top-level inputs from a CSV file in fmpy's input format: a header row whose first column
//! is `time`, further columns named like the inputs; rows in non-decreasing time. Continuous
//! Real inputs are interpolated linearly between rows; discrete Real, Integer and Boolean
//! inputs hold the value of the last row at or before the time (as fmpy does). Before the first row the first value holds, after the last
//! the last (as in fmpy).

use std::path::Path;

#[derive(Debug, Clone)]
pub struct InputTable {
    pub file: String,
    pub names: Vec<String>,
    pub times: Vec<f64>,
    /// `columns[j][i]`: value of column j at row i.
    pub columns: Vec<Vec<f64>>,
}

impl InputTable {
    pub fn read(path: &Path) -> Result<InputTable, String> {
        let file = path.display().to_string();
        let reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| format!("{file}: cannot be read ({e})"))?;
        Self::from_reader(reader, &file)
    }

    pub fn parse(text: &str, file: &str) -> Result<InputTable, String> {
        let reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        Self::from_reader(reader, file)
    }

    fn from_reader<R: std::io::Read>(
        mut reader: csv::Reader<R>,
        file: &str,
    ) -> Result<InputTable, String> {
        let headers = reader
            .headers()
            .map_err(|e| format!("{file}: no header row ({e})"))?
            .clone();
        let mut fields = headers.iter();
        match fields.next() {
            Some("time") => {}
            other => {
                return Err(format!(
                    "{file}:1: the first column must be 'time', not '{}'",
                    other.unwrap_or("")
                ))
            }
        }
        let names: Vec<String> = fields.map(str::to_string).collect();
        let mut times = Vec::new();
        let mut columns = vec![Vec::new(); names.len()];
        for (row, record) in reader.records().enumerate() {
            let line = row + 2;
            let record = record.map_err(|e| format!("{file}:{line}: {e}"))?;
            if record.len() != names.len() + 1 {
                return Err(format!(
                    "{file}:{line}: {} fields, the header has {}",
                    record.len(),
                    names.len() + 1
                ));
            }
            let number = |k: usize| -> Result<f64, String> {
                let text = &record[k];
                match text {
                    "true" => Ok(1.0),
                    "false" => Ok(0.0),
                    _ => match text.parse::<f64>() {
                        Ok(x) if x.is_finite() => Ok(x),
                        Ok(_) => Err(format!("{file}:{line}: '{text}' is not a finite number")),
                        Err(_) => Err(format!("{file}:{line}: '{text}' is not a number")),
                    },
                }
            };
            let t = number(0)?;
            if times.last().is_some_and(|&last| t < last) {
                return Err(format!(
                    "{file}:{line}: time {t} goes back (rows must be in non-decreasing time)"
                ));
            }
            times.push(t);
            for (j, column) in columns.iter_mut().enumerate() {
                column.push(number(j + 1)?);
            }
        }
        if times.is_empty() {
            return Err(format!("{file}: has no data rows"));
        }
        Ok(InputTable {
            file: file.to_string(),
            names,
            times,
            columns,
        })
    }

    pub fn column(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Column `j` at time `t`: linear interpolation (`interpolate`) or the last value at or
    /// before `t` (hold). At a time listed twice (a jump), the later row wins.
    pub fn value(&self, j: usize, t: f64, interpolate: bool) -> f64 {
        let column = &self.columns[j];
        let after = self.times.partition_point(|&ti| ti <= t);
        if after == 0 {
            return column[0];
        }
        if after == self.times.len() || !interpolate {
            return column[after - 1];
        }
        let (t0, t1) = (self.times[after - 1], self.times[after]);
        let (v0, v1) = (column[after - 1], column[after]);
        v0 + (v1 - v0) * (t - t0) / (t1 - t0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_reals_and_holds_the_rest() {
        let table =
            InputTable::parse("time,a,b\n0,0,1\n1,10,2\n1,20,3\n3,40,true\n", "in.csv").unwrap();
        assert_eq!(table.value(0, -1.0, true), 0.0);
        assert_eq!(table.value(0, 0.5, true), 5.0);
        assert_eq!(table.value(0, 1.0, true), 20.0); // the later of two rows at t = 1
        assert_eq!(table.value(0, 2.0, true), 30.0);
        assert_eq!(table.value(0, 9.0, true), 40.0);
        assert_eq!(table.value(1, 0.5, false), 1.0);
        assert_eq!(table.value(1, 2.9, false), 3.0);
        assert_eq!(table.value(1, 3.0, false), 1.0);
    }

    #[test]
    fn reports_bad_files_with_their_line() {
        assert_eq!(
            InputTable::parse("t,a\n0,1\n", "in.csv").unwrap_err(),
            "in.csv:1: the first column must be 'time', not 't'"
        );
        assert_eq!(
            InputTable::parse("time,a\n0,1\n1,x\n", "in.csv").unwrap_err(),
            "in.csv:3: 'x' is not a number"
        );
        assert_eq!(
            InputTable::parse("time,a\n1,1\n0,2\n", "in.csv").unwrap_err(),
            "in.csv:3: time 0 goes back (rows must be in non-decreasing time)"
        );
    }
}

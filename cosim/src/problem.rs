//! Problems found in a system file, each naming the file, the line and the element.

use std::fmt;

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// e.g. `systems/thermoregulator.ssd` or `model.ssp: SystemStructure.ssd`.
    pub file: String,
    pub line: Option<usize>,
    pub message: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{}: {}", self.file, line, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

/// Everything wrong with a system, reported together so one run shows every problem: one
/// per line.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{}", lines(problems))]
pub struct SystemError {
    pub problems: Vec<Problem>,
}

impl SystemError {
    pub fn one(file: &str, line: Option<usize>, message: impl Into<String>) -> SystemError {
        SystemError {
            problems: vec![Problem {
                file: file.into(),
                line,
                message: message.into(),
            }],
        }
    }
}

fn lines(problems: &[Problem]) -> String {
    let lines: Vec<String> = problems.iter().map(Problem::to_string).collect();
    lines.join("\n")
}

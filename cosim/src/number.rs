//! How every message of the master and the command line prints an f64: the shortest text
//! that reads back to the same value, with an exponent when the value is very large or very
//! small (`1e300`, not 301 digits; `5e-324`, not 324 zeros), whole numbers without a
//! fractional part (`800`, `0.001`, `1.5e-7`).

use std::fmt;

/// `number(x)` displays `x` in the form of the module doc.
pub fn number(x: f64) -> Number {
    Number(x)
}

/// An f64 displayed in its shortest form ([`number`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Number(pub f64);

impl fmt::Display for Number {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let magnitude = x.abs();
        // Both `{}` and `{:e}` print the shortest digits that round-trip; only the layout
        // differs. Plain decimals while they stay short (at most 16 digits before the point,
        // 4 zeros after it), exponents beyond.
        if x == 0.0 || !x.is_finite() || (1e-4..1e16).contains(&magnitude) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn shortest_forms() {
        let cases = [
            (1e300, "1e300"),
            (5e-324, "5e-324"),
            (800.0, "800"),
            (0.001, "0.001"),
            (0.7000000000000001, "0.7000000000000001"),
            (-2.5, "-2.5"),
            (1.5e-7, "1.5e-7"),
            (1e20, "1e20"),
            (123456789.0, "123456789"),
            (f64::INFINITY, "inf"),
            (f64::NAN, "NaN"),
            (0.0, "0"),
        ];
        for (x, text) in cases {
            assert_eq!(number(x).to_string(), text, "{x:?}");
        }
    }
}

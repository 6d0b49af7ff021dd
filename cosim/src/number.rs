//! How every message of the master and the command line prints an f64: the shortest text
//! that reads back to the same value, with an exponent when the value is very large or very
//! small (`1e300`, not 301 digits; `5e-324`, not 324 zeros), whole numbers without a
//! fractional part (`800`, `0.001`, `1.5e-7`).
//!
//! The CSV observer writes each Real as [`push_real_field`] does: exactly the text of Rust's
//! `{:?}` (`Debug`) of the f64, produced by `zmij` and `ryu` instead of `core::fmt`, and each
//! Integer as [`push_integer`] does, the text of `{}`.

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

/// Appends `,` and `x` to a CSV line, the text exactly that of `format!("{x:?}")`: the
/// shortest digits that read back to the same f64, as decimals for 1e-4 <= |x| < 1e16 (with
/// `.0` on whole numbers) and with an exponent outside (`1e16`, `1.5e-7`), `NaN`, `inf`.
///
/// `zmij` and `ryu` compute the shortest digits in the rounding interval of `x`, the nearest
/// to `x` among them. `zmij` (about half the instructions of `ryu`) lays them out as `{:?}`
/// does for zero and 1e-4 <= |x| < 1e16, where `{:?}` writes decimals; `ryu` for the
/// exponents, NaN and the infinities. Two cases go to `core::fmt`:
///
/// - 1e-5 <= |x| < 1e-4, which both write as decimals (`0.00001234`) where `{:?}` writes
///   `1.234e-5`;
/// - a tie: `x` exactly halfway between the two nearest candidates of the shortest length
///   (2146769116058698.25 between ...698.2 and ...698.3, 1.00000762939453125 between
///   ...5312 and ...5313), where both take the even digit and `core::fmt` rounds the half
///   up. See [`may_tie`] and, for the decimal range, [`may_tie_in_decimals`].
///
/// A twentieth of the instructions of `{:?}` (the CSV rows were the master's largest own
/// cost at a row every 50 steps, docs/speed.md). The line is bytes (ASCII, and UTF-8 where a
/// String column is copied in), so a digit is one push.
#[inline(always)]
pub fn push_real_field(line: &mut Vec<u8>, x: f64) {
    line.push(b',');
    let magnitude = x.abs();
    if (1e-4..1e16).contains(&magnitude) || x == 0.0 {
        let mut buffer = zmij::Buffer::new();
        let text = buffer.format_finite(x);
        if may_tie_in_decimals(x) && may_tie(x, text) {
            debug_fallback(line, x);
        } else {
            line.extend_from_slice(text.as_bytes());
        }
        return;
    }
    let mut buffer = ryu::Buffer::new();
    let text = buffer.format(x);
    if (1e-5..1e-4).contains(&magnitude) || may_tie(x, text) {
        debug_fallback(line, x);
    } else {
        line.extend_from_slice(text.as_bytes());
    }
}

/// `{x:?}` through `core::fmt`, for the cases of [`push_real_field`] that `zmij` and `ryu`
/// write differently.
#[cold]
#[inline(never)]
fn debug_fallback(line: &mut Vec<u8>, x: f64) {
    use std::io::Write as _;
    // Writing into a Vec cannot fail.
    let _ = write!(line, "{x:?}");
}

/// Appends `x` as `format!("{x}")` writes it: the CSV's Integer columns (`itoa`, already in
/// the lock file through `serde_json`: two digits per division, about half the instructions
/// of [`push_digits`] for the spike counts of a row).
#[inline]
pub fn push_integer(line: &mut Vec<u8>, x: i64) {
    line.extend_from_slice(itoa::Buffer::new().format(x).as_bytes());
}

/// Appends the decimal digits of `value`, with leading zeros to at least `width` digits (at
/// most 39), as `format!("{value:0width$}")` writes it.
#[inline]
pub fn push_digits(line: &mut Vec<u8>, value: u128, width: usize) {
    // The CSV's values (Integers, the time's whole part and decimals) fit in a u64: no
    // u128 arithmetic, and the digits pushed one by one (a row has a few of them each).
    let Ok(small) = u64::try_from(value) else {
        return push_wide_digits(line, value, width);
    };
    let mut digits = [b'0'; 20];
    let mut end = digits.len();
    let mut rest = small;
    loop {
        end -= 1;
        digits[end] = b'0' + (rest % 10) as u8;
        rest /= 10;
        if rest == 0 {
            break;
        }
    }
    for _ in digits.len() - end..width {
        line.push(b'0');
    }
    for &digit in &digits[end..] {
        line.push(digit);
    }
}

/// [`push_digits`] of a value beyond u64 (a u128 division is a call into the compiler's
/// runtime, so it is divided in u128 only until it fits).
#[cold]
fn push_wide_digits(line: &mut Vec<u8>, value: u128, width: usize) {
    let mut digits = [b'0'; 39];
    let mut end = digits.len();
    let mut rest = value;
    while rest > u128::from(u64::MAX) {
        end -= 1;
        digits[end] = b'0' + (rest % 10) as u8;
        rest /= 10;
    }
    let mut small = rest as u64;
    loop {
        end -= 1;
        digits[end] = b'0' + (small % 10) as u8;
        small /= 10;
        if small == 0 {
            break;
        }
    }
    let start = end.min(digits.len().saturating_sub(width));
    line.extend_from_slice(&digits[start..]);
}

/// [`may_tie`]'s first test, for 1e-4 <= |x| < 1e16 and zero, where [`push_real_field`]
/// writes decimals: false when `x` cannot be a tie, in ten instructions or so.
///
/// Write `x = odd * 2^lowest` (as [`may_tie`]). The shortest text of a normal f64 has at
/// most 17 significant digits; for |x| >= 1e-4 the first is at 10^-4 or above, so the last
/// at 10^-20 or above: at most f = 20 fractional digits. A tie at the last digit needs
/// exactly f + 1 fractional digits in the exact expansion, -lowest = f + 1 <= 21. So
/// lowest < -21 rules a tie out; values computed in floating point have low mantissa bits
/// set and lowest near -52 + their binary exponent, far below. Zero gives lowest = -1023.
#[inline]
fn may_tie_in_decimals(x: f64) -> bool {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let mantissa = (bits & ((1 << 52) - 1)) | (1 << 52);
    biased - 1075 + mantissa.trailing_zeros() as i32 >= -21
}

/// Whether `x` may lie exactly halfway between the two nearest decimals of the length of its
/// shortest text `text` (for `push_real_field`; false positives only cost the slower path).
///
/// Write `x = odd * 2^lowest`. Its exact decimal expansion has `-lowest` fractional digits
/// (when `lowest < 0`), the last one a 5. A tie at the last digit 10^-f of `text` means
/// `x = (D + 1/2) 10^-f` exactly, i.e. exactly `f + 1` fractional digits: `-lowest = f + 1`.
/// Values computed in floating point have mantissas with low bits set, so `-lowest` is far
/// above any `f` (at most 17 significant digits): one comparison of integers rejects them.
#[inline]
fn may_tie(x: f64, text: &str) -> bool {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1 << 52) - 1);
    let (mantissa, exponent) = match biased {
        0x7ff => return false,
        0 => (fraction, -1074),
        _ => (fraction | (1 << 52), biased - 1075),
    };
    if mantissa == 0 {
        return false;
    }
    let lowest = exponent + mantissa.trailing_zeros() as i32;
    if lowest > -2 {
        return false;
    }
    // |x| >= 2^(exponent + 52) for normal x, so the first significant digit is at
    // 10^floor((exponent + 52) log10 2) or above, and the 17th at most 16 places below it;
    // two places of margin for the rounding of log10 2.
    let magnitude = exponent + 52 - mantissa.leading_zeros() as i32 + 11;
    let most = 18 - (magnitude * 30103).div_euclid(100_000);
    if -lowest - 1 > most {
        return false;
    }
    fractional_digits(text) == -lowest - 1
}

/// The power of ten of the last digit of a shortest text, negated: 3 for `0.125`, 8 for
/// `1.5e-7`, 0 for `800.0`, -20 for `1e20`.
#[cold]
fn fractional_digits(text: &str) -> i32 {
    let (mantissa, exponent) = match text.split_once('e') {
        Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
        None => (text, 0),
    };
    let fraction = mantissa.split_once('.').map_or("", |(_, f)| f);
    let digits = if fraction == "0" {
        0
    } else {
        fraction.len() as i32
    };
    digits - exponent
}

#[cfg(test)]
mod tests {
    use super::{may_tie, may_tie_in_decimals, number, push_digits, push_integer, push_real_field};

    fn field(x: f64) -> String {
        let mut line = Vec::new();
        push_real_field(&mut line, x);
        String::from_utf8(line).unwrap()
    }

    /// The text of every f64 class and layout boundary is that of `{:?}`.
    #[test]
    fn real_fields_are_the_debug_text_at_every_boundary() {
        let mut cases = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.30000000000000004,
            39.83,
            800.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            f64::EPSILON,
            5e-324,
            1e16,
            9999999999999998.0,
            1e15,
            123456789012345680.0,
            1e-4,
            1e-5,
            1.234e-5,
            1e-6,
            1e22,
            1e23,
            1e300,
            // Ties of the shortest digits (see push_real_field), written as exact sums.
            2146769116058698.0 + 0.25,
            1125899906842624.0 + 0.75,
            562949953421312.0 + 0.125,
            15405728369120.0 + 0.8125,
            1.0 + 2f64.powi(-17),
            0.5 + 2f64.powi(-50),
        ];
        // Every power of ten and its two neighbours, where the layout switches.
        for e in -320..=308 {
            let p: f64 = format!("1e{e}").parse().unwrap();
            cases.extend([
                p,
                f64::from_bits(p.to_bits() - 1),
                f64::from_bits(p.to_bits() + 1),
            ]);
        }
        for x in cases {
            for x in [x, -x] {
                assert_eq!(field(x), format!(",{x:?}"), "bits {:#x}", x.to_bits());
            }
        }
    }

    /// Four million f64: random bits (every exponent, subnormals, NaN payloads), the range of
    /// the thermoregulator's values, every exponent around the ties' range, and mantissas with
    /// few bits set: the same text as `{:?}`, and it reads back to the same bits.
    #[test]
    fn real_fields_are_the_debug_text_of_random_values() {
        // SplitMix64: a fixed seed, so a failure reproduces.
        let mut state = 0x5448_524d_4353_5631_u64;
        let mut next = move || {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        for k in 0..4_000_000 {
            let bits = next();
            let x = match k % 4 {
                0 => f64::from_bits(bits),
                // Uniform in [-100, 100): temperatures, voltages, times.
                1 => (bits >> 11) as f64 / (1u64 << 53) as f64 * 200.0 - 100.0,
                // Every exponent from 2^40 to 2^60 with random mantissa bits: the range of
                // ties and its neighbours on both sides.
                2 => {
                    f64::from_bits((bits & 0x800f_ffff_ffff_ffff) | ((1023 + 40 + bits % 21) << 52))
                }
                // Random mantissa bits with few significant ones (short exact decimals).
                _ => f64::from_bits((bits & 0xffff_f000_0000_0000) | (bits & 0xf)),
            };
            let text = field(x);
            assert_eq!(text, format!(",{x:?}"), "bits {bits:#x}");
            if !x.is_nan() {
                assert_eq!(text[1..].parse::<f64>().unwrap().to_bits(), x.to_bits());
            }
        }
    }

    /// The quick test of the decimal range keeps every value that `may_tie` finds a tie in:
    /// x = odd * 2^lowest for every lowest from -70 to 0 with random odd mantissas, in
    /// 1e-4 <= |x| < 1e16 (exactly representable, so the ties among them are real ones).
    /// And it rules out what a run writes: computed values and zero.
    #[test]
    fn the_decimal_tie_test_keeps_every_tie() {
        let mut state = 0x5449_4553_u64;
        let mut ties = 0;
        for lowest in -70..=0 {
            for _ in 0..20_000 {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                // An odd mantissa of 1 to 53 bits.
                let odd = ((state >> 11) >> (state % 53)) | 1;
                let x = odd as f64 * 2f64.powi(lowest);
                if !(1e-4..1e16).contains(&x) {
                    continue;
                }
                let mut buffer = zmij::Buffer::new();
                let text = buffer.format_finite(x);
                if may_tie(x, text) {
                    ties += 1;
                    assert!(may_tie_in_decimals(x), "{x:?} = {odd} * 2^{lowest}");
                }
            }
        }
        assert!(ties > 100, "only {ties} ties: the test tests nothing");
        for x in [
            0.0,
            -0.0,
            0.1,
            39.83,
            0.30000000000000004,
            18.107015862834228,
        ] {
            assert!(!may_tie_in_decimals(x), "{x:?}");
        }
    }

    /// Integers and zero-padded digits: the text of `{}` and `{:0width$}`, at every power of
    /// ten and its neighbours, the ends of the types, and random values.
    #[test]
    fn integers_are_the_display_text() {
        let mut cases = vec![0i64, 1, -1, i64::MAX, i64::MIN, i64::MAX - 1, i64::MIN + 1];
        let mut p = 1i64;
        while let Some(next) = p.checked_mul(10) {
            cases.extend([p - 1, p, p + 1, -p + 1, -p, -p - 1]);
            p = next;
        }
        let mut state = 0x4353_5649_4e54_u64;
        for _ in 0..100_000 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            cases.push((state as i64) >> (state % 64));
        }
        for x in cases {
            let mut line = b",".to_vec();
            push_integer(&mut line, x);
            assert_eq!(line, format!(",{x}").as_bytes());
        }
        let wide = [
            0u128,
            7,
            10,
            123,
            99999,
            u64::MAX as u128,
            u64::MAX as u128 + 1,
            u128::MAX,
        ];
        for value in wide {
            for width in [0, 1, 2, 5, 19, 20, 21, 25, 39] {
                let mut line = Vec::new();
                push_digits(&mut line, value, width);
                assert_eq!(
                    line,
                    format!("{value:0width$}").as_bytes(),
                    "{value} {width}"
                );
            }
        }
    }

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

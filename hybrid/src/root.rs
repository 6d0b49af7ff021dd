//! Bracketing root finder for guard crossings: the Illinois variant of regula falsi with the
//! end-point offset of Hiebert and Shampine's root finder (as in SUNDIALS' CVODE): the trial
//! point is kept at least `tol/2` away from both ends, so that once the secant has found the
//! crossing, the next trial lands just across it and closes the bracket. After four trials in a
//! row that fail to halve the bracket, one bisection follows, so the bracket always shrinks.
//! On the (nearly linear) guards of the paper's models this takes 2 or 3 evaluations.

/// Shrinks a bracket `[a, b]` with `g(a) < 0 <= g(b)` until `b - a <= max(tol, 4 ulp)` (ulp:
/// the spacing of floating-point numbers near `max(|a|, |b|)`), or until `g(b) == 0` exactly,
/// and returns the final `(a, b)`.
/// The invariant holds throughout, so `b` is a point where `g >= 0` that is an exact zero or
/// lies at most `tol` after a point where `g < 0`.
pub fn bracket(
    mut g: impl FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut ga: f64,
    mut gb: f64,
    tol: f64,
) -> (f64, f64) {
    debug_assert!(a < b && ga < 0.0 && gb >= 0.0, "bracket: not a bracket");
    // Trial points keep this distance from both ends; at least a few units in the last place
    // of the bracket's ends, so that a tolerance below the floating-point resolution of `t`
    // still converges in a few steps instead of bisecting down to adjacent numbers.
    let ulp = f64::EPSILON * a.abs().max(b.abs());
    let offset = (0.5 * tol).max(2.0 * ulp);
    let tol = tol.max(4.0 * ulp);
    // Which end the last trial replaced (Illinois), and how many trials in a row failed to
    // halve the bracket.
    let mut last_side = 0i8;
    let mut slow = 0u8;
    // At most 64 bisections are needed from any double-precision bracket; this caps rounding.
    for _ in 0..2200 {
        let width = b - a;
        if width <= tol || gb == 0.0 {
            break;
        }
        let mid = a + 0.5 * width;
        if mid <= a || mid >= b {
            break; // a and b are adjacent floating-point numbers
        }
        let mut x = if slow >= 4 {
            slow = 0;
            mid
        } else {
            // Regula falsi; ga and gb carry the Illinois weights.
            let x = b - gb * (width / (gb - ga));
            x.clamp(a + offset, b - offset)
        };
        if !(x > a && x < b) {
            x = mid;
        }
        let gx = g(x);
        if gx >= 0.0 {
            b = x;
            gb = gx;
            if last_side == 1 {
                ga *= 0.5;
            }
            last_side = 1;
        } else {
            a = x;
            ga = gx;
            if last_side == -1 {
                gb *= 0.5;
            }
            last_side = -1;
        }
        slow = if b - a > 0.5 * width { slow + 1 } else { 0 };
    }
    (a, b)
}

#[cfg(test)]
mod tests {
    use super::bracket;

    #[test]
    fn linear_root_to_tolerance() {
        let root = 0.123_456_789_012_345;
        let mut evals = 0;
        let (a, b) = bracket(
            |x| {
                evals += 1;
                x - root
            },
            0.0,
            1.0,
            -root,
            1.0 - root,
            1e-13,
        );
        assert!(b - a <= 1e-13 || b == root);
        assert!(a < root && b >= root);
        assert!(evals <= 3, "{evals} evaluations");
    }

    #[test]
    fn nonlinear_root_keeps_bracket() {
        // g(x) = x^3 - 2, root 2^(1/3).
        let root = 2f64.cbrt();
        let (a, b) = bracket(|x| x * x * x - 2.0, 0.0, 2.0, -2.0, 6.0, 1e-12);
        assert!(b - a <= 1e-12);
        assert!(a * a * a - 2.0 < 0.0 && b * b * b - 2.0 >= 0.0);
        assert!((b - root).abs() <= 1e-12);
    }

    #[test]
    fn flat_then_steep_function_still_converges() {
        // Regula falsi alone stalls on such a function; the Illinois weights and the
        // bisection fallback keep the bracket shrinking.
        let g = |x: f64| x.powi(12) - 0.5;
        let root = 0.5f64.powf(1.0 / 12.0);
        let mut evals = 0;
        let (a, b) = bracket(
            |x| {
                evals += 1;
                g(x)
            },
            0.0,
            1.0,
            g(0.0),
            g(1.0),
            1e-12,
        );
        assert!(b - a <= 1e-12 && g(a) < 0.0 && g(b) >= 0.0);
        assert!((b - root).abs() <= 1e-12);
        assert!(evals <= 40, "{evals} evaluations");
    }

    #[test]
    fn zero_tolerance_stops_at_a_few_ulp() {
        let g = |x: f64| x * x - 0.3;
        let mut evals = 0;
        let (a, b) = bracket(
            |x| {
                evals += 1;
                g(x)
            },
            0.0,
            1.0,
            -0.3,
            0.7,
            0.0,
        );
        assert!(b - a <= 4.0 * f64::EPSILON || g(b) == 0.0, "{a} {b}");
        assert!(g(a) < 0.0 && g(b) >= 0.0);
        assert!(evals <= 12, "{evals} evaluations");
    }
}

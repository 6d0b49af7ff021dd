//! The adaptive algorithm's step-size policy, as pure functions: which step to try next on the
//! communication grid, how large the coupling error of an attempt is, and whether to accept it
//! and with which step to go on.
//!
//! Steps are whole numbers of quanta, q = h_max / 2^LEVELS, and a step of level l is 2^l
//! quanta, so h_max is level LEVELS and the smallest step is level 1 (two quanta: a step of
//! two halves). Time is t0 + n*q with n an integer, so every communication point is exact.
//!
//! The estimate compares one Jacobi step H with two steps H/2 from the same state. The
//! coupling error of a Jacobi step with held inputs is O(H^2) locally, so the error in units
//! of the tolerance, err, scales like H^2: halving the step divides it by 4. Hence:
//! - accept when err <= 1; double the step when err < 1/4 (the doubled step would still pass),
//!   but only after a step of the full current size, so that a step shortened to meet an
//!   output point or the stop time is no evidence for growth;
//! - on rejection shrink by 2^k with k = ceil(log2(sqrt(err))), the fewest halvings that bring
//!   err below 1, at least one; the retried step is also shorter than the rejected one, which
//!   may have been shortened by the grid;
//! - an attempt the FMU discarded (fmi2Discard) carries no estimate: halve the step;
//! - give up when the retried step would fall below two quanta.

/// Levels of the largest step: q = h_max / 2^LEVELS.
pub(crate) const LEVELS: u32 = 16;

/// What one attempt of a step gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Attempt {
    /// An FMU answered fmi2Discard.
    Discarded,
    /// Both the step and its two halves completed; the coupling error in units of the
    /// tolerance (see [`error_norm`]).
    Estimated(f64),
}

/// What to do after an attempt.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Decision {
    /// Keep the result of the two half steps; go on at `level`.
    Accept { level: u32 },
    /// Roll back and retry at `level`.
    Reject { level: u32 },
    /// Roll back: no step of two quanta or more is left to try.
    GiveUp,
}

/// The step to try from quantum `n`, in quanta: 2^level, cut at the stop (`total` quanta) and
/// at the next output point (every `output_quanta` quanta; 0: rows at every step). With
/// `total` and `output_quanta` multiples of 2^LEVELS and `n` even, the result is even, so the
/// two halves are whole numbers of quanta.
pub(crate) fn step_quanta(level: u32, n: u64, total: u64, output_quanta: u64) -> u64 {
    let mut count = (1u64 << level).min(total - n);
    if output_quanta > 0 {
        count = count.min(output_quanta - n % output_quanta);
    }
    count
}

/// One coupled output's contribution to the error: |y_H - y_H/2| / (tol * (1 + |y_H/2|)), a
/// relative error for large values and an absolute one near zero.
pub(crate) fn scaled_error(coarse: f64, fine: f64, tolerance: f64) -> f64 {
    (coarse - fine).abs() / (tolerance * (1.0 + fine.abs()))
}

/// The largest scaled error over the coupled outputs, (coarse, fine) pairs. A NaN (an output
/// went NaN or infinite) is an infinite error, so the step is rejected: `f64::max` would drop it.
pub(crate) fn error_norm(pairs: impl Iterator<Item = (f64, f64)>, tolerance: f64) -> f64 {
    let mut norm = 0.0f64;
    for (coarse, fine) in pairs {
        let e = scaled_error(coarse, fine, tolerance);
        if e.is_nan() {
            return f64::INFINITY;
        }
        norm = norm.max(e);
    }
    norm
}

/// The decision after an attempt of `count` quanta made at `level` (see the module doc).
pub(crate) fn decide(level: u32, count: u64, attempt: Attempt) -> Decision {
    let shrink = match attempt {
        Attempt::Estimated(err) if err <= 1.0 => {
            let full = count == 1u64 << level;
            let grow = err < 0.25 && level < LEVELS && full;
            return Decision::Accept {
                level: level + u32::from(grow),
            };
        }
        Attempt::Discarded => 1,
        // NaN is no number of halvings: as many as there are (a float-to-int cast of NaN
        // would give 0, and of infinity the largest u32, clamped the same way).
        Attempt::Estimated(err) if err.is_nan() => LEVELS,
        Attempt::Estimated(err) => (err.sqrt().log2().ceil() as u32).clamp(1, LEVELS),
    };
    if level <= shrink || count <= 2 {
        return Decision::GiveUp;
    }
    // The retried step is shorter than the one rejected: at most the largest power of two
    // below `count` (count >= 3 here, so count - 1 >= 2 has a floor(log2)).
    let below_count = 63 - (count - 1).leading_zeros();
    Decision::Reject {
        level: (level - shrink).min(below_count),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FULL: u64 = 1 << LEVELS;

    #[test]
    fn accepts_up_to_the_tolerance_and_rejects_just_above() {
        let level = 10;
        let count = 1 << level;
        assert_eq!(
            decide(level, count, Attempt::Estimated(1.0)),
            Decision::Accept { level }
        );
        assert_eq!(
            decide(level, count, Attempt::Estimated(0.0)),
            Decision::Accept { level: level + 1 }
        );
        // err just above 1: one halving brings it to a quarter.
        assert_eq!(
            decide(level, count, Attempt::Estimated(1.0 + f64::EPSILON)),
            Decision::Reject { level: level - 1 }
        );
    }

    #[test]
    fn grows_only_below_a_quarter_and_only_after_a_full_step() {
        let level = 10;
        let count = 1 << level;
        // err < 1/4: the doubled step's err (x 4) would still be <= 1.
        assert_eq!(
            decide(level, count, Attempt::Estimated(0.2499)),
            Decision::Accept { level: level + 1 }
        );
        assert_eq!(
            decide(level, count, Attempt::Estimated(0.25)),
            Decision::Accept { level }
        );
        // A step cut short by an output point proves nothing about the full step.
        assert_eq!(
            decide(level, count - 2, Attempt::Estimated(0.0)),
            Decision::Accept { level }
        );
        // Never beyond the largest step.
        assert_eq!(
            decide(LEVELS, FULL, Attempt::Estimated(0.0)),
            Decision::Accept { level: LEVELS }
        );
    }

    #[test]
    fn shrinks_by_the_halvings_that_bring_the_error_below_one() {
        let level = 12;
        let count = 1 << level;
        // err in (4^(k-1), 4^k] needs k halvings.
        for (err, k) in [
            (2.0, 1),
            (4.0, 1),
            (4.1, 2),
            (16.0, 2),
            (17.0, 3),
            (1e6, 10),
        ] {
            assert_eq!(
                decide(level, count, Attempt::Estimated(err)),
                Decision::Reject { level: level - k },
                "err {err}"
            );
        }
    }

    #[test]
    fn a_discard_halves_the_step() {
        assert_eq!(
            decide(8, 1 << 8, Attempt::Discarded),
            Decision::Reject { level: 7 }
        );
    }

    #[test]
    fn a_rejected_short_step_is_retried_shorter_than_itself() {
        // A step cut to 6 quanta at level 10 is retried at 4 quanta, not at level 9.
        assert_eq!(
            decide(10, 6, Attempt::Estimated(2.0)),
            Decision::Reject { level: 2 }
        );
        // A power of two is retried at half of it.
        assert_eq!(
            decide(10, 8, Attempt::Discarded),
            Decision::Reject { level: 2 }
        );
    }

    #[test]
    fn gives_up_below_two_quanta() {
        // The smallest step, two quanta, cannot be halved into two whole-quantum halves.
        assert_eq!(decide(1, 2, Attempt::Discarded), Decision::GiveUp);
        assert_eq!(decide(5, 2, Attempt::Estimated(2.0)), Decision::GiveUp);
        // err 65 > 4^3 needs 4 halvings: from level 4 none is left, from level 5 one is.
        assert_eq!(decide(4, 16, Attempt::Estimated(65.0)), Decision::GiveUp);
        assert_eq!(
            decide(5, 32, Attempt::Estimated(65.0)),
            Decision::Reject { level: 1 }
        );
    }

    #[test]
    fn an_infinite_or_nan_error_gives_up() {
        for err in [f64::INFINITY, f64::NAN] {
            assert_eq!(
                decide(LEVELS, FULL, Attempt::Estimated(err)),
                Decision::GiveUp
            );
        }
    }

    #[test]
    fn the_error_norm_is_the_largest_scaled_difference_and_nan_is_infinite() {
        let tol = 0.5;
        // |1 - 3| / (0.5 (1 + 3)) = 1 and |0 + 0.5| / (0.5 (1 + 0.5)) = 2/3: relative to the
        // fine value, plus one.
        let norm = error_norm([(1.0, 3.0), (0.0, -0.5)].into_iter(), tol);
        assert_eq!(norm, 1.0);
        assert_eq!(scaled_error(0.0, -0.5, tol), 2.0 / 3.0);
        assert_eq!(error_norm(std::iter::empty(), tol), 0.0);
        let nan = error_norm([(f64::NAN, 1.0), (0.0, 0.0)].into_iter(), tol);
        assert_eq!(nan, f64::INFINITY);
        let inf = error_norm(
            [(0.0, 0.0), (f64::INFINITY, f64::INFINITY)].into_iter(),
            tol,
        );
        assert_eq!(inf, f64::INFINITY);
    }

    #[test]
    fn steps_are_cut_at_output_points_and_the_stop_and_stay_even() {
        // Level 16 from 0 with rows every 2^16 quanta: the full step.
        assert_eq!(step_quanta(LEVELS, 0, 10 * FULL, FULL), FULL);
        // From 6 quanta before an output point.
        assert_eq!(step_quanta(LEVELS, 3 * FULL - 6, 10 * FULL, FULL), 6);
        // At the stop.
        assert_eq!(step_quanta(LEVELS, 10 * FULL - 4, 10 * FULL, 0), 4);
        // Small levels are not cut.
        assert_eq!(step_quanta(3, 2, 10 * FULL, FULL), 8);
        // Every cut of an even n against grids of 2^16 is even.
        for n in (0..4 * FULL).step_by(2 * 997) {
            for level in 1..=LEVELS {
                assert_eq!(step_quanta(level, n, 4 * FULL, FULL) % 2, 0);
            }
        }
    }
}

//! `Profile::breakpoints_in` (the events of a step) against the count it replaces: the
//! breakpoints `t_k` with `t0 < t_k <= t1`, one by one, for ramps and tables over steps that
//! start and end before, at, between and after the breakpoints.

use ambient_profile::Profile;

/// The plain count: every breakpoint tested.
fn naive(p: &Profile, t0: f64, t1: f64) -> u64 {
    let inside = |t: f64| t > t0 && t <= t1;
    match p {
        Profile::Constant(_) => 0,
        Profile::Ramp { t_start, t_end, .. } => inside(*t_start) as u64 + inside(*t_end) as u64,
        Profile::Steps(p) | Profile::Table(p) => {
            p.iter().filter(|&&(t, _)| inside(t)).count() as u64
        }
    }
}

#[test]
fn breakpoints_are_counted_as_one_by_one() {
    let times = [-5.0, 0.0, 1.0, 2.5, 3.0, 10.0];
    let points: Vec<(f64, f64)> = times.iter().map(|&t| (t, 20.0 + t)).collect();
    let profiles = [
        Profile::Constant(20.0),
        Profile::Ramp {
            t_start: 0.0,
            t_end: 3.0,
            v_start: 0.0,
            v_end: 80.0,
        },
        Profile::Ramp {
            t_start: -5.0,
            t_end: -4.5,
            v_start: 0.0,
            v_end: 80.0,
        },
        Profile::Steps(points.clone()),
        Profile::Table(points.clone()),
        Profile::Table(vec![(1.0, 20.0)]),
    ];
    // Step ends: every breakpoint, its neighbours and points between and beyond them.
    let mut ends = vec![-100.0, 100.0, 0.7, 2.9, 5.0, -4.7];
    for &t in &times {
        ends.extend([t, f64::from_bits(t.to_bits() + 1), t - 1e-9, t + 1e-9]);
    }
    let mut counted = 0;
    for p in &profiles {
        for &t0 in &ends {
            for &t1 in &ends {
                if t1 <= t0 {
                    continue;
                }
                assert_eq!(
                    p.breakpoints_in(t0, t1),
                    naive(p, t0, t1),
                    "{p:?} in ({t0}, {t1}]"
                );
                counted += naive(p, t0, t1);
            }
        }
    }
    // The steps cover breakpoints, not only empty intervals.
    assert!(counted > 1000, "{counted}");
}

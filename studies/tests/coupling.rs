//! The master's coupling error, measured (docs/coupling.md): runs a reduced coupling study
//! through [`thermoreg_studies::coupling`] and checks its typed results.
//!
//! What it runs (about 15 s in release): model B ramp (800 s) with and without feedforward at
//! 2 and 1 ms, Jacobi and Gauss–Seidel, against the monolithic model B (and its perturbed
//! and T_amb-shifted variants); model A over the first 25 s of the ramp at 1, 0.25 and
//! 0.0625 ms against the monolithic model A (at 1 ms also against the T_amb-shifted one); the two-plant
//! system with a closed form (`systems/tests/two-plants.ssd`) at fixed steps and adaptive with
//! tolerances 1e-3, 1e-4, 1e-5.
//!
//! It needs the FMUs: `THERMOREG_FMU_DIR`, else `<cargo target dir>/fmu` (what
//! `cargo run --release -p fmu-build` writes). Without them it fails and says so.

use std::path::{Path, PathBuf};

use thermoreg_studies::coupling::{self, Coupling, CouplingOptions, Part};

fn fmu_dir() -> PathBuf {
    let dir = match std::env::var_os("THERMOREG_FMU_DIR") {
        Some(d) => PathBuf::from(d),
        None => {
            // <target>/<profile>/deps/coupling-HASH -> <target>/fmu
            let exe = std::env::current_exe().expect("the test's own path");
            exe.ancestors()
                .nth(3)
                .map(|t| t.join("fmu"))
                .unwrap_or_else(|| PathBuf::from("target/fmu"))
        }
    };
    for fmu in ["AmbientProfile", "SpikingRegulator", "ThermalPlant"] {
        let path = dir.join(format!("{fmu}.fmu"));
        assert!(
            path.is_file(),
            "{} is missing: build the FMUs first with `cargo run --release -p fmu-build` (same CARGO_TARGET_DIR), or set THERMOREG_FMU_DIR",
            path.display()
        );
    }
    dir
}

fn study() -> Coupling {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let options = CouplingOptions {
        systems: root.join("systems"),
        fmu_dir: Some(fmu_dir()),
        parts: vec![Part::ModelB, Part::ModelA, Part::Known],
        b_steps_ms: vec![2.0, 1.0],
        a_steps_ms: vec![1.0, 0.25, 0.0625],
        a_shifted_ms: vec![1.0],
        a_stop: 25.0,
        tolerances: vec![1e-3, 1e-4, 1e-5],
        k: None,
    };
    coupling::coupling(&options, &mut ()).expect("the coupling study runs")
}

/// The closed form of the two-plant system (independent of the study's own): dT1/dt =
/// a1 (T2 - T1) - g1 V1, dT2/dt = a2 (T1 - T2) - g2 V2 with a = (2, 0.5), g V = (2, -0.5),
/// T(0) = (1, 0), as written in systems/tests/two-plants.ssd.
fn two_plants_exact(t: f64) -> [f64; 2] {
    let (a1, a2, b1, b2) = (2.0, 0.5, -2.0, 0.5);
    let lam: f64 = a1 + a2;
    let d_inf = (b1 - b2) / lam;
    let d = d_inf + (1.0 - d_inf) * (-lam * t).exp();
    let s = a2 * 1.0 + (a2 * b1 + a1 * b2) * t;
    [(s + a1 * d) / lam, (s - a2 * d) / lam]
}

#[test]
fn coupling_error_study() {
    let r = study();

    // --- Model B: statistics at 1 ms within 0.2 degC of the monolithic run -------------
    let b = r.model_b.as_ref().expect("model B part");
    for (case, c) in [("k_tuned", &b.k_tuned), ("no_ff", &b.no_ff)] {
        let at_1ms = c
            .runs
            .iter()
            .find(|row| (row.step_ms - 1.0).abs() < 1e-12)
            .expect("a 1 ms row");
        for (alg, m) in [
            ("jacobi", &at_1ms.runs.jacobi),
            ("gauss-seidel", &at_1ms.runs.gauss_seidel),
        ] {
            let dmean = m.diff_mean_abs_error_30_50;
            let d50 = m.max_abs_diff_50s_means;
            assert!(
                dmean.abs() <= 0.2 && d50 <= 0.2,
                "model B {case} {alg} at 1 ms: mean |T - T_set| differs by {dmean} degC, 50 s means by up to {d50} degC (limit 0.2)"
            );
        }
        // The monolithic reference is the run the paper's study reports (independent check
        // of its plausibility: regulated near T_set with feedforward, far off without).
        let mono = c.monolithic.mean_abs_error_30_50;
        if case == "k_tuned" {
            assert!(mono < 0.5, "monolithic k_tuned mean |T - T_set| = {mono}");
        } else {
            assert!(mono > 2.0, "monolithic no_ff mean |T - T_set| = {mono}");
        }
    }
    // Jacobi delays both couplings by one step (a loop delay of about h); Gauss–Seidel (order
    // ambient -> regulator -> plant) feeds the plant the V_out of the end of the step, a lead
    // of about h/2 that cancels the lag h/2 of the held T: without feedforward its
    // statistics are the closer ones at each step.
    for row in &b.no_ff.runs {
        let j = row.runs.jacobi.max_abs_diff_50s_means;
        let gs = row.runs.gauss_seidel.max_abs_diff_50s_means;
        assert!(
            gs < j,
            "no_ff at {} ms: Gauss–Seidel 50 s means off by {gs}, Jacobi by {j}",
            row.step_ms
        );
        assert_eq!(
            row.runs.gauss_seidel.order,
            ["ambient", "regulator", "plant"]
        );
    }

    // With feedforward (K about 6) the systematic part of the statistics' difference is the
    // held T_amb that the ambient neurons see: the monolithic run with T_amb shifted by the
    // held input's mean lag (Jacobi h/2 late, Gauss–Seidel h/2 early) has the co-simulation's
    // mean |T - T_set| to 0.01 degC (measured: 0.003 or better at 1 and 2 ms), while the
    // unshifted one is 0.02 to 0.05 degC off.
    for row in &b.k_tuned.runs {
        for (alg, m) in [
            ("jacobi", &row.runs.jacobi),
            ("gauss-seidel", &row.runs.gauss_seidel),
        ] {
            let c_s = m
                .shifted_monolithic
                .cosim_minus_shifted_mean_abs_error_30_50;
            assert!(
                c_s.abs() <= 0.01,
                "k_tuned {alg} at {} ms: co-simulation and T_amb-shifted monolithic differ by {c_s} in mean |T - T_set|",
                row.step_ms
            );
        }
    }

    // --- Model A: pointwise convergence over the first 25 s ------------------------------
    let a = r.model_a.as_ref().expect("model A part");
    for (alg, runs) in [
        ("jacobi", &a.runs.jacobi),
        ("gauss-seidel", &a.runs.gauss_seidel),
    ] {
        let e: Vec<f64> = runs.iter().map(|x| x.max_abs_error).collect();
        // 1 -> 0.0625 ms is a factor 16 in h: first order would give 16, ask for 8.
        assert!(
            e[2] < e[0] / 8.0 && e[2] < 0.01,
            "model A {alg}: max |T_cosim - T_mono| over 25 s = {e:?} at 1, 0.25, 0.0625 ms"
        );
    }

    // Jacobi at 1 ms: most of the error is the T_amb held over the step (the ambient
    // neurons drive u_ff, weighted by K): against the monolithic run with T_amb delayed by
    // h/2 the error is less than half of that against the monolithic run.
    let j1 = &a.runs.jacobi[0];
    assert_eq!(j1.step_ms, 1.0);
    let to_mono = j1.max_abs_error_per_window[0];
    let to_shifted = j1
        .vs_shifted_monolithic
        .as_ref()
        .expect("the 1 ms run is also compared with the shifted monolithic run")
        .cosim_vs_shifted_per_window[0];
    assert!(
        to_shifted < 0.5 * to_mono,
        "model A Jacobi 1 ms, 0-25 s: {to_shifted} from the T_amb-shifted monolithic run, {to_mono} from the monolithic run"
    );

    // --- The known case: Jacobi and Gauss–Seidel, explained --------------------------------
    let k = r.known.as_ref().expect("known part");
    // The first-order constants of the final error, from the closed form: Jacobi
    // -a1 a2 / (2 lam) * change of (T1 + T2), Gauss–Seidel +a1 a2 / (2 lam) * change of
    // (T1 - T2) (the neutral mode a2 T1 + a1 T2 keeps each step's error).
    let (a1, a2): (f64, f64) = (2.0, 0.5);
    let lam = a1 + a2;
    let end = two_plants_exact(4.0);
    let c_j = -a1 * a2 / (2.0 * lam) * ((end[0] + end[1]) - 1.0);
    let c_gs = a1 * a2 / (2.0 * lam) * ((end[0] - end[1]) - 1.0);
    assert!((c_j - 0.24).abs() < 1e-3 && (c_gs + 0.4).abs() < 1e-3);
    for row in &k.fixed {
        let h = row.step_s;
        for (alg, m, c) in [
            ("jacobi", &row.runs.jacobi, c_j),
            ("gauss-seidel", &row.runs.gauss_seidel, c_gs),
        ] {
            // The master implements exactly the documented discrete map.
            let map = m.max_abs_diff_to_discrete_map;
            assert!(map <= 1e-12, "{alg} h = {h}: {map} off the discrete map");
            if h <= 0.02 {
                for e in m.end_error_over_h {
                    // O(h) relative corrections: 0.5% at h = 0.02 measured, 1% allowed.
                    assert!(
                        (e - c).abs() <= 0.01 * c.abs(),
                        "{alg} h = {h}: final error / h = {e}, first-order prediction {c}"
                    );
                }
            }
        }
    }
    // Adaptive: the tolerance bounds each step's local error, as in ODE solvers (the global
    // error is measured and reported, not controlled): every accepted step's local error
    // (against the closed form from the step's start) within the tolerance; more steps for
    // tighter tolerances; global error falling.
    assert_eq!(k.adaptive.len(), 3);
    let mut prev: Option<(u64, f64)> = None;
    for a in &k.adaptive {
        let tol = a.tolerance;
        let local = a.max_local_error_scaled;
        assert!(
            local <= tol,
            "tolerance {tol}: a step's local error is {local}"
        );
        let (steps, global) = (a.accepted_steps, a.max_abs_error);
        if let Some((s0, g0)) = prev {
            assert!(steps > s0 && global < g0, "tolerance {tol}: {a:?}");
        }
        prev = Some((steps, global));
    }
}

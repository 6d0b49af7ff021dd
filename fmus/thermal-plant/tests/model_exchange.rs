//! ThermalPlant through its Model Exchange functions: the ME state machine of fmi2-export, and
//! the flow map integrated by the reference importer of `fmi2_export::testing_me` (RK4)
//! against the exact solution of eq. 1 with the inputs held.

use fmi2_export::fmi2::fmi2Status;
use fmi2_export::testing::Recorder;
use fmi2_export::testing_me::{self, Me};
use fmi2_export::{fmu_api, fmu_me_api};
use thermal_plant::{vr, ThermalPlant};

const OK: fmi2Status = fmi2Status::fmi2OK;

#[test]
fn model_exchange_state_machine_refuses_every_illegal_call() {
    testing_me::check_state_machine::<ThermalPlant>(
        &fmu_api!(thermal_plant),
        &fmu_me_api!(thermal_plant),
    );
}

#[test]
fn rk4_through_the_me_functions_matches_the_exact_solution() {
    let api = fmu_api!(thermal_plant);
    let me = fmu_me_api!(thermal_plant);
    let guid = fmi2_export::description::guid::<ThermalPlant>().expect("guid");
    let rec = Recorder::new();
    let s = testing_me::instantiate(&api, "plant", &guid, &rec, false).expect("instantiate");
    let m = Me { me: &me, s: &s };
    let (alpha, gain, t_start, t_amb, v_out) = (2.0, 2.0, 30.0, 20.0, 1.5);
    assert_eq!(s.set_real(vr::T_START, t_start), OK);
    assert_eq!(s.init(0.0), OK);
    assert_eq!(s.set_real(vr::T_AMB, t_amb), OK);
    assert_eq!(s.set_real(vr::V_OUT, v_out), OK);
    let info = m.event_iteration().expect("event iteration");
    assert_eq!(info.nextEventTimeDefined, 0, "no time events");
    assert_eq!(m.nominals(1), Ok(vec![10.0]));
    // der(T) by value reference is the derivative fmi2GetDerivatives returns.
    assert_eq!(
        s.get_real(vr::DER_T).map(f64::to_bits),
        m.derivatives(1).map(|d| d[0].to_bits())
    );
    let h = 1e-2;
    let run = testing_me::simulate(&m, 1, 0, 0.0, 5.0, h, 1e-12).expect("simulate");
    assert!(run.events.is_empty());
    // RK4's global error on y' = -alpha (y - y_eq): the per-step amplification differs from
    // exp(-alpha h) by (alpha h)^5 / 120, so the error stays below
    // |T0 - T_eq| (alpha h)^5 / 120 * (number of steps) = 11.5 * 3.2e-9 / 120 * 500 = 1.5e-7.
    let t_eq = t_amb - gain * v_out / alpha;
    let bound = (t_start - t_eq).abs() * (alpha * h).powi(5) / 120.0 * 500.0;
    let worst = run
        .time
        .iter()
        .zip(&run.states)
        .map(|(&t, x)| (x[0] - (t_eq + (t_start - t_eq) * (-alpha * t).exp())).abs())
        .fold(0.0, f64::max);
    assert!(worst <= bound, "worst error {worst:e} > bound {bound:e}");
    assert!(worst > 0.0);
    assert_eq!(
        s.get_real(vr::T).map(f64::to_bits),
        Ok(run.states[run.states.len() - 1][0].to_bits())
    );
}

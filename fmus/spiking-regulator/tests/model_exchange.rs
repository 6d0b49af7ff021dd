//! SpikingRegulator (model B) through its Model Exchange functions, integrated by the
//! reference importer of `fmi2_export::testing_me` (RK4, events located by bisection), against
//! the Co-Simulation interface of the same binary (the exact engine), inputs held.

use fmi2_export::fmi2::fmi2Status;
use fmi2_export::testing::{Recorder, Slave};
use fmi2_export::testing_me::{self, Me};
use fmi2_export::{fmu_api, fmu_me_api};
use spiking_regulator::{vr, SpikingRegulator, MODEL_B};

const OK: fmi2Status = fmi2Status::fmi2OK;

fn configure(s: &Slave) {
    assert_eq!(s.set_integer(vr::MODEL, MODEL_B), OK);
    assert_eq!(s.set_boolean(vr::FEEDFORWARD, true), OK);
    assert_eq!(s.set_real(vr::T_CORE, 38.0), OK);
    assert_eq!(s.set_real(vr::T_AMB, 20.0), OK);
}

#[test]
fn rk4_with_event_location_reproduces_the_exact_engine() {
    let api = fmu_api!(spiking_regulator);
    let me = fmu_me_api!(spiking_regulator);
    let guid = fmi2_export::description::guid::<SpikingRegulator>().expect("guid");
    let rec = Recorder::new();
    let stop = 0.5;
    let counters: Vec<u32> = (0..4).map(|i| vr::SPIKES1 + i).collect();
    let rates: Vec<u32> = (0..4).map(|i| vr::F1 + i).collect();

    let cs = Slave::instantiate(&api, "cs", &guid, &rec, false).expect("CS");
    configure(&cs);
    assert_eq!(cs.init(0.0), OK);
    assert_eq!(cs.do_step(0.0, stop), OK);

    let s = testing_me::instantiate(&api, "me", &guid, &rec, false).expect("ME");
    configure(&s);
    assert_eq!(s.init(0.0), OK);
    let m = Me { me: &me, s: &s };
    m.event_iteration().expect("initial event iteration");
    let event_tolerance = 1e-13;
    let run = testing_me::simulate(&m, 7, 4, 0.0, stop, 1e-4, event_tolerance).expect("run");

    let n_cs = cs.get_integers(&counters).expect("CS counters");
    let n_me = s.get_integers(&counters).expect("ME counters");
    assert_eq!(n_me, n_cs);
    assert!(n_cs.iter().all(|&n| n > 5), "{n_cs:?}");
    // Every located event was a spike of at least one neuron.
    let total: i32 = n_me.iter().sum();
    assert!(run.events.len() as i32 <= total && !run.events.is_empty());
    // In model B a neuron charges at the constant rate I_FET / C_i between spikes (its output
    // switch is off), so V_i is linear in t and RK4 integrates it exactly: a spike time is
    // off by at most the bisection tolerance, an interval by twice that, and f_i = 1/interval
    // by 2 tol f_i^2 (plus rounding).
    let f_cs = cs.get_reals(&rates).expect("CS rates");
    let f_me = s.get_reals(&rates).expect("ME rates");
    for i in 0..4 {
        let bound = 2.0 * event_tolerance * f_cs[i] * f_cs[i] + 1e-12 * f_cs[i];
        assert!(
            (f_me[i] - f_cs[i]).abs() <= bound,
            "f{}: ME {} CS {} (bound {bound:e})",
            i + 1,
            f_me[i],
            f_cs[i]
        );
    }
}

//! SpikingRegulator (models A and B) through its Model Exchange functions, integrated by the
//! reference importer of `fmi2_export::testing_me` (RK4, events located by bisection), against
//! the Co-Simulation interface of the same binary (the exact engine), inputs held; the input
//! range under Model Exchange; the switches of model A in a saved and serialized FMU state.

use fmi2_export::fmi2::fmi2Status;
use fmi2_export::testing::{Recorder, Slave};
use fmi2_export::testing_me::{self, Me};
use fmi2_export::{fmu_api, fmu_me_api};
use spiking_regulator::{vr, SpikingRegulator, MODEL_A, MODEL_B};
use thermoreg::circuit;
use thermoreg::params::{self, RegulatorParams};

const OK: fmi2Status = fmi2Status::fmi2OK;
const ERROR: fmi2Status = fmi2Status::fmi2Error;
/// States and event indicators of the regulator's Model Exchange interface.
const NX: usize = 7;
const NI: usize = 8;

fn configure(s: &Slave, model: i32, t_core: f64) {
    assert_eq!(s.set_integer(vr::MODEL, model), OK);
    assert_eq!(s.set_boolean(vr::FEEDFORWARD, true), OK);
    assert_eq!(s.set_real(vr::T_CORE, t_core), OK);
    assert_eq!(s.set_real(vr::T_AMB, 20.0), OK);
}

fn guid() -> String {
    fmi2_export::description::guid::<SpikingRegulator>().expect("guid")
}

/// What both runs report at the end: spike counts and rates.
struct Outcome {
    counts: Vec<i32>,
    rates: Vec<f64>,
    events: usize,
}

/// The CS FMU (exact engine) and the ME FMU under RK4 with step `h`, both to `stop`.
fn both(model: i32, t_core: f64, stop: f64, h: f64, event_tolerance: f64) -> (Outcome, Outcome) {
    let api = fmu_api!(spiking_regulator);
    let me = fmu_me_api!(spiking_regulator);
    let rec = Recorder::new();
    let counters: Vec<u32> = (0..4).map(|i| vr::SPIKES1 + i).collect();
    let rates: Vec<u32> = (0..4).map(|i| vr::F1 + i).collect();

    let cs = Slave::instantiate(&api, "cs", &guid(), &rec, false).expect("CS");
    configure(&cs, model, t_core);
    assert_eq!(cs.init(0.0), OK);
    assert_eq!(cs.do_step(0.0, stop), OK);

    let s = testing_me::instantiate(&api, "me", &guid(), &rec, false).expect("ME");
    configure(&s, model, t_core);
    assert_eq!(s.init(0.0), OK);
    let m = Me { me: &me, s: &s };
    m.event_iteration().expect("initial event iteration");
    let run = testing_me::simulate(&m, NX, NI, 0.0, stop, h, event_tolerance).expect("run");
    let outcome = |s: &Slave, events| Outcome {
        counts: s.get_integers(&counters).expect("counters"),
        rates: s.get_reals(&rates).expect("rates"),
        events,
    };
    (outcome(&cs, 0), outcome(&s, run.events.len()))
}

#[test]
fn model_b_under_rk4_with_event_location_reproduces_the_exact_engine() {
    let event_tolerance = 1e-13;
    let (cs, me) = both(MODEL_B, 38.0, 0.5, 1e-4, event_tolerance);
    assert_eq!(me.counts, cs.counts);
    assert!(cs.counts.iter().all(|&n| n > 5), "{:?}", cs.counts);
    // Every located event was a spike of at least one neuron.
    let total: i32 = me.counts.iter().sum();
    assert!(me.events as i32 <= total && me.events > 0);
    // In model B a neuron charges at the constant rate I_FET / C_i between spikes (its output
    // switch is off), so V_i is linear in t and RK4 integrates it exactly: a spike time is
    // off by at most the bisection tolerance, an interval by twice that, and f_i = 1/interval
    // by 2 tol f_i^2 (plus rounding).
    for i in 0..4 {
        let f = cs.rates[i];
        let bound = 2.0 * event_tolerance * f * f + 1e-12 * f;
        let error = (me.rates[i] - f).abs();
        assert!(
            error <= bound,
            "f{}: ME {} CS {f} (bound {bound:e})",
            i + 1,
            me.rates[i]
        );
    }
}

/// Model A: every spike is two events (the discharge starts at V_on: S_out and S_b on; it ends
/// at V_off: both off), and between them the neuron follows eq. neuron with the switch.
#[test]
fn model_a_under_rk4_with_event_location_reproduces_the_exact_engine() {
    let (h, event_tolerance, stop) = (1e-5, 1e-13, 0.5);
    let p = RegulatorParams {
        feedforward: true,
        ..RegulatorParams::default()
    };
    for t_core in [36.0, 39.84, 42.0] {
        let (cs, me) = both(MODEL_A, t_core, stop, h, event_tolerance);
        assert_eq!(me.counts, cs.counts, "T_core = {t_core}");
        assert!(cs.counts.iter().all(|&n| n > 5), "{:?}", cs.counts);
        // Two events per spike, except a discharge still running at `stop` (one per neuron).
        let total: usize = me.counts.iter().map(|&n| n as usize).sum();
        assert!(
            me.events <= 2 * total && me.events + 4 >= 2 * total,
            "{} events",
            me.events
        );
        // Error of one cycle. Charging (S_out = 0) has a constant slope I_FET / C_i: RK4 is
        // exact there. The discharge (S_out = 1) is x' = -x / tc for x = V_i - V_inf,
        // tc = R5 C_i: RK4's step multiplies x by R(z) = 1 - z + z^2/2 - z^3/6 + z^4/24,
        // z = h / tc, instead of exp(-z), so after n steps x is off by at most n eps
        // relative (eps = |R(z) exp(z) - 1|), and the end of the discharge (x reaches
        // V_off - V_inf, slope -x / tc) moves by n eps tc. Each event adds at most the
        // bisection tolerance. An interval is off by at most that per cycle, f_i = 1/interval
        // by f_i^2 times it.
        let i_fet = circuit::charge_currents(&p, t_core, 20.0);
        for (i, &i_fet) in i_fet.iter().enumerate() {
            let (v_inf, tc) = circuit::neuron::discharge_target(&p, i, i_fet);
            let z = h / tc;
            let r = 1.0 - z + z * z / 2.0 - z.powi(3) / 6.0 + z.powi(4) / 24.0;
            let eps = (r * z.exp() - 1.0).abs();
            let steps = (circuit::neuron::discharge_time_a(&p, i, i_fet) / h).ceil() + 1.0;
            let cycle = steps * eps * tc + 2.0 * event_tolerance;
            let f = cs.rates[i];
            let bound = 2.0 * cycle * f * f + 1e-12 * f;
            let error = (me.rates[i] - f).abs();
            println!(
                "T_core {t_core}: f{} ME {} CS {f} Hz, |error| {error:.2e} Hz, bound {bound:.2e} \
                 (z = {z:.3}, V_inf = {v_inf:.3} V)",
                i + 1,
                me.rates[i]
            );
            assert!(
                error <= bound,
                "f{}: ME {} CS {f} (bound {bound:e})",
                i + 1,
                me.rates[i]
            );
        }
    }
}

/// The event indicators of model A are minus its guards: they change sign exactly where
/// `src/hybrid` would jump, and they are positive again after the jump.
#[test]
fn model_a_indicators_follow_the_switches() {
    let api = fmu_api!(spiking_regulator);
    let me = fmu_me_api!(spiking_regulator);
    let rec = Recorder::new();
    let s = testing_me::instantiate(&api, "me", &guid(), &rec, false).expect("ME");
    configure(&s, MODEL_A, 38.0);
    assert_eq!(s.init(0.0), OK);
    let m = Me { me: &me, s: &s };
    let p = RegulatorParams::default();
    let info = m.event_iteration().expect("initial event iteration");
    assert_eq!(info.valuesOfContinuousStatesChanged, 0);
    // The initial state (V_i = V_off, switches off) is in the flow set.
    let z = m.indicators(NI).expect("z");
    let expected = [p.v_on - p.v_off; 4]
        .into_iter()
        .chain([p.v_switch; 4])
        .collect::<Vec<_>>();
    assert_eq!(z, expected);
    assert_eq!(m.enter_continuous_time_mode(), OK);
    // Neuron 2 at exactly V_on: its guard holds (z = 0), so the event iteration turns S_2,out
    // on and then S_2,b (V_2,out = V_on > V_switch): one spike, no state jumps.
    let mut x = m.states(NX).expect("x");
    x[1] = p.v_on;
    assert_eq!(m.set_time(0.01), OK);
    assert_eq!(m.set_states(&x), OK);
    let z = m.indicators(NI).expect("z");
    assert_eq!(z[1], 0.0);
    let der_before = m.derivatives(NX).expect("dx");
    assert_eq!(m.enter_event_mode(), OK);
    let info = m.event_iteration().expect("event");
    assert_eq!(info.newDiscreteStatesNeeded, 0);
    assert_eq!(
        info.valuesOfContinuousStatesChanged, 0,
        "model A jumps only switches"
    );
    assert_eq!(m.states(NX).expect("x"), x);
    assert_eq!(s.get_integers(&[vr::SPIKES1 + 1]), Ok(vec![1]));
    let z = m.indicators(NI).expect("z");
    assert_eq!(
        z[1],
        p.v_on - p.v_off,
        "now V_2 - V_off: the discharge ends at V_off"
    );
    assert_eq!(z[5], p.v_on - p.v_switch, "now V_2,out - V_switch");
    // The discharge through R5 (eq. neuron with S_out = 1) and the buffer switch (eq.
    // bufferfb) are in the flow now.
    let der = m.derivatives(NX).expect("dx");
    let r5 = p.r[4];
    assert!(
        (der[1] - (der_before[1] - p.v_on / (r5 * p.c[1]))).abs() <= 1e-9 * der[1].abs(),
        "{der:?}"
    );
    assert_ne!(der[4], der_before[4]);
    // V_2 down to V_off: both switches turn off, and it is not a second spike.
    x[1] = p.v_off;
    assert_eq!(m.enter_continuous_time_mode(), OK);
    assert_eq!(m.set_time(0.0101), OK);
    assert_eq!(m.set_states(&x), OK);
    assert_eq!(m.indicators(NI).expect("z")[1], 0.0);
    assert_eq!(m.enter_event_mode(), OK);
    m.event_iteration().expect("event");
    assert_eq!(m.indicators(NI).expect("z"), expected);
    assert_eq!(s.get_integers(&[vr::SPIKES1 + 1]), Ok(vec![1]));
    assert_eq!(m.derivatives(NX).expect("dx"), der_before);
}

/// Continuous-time mode, the states `x` at time `t`, then event mode and its iteration.
fn jump_to(m: &Me, x: &[f64], t: f64) {
    assert_eq!(m.enter_continuous_time_mode(), OK);
    assert_eq!(m.set_time(t), OK);
    assert_eq!(m.set_states(x), OK);
    assert_eq!(m.enter_event_mode(), OK);
    m.event_iteration().expect("event iteration");
}

/// An FMU state of model A saved mid-discharge carries the switches: restored (directly and
/// serialized), the derivatives and indicators are those of the discharging neuron. A state
/// whose switches model A cannot reach is refused.
#[test]
fn model_a_switches_survive_saved_and_serialized_states() {
    let api = fmu_api!(spiking_regulator);
    let me = fmu_me_api!(spiking_regulator);
    let rec = Recorder::new();
    let s = testing_me::instantiate(&api, "me", &guid(), &rec, false).expect("ME");
    configure(&s, MODEL_A, 38.0);
    assert_eq!(s.init(0.0), OK);
    let m = Me { me: &me, s: &s };
    m.event_iteration().expect("initial event iteration");
    let p = RegulatorParams::default();
    let mut x = m.states(NX).expect("x");
    x[0] = p.v_on;
    jump_to(&m, &x, 0.01);
    let (der, z) = (m.derivatives(NX).expect("dx"), m.indicators(NI).expect("z"));
    let saved = s.get_state().expect("fmi2GetFMUstate");
    let bytes = s.serialize(saved).expect("serialize");
    // Back to the charging state, then restore.
    x[0] = p.v_off;
    jump_to(&m, &x, 0.02);
    assert_ne!(m.derivatives(NX).expect("dx"), der);
    assert_eq!(s.set_state(saved), OK);
    assert_eq!(m.derivatives(NX).expect("dx"), der);
    assert_eq!(m.indicators(NI).expect("z"), z);
    let other = testing_me::instantiate(&api, "other", &guid(), &rec, false).expect("ME");
    let restored = other.deserialize(&bytes).expect("deserialize");
    assert_eq!(other.set_state(restored), OK);
    let m2 = Me { me: &me, s: &other };
    assert_eq!(m2.derivatives(NX).expect("dx"), der);
    assert_eq!(m2.indicators(NI).expect("z"), z);
    assert_eq!(other.get_integers(&[vr::SPIKES1]), Ok(vec![1]));
    assert_eq!(other.free_state(restored), OK);
    assert_eq!(s.free_state(saved), OK);
}

/// In Model Exchange there is no step at which to check the inputs: `fmi2SetReal` refuses an
/// out-of-range `T_core` or `T_amb` with Co-Simulation's message, and the model keeps the
/// value it had.
#[test]
fn model_exchange_refuses_out_of_range_inputs_at_fmi2_set_real() {
    let api = fmu_api!(spiking_regulator);
    let me = fmu_me_api!(spiking_regulator);
    let rec = Recorder::new();
    let range = params::SENSED_TEMPERATURE;
    for (name, input) in [("T_core", vr::T_CORE), ("T_amb", vr::T_AMB)] {
        let inside = range.ends();
        let refused = range
            .beyond()
            .into_iter()
            .chain(fmi2_export::testing::FAR_OUTSIDE)
            .chain(fmi2_export::testing::NOT_FINITE);
        for model in [MODEL_A, MODEL_B] {
            let s = testing_me::instantiate(&api, "me", &guid(), &rec, false).expect("ME");
            configure(&s, model, 38.0);
            assert_eq!(s.init(0.0), OK);
            let m = Me { me: &me, s: &s };
            m.event_iteration().expect("initial event iteration");
            assert_eq!(m.enter_continuous_time_mode(), OK);
            for x in inside {
                assert_eq!(s.set_real(input, x), OK, "{name} = {x}");
            }
            let saved = s.get_state().expect("state");
            for x in refused.clone() {
                let before = s.get_real(input).expect("input");
                assert_eq!(s.set_real(input, x), ERROR, "{name} = {x}");
                let message = range.check_input(name, x).unwrap_err();
                rec.expect_error(&["fmi2SetReal", &message]);
                assert_eq!(s.get_real(input).map(f64::to_bits), Ok(before.to_bits()));
                assert_eq!(s.set_state(saved), OK);
            }
            assert_eq!(s.free_state(saved), OK);
        }
    }
}

/// An out-of-range input set during initialization is refused by fmi2ExitInitializationMode,
/// with Co-Simulation's message (Model Exchange has no step to check it at); right after a
/// successful exit, in eventMode and before any other Model Exchange call, fmi2SetReal
/// refuses one, so fmi2GetDerivatives never computes with it.
#[test]
fn an_input_out_of_range_is_refused_from_the_exit_of_initialization_on() {
    let api = fmu_api!(spiking_regulator);
    let rec = Recorder::new();
    let s = testing_me::instantiate(&api, "me", &guid(), &rec, false).expect("ME");
    configure(&s, MODEL_A, 38.0);
    assert_eq!(s.set_real(vr::T_AMB, 200.0), OK);
    assert_eq!(s.init(0.0), ERROR);
    let message = params::SENSED_TEMPERATURE
        .check_input("T_amb", 200.0)
        .unwrap_err();
    rec.expect_error(&["fmi2ExitInitializationMode", &message]);

    let s = testing_me::instantiate(&api, "me", &guid(), &rec, false).expect("ME");
    configure(&s, MODEL_A, 38.0);
    assert_eq!(s.init(0.0), OK);
    assert_eq!(s.set_real(vr::T_CORE, f64::NAN), ERROR);
    let message = params::SENSED_TEMPERATURE
        .check_input("T_core", f64::NAN)
        .unwrap_err();
    rec.expect_error(&["fmi2SetReal", &message]);
    assert_eq!(s.get_real(vr::T_CORE), Ok(38.0));
}

/// A serialized state whose switches neither model can reach (checked as the rules of
/// fmi2ExitInitializationMode are, `Model::validate`) is refused with a message naming the
/// neuron and the reason; the untouched state is accepted.
#[test]
fn a_restored_state_with_unreachable_switches_is_refused() {
    use fmi2_export::state;
    let api = fmu_api!(spiking_regulator);
    let me = fmu_me_api!(spiking_regulator);
    let rec = Recorder::new();
    let guid = guid();
    type Corruption = fn(&mut thermoreg::state::RegulatorState);
    let both = |s: &mut thermoreg::state::RegulatorState| {
        s.s_out[2] = true;
        s.s_b[2] = true;
    };
    let cases: [(i32, bool, Corruption, &str); 3] = [
        (
            MODEL_B,
            true,
            |s| s.s_out[0] = true,
            "neuron 1: S_out = true, S_b = false: model B",
        ),
        (
            MODEL_A,
            true,
            |s| s.s_b[1] = true,
            "neuron 2: S_out = false, S_b = true: model A",
        ),
        (
            MODEL_A,
            false,
            both,
            "neuron 3: S_out = true, S_b = true: the neuron is absent",
        ),
    ];
    for (model, feedforward, corrupt, message) in cases {
        let s = testing_me::instantiate(&api, "me", &guid, &rec, false).expect("ME");
        configure(&s, model, 38.0);
        assert_eq!(s.set_boolean(vr::FEEDFORWARD, feedforward), OK);
        assert_eq!(s.init(0.0), OK);
        let m = Me { me: &me, s: &s };
        m.event_iteration().expect("initial event iteration");
        let saved = s.get_state().expect("state");
        let bytes = s.serialize(saved).expect("serialize");
        assert_eq!(s.free_state(saved), OK);
        let restored = s.deserialize(&bytes).expect("the untouched state");
        assert_eq!(s.free_state(restored), OK);
        let mut snapshot = state::deserialize::<SpikingRegulator>(&bytes, &guid).expect("decode");
        let engine = snapshot.model.engine().expect("initialized");
        let mut regulator = *engine.state();
        corrupt(&mut regulator);
        snapshot
            .model
            .set_engine_state(0.0, regulator)
            .expect("initialized");
        let bad = state::serialize(&snapshot, &guid).expect("encode");
        assert_eq!(s.deserialize(&bad).err(), Some(ERROR), "{message}");
        rec.expect_error(&["fmi2DeSerializeFMUstate", message]);
    }
}

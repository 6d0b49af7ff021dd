//! The FMI 2.0 conformance checks of fmi2-export, run on PeltierPlant through its C functions.

use fmi2_export::fmi2::fmi2Status::fmi2OK;
use fmi2_export::testing::{self, Slave};
use fmi2_export::{fmu_api, Model};
use peltier_plant::{vr, PeltierPlant};

fn init(s: &Slave) {
    assert_eq!(s.init(0.0), fmi2OK);
}

#[test]
fn state_machine_refuses_every_illegal_call() {
    testing::check_state_machine::<PeltierPlant>(&fmu_api!(peltier_plant));
}

#[test]
fn saved_and_serialized_states_continue_bit_for_bit() {
    // Inputs change every step (both signs of the current, across the voltage limit), so the
    // continuation depends on both restored temperatures.
    let drive = |s: &Slave, k: usize| {
        assert_eq!(s.set_real(vr::V_OUT, 15.0 * (0.3 * k as f64).sin()), fmi2OK);
        assert_eq!(
            s.set_real(vr::T_AMB, 40.0 + 20.0 * (0.1 * k as f64).cos()),
            fmi2OK
        );
    };
    testing::check_state_round_trip::<PeltierPlant>(
        &fmu_api!(peltier_plant),
        init,
        drive,
        1e-2,
        50,
    );
}

#[test]
fn instances_on_threads_do_not_interfere() {
    let prepare = |s: &Slave, id: usize| {
        assert_eq!(s.set_real(vr::T_START, 20.0 + id as f64), fmi2OK);
        assert_eq!(s.set_real(vr::C_HS, 10.0 + id as f64), fmi2OK);
        init(s);
    };
    let drive = |s: &Slave, id: usize, k: usize| {
        let v = 5.0 * ((id + k) as f64 * 0.1).cos();
        assert_eq!(s.set_real(vr::V_OUT, v), fmi2OK);
    };
    testing::check_threads::<PeltierPlant>(&fmu_api!(peltier_plant), 4, prepare, drive, 1e-3, 2000);
}

#[test]
fn model_description_file_is_up_to_date() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../modelDescription/PeltierPlant.xml");
    testing::check_model_description_file::<PeltierPlant>(&path);
    // The binary's own copy (what fmu-build packages) is the same text.
    let api = fmu_api!(peltier_plant);
    let n = unsafe { (api.model_description)(std::ptr::null_mut(), 0) };
    let mut buf = vec![0u8; n + 1];
    unsafe { (api.model_description)(buf.as_mut_ptr() as *mut std::os::raw::c_char, buf.len()) };
    buf.truncate(n);
    assert_eq!(
        String::from_utf8(buf).ok(),
        fmi2_export::description::model_description::<PeltierPlant>().ok()
    );
    assert_eq!(PeltierPlant::MODEL_IDENTIFIER, "PeltierPlant");
}

#[test]
fn interface_matches_thermal_plant() {
    // DESIGN.md 5: another plant must take ThermalPlant's place unchanged. The regulator
    // connects to V_out (input, V), T_amb (input, degC) and T (output, degC).
    use fmi2_export::Causality;
    for (name, causality, unit) in [
        ("V_out", Causality::Input, "V"),
        ("T_amb", Causality::Input, "degC"),
        ("T", Causality::Output, "degC"),
    ] {
        let v = PeltierPlant::VARIABLES
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("no variable {name}"));
        assert_eq!((v.causality, v.unit), (causality, Some(unit)), "{name}");
    }
    // T is a state: no direct feedthrough, so Gauss-Seidel may step the plant in any order.
    let t = PeltierPlant::VARIABLES.iter().find(|v| v.name == "T");
    assert_eq!(
        t.map(|v| v.dependencies),
        Some(fmi2_export::Dependencies::On(&[]))
    );
}

#[test]
fn model_exchange_state_machine_refuses_every_illegal_call() {
    fmi2_export::testing_me::check_state_machine::<peltier_plant::PeltierPlant>(
        &fmi2_export::fmu_api!(peltier_plant),
        &fmi2_export::fmu_me_api!(peltier_plant),
    );
}

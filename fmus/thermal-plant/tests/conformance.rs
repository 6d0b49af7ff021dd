//! The FMI 2.0 conformance checks of fmi2-export, run on ThermalPlant through its C functions.

use fmi2_export::testing::{self, Slave};
use fmi2_export::{fmu_api, Model};
use thermal_plant::{vr, ThermalPlant};

fn init(s: &Slave) {
    assert_eq!(s.init(0.0), fmi2_export::fmi2::fmi2Status::fmi2OK);
}

#[test]
fn state_machine_refuses_every_illegal_call() {
    testing::check_state_machine::<ThermalPlant>(&fmu_api!(thermal_plant));
}

#[test]
fn saved_and_serialized_states_continue_bit_for_bit() {
    // Inputs change every step, so the continuation depends on the restored T.
    let drive = |s: &Slave, k: usize| {
        assert_eq!(
            s.set_real(vr::V_OUT, 0.3 + 0.01 * k as f64),
            fmi2_export::fmi2::fmi2Status::fmi2OK
        );
        assert_eq!(
            s.set_real(vr::T_AMB, 20.0 + (k as f64).sin()),
            fmi2_export::fmi2::fmi2Status::fmi2OK
        );
    };
    testing::check_state_round_trip::<ThermalPlant>(
        &fmu_api!(thermal_plant),
        init,
        drive,
        1e-2,
        50,
    );
}

#[test]
fn instances_on_threads_do_not_interfere() {
    let prepare = |s: &Slave, id: usize| {
        assert_eq!(
            s.set_real(vr::T_START, 20.0 + id as f64),
            fmi2_export::fmi2::fmi2Status::fmi2OK
        );
        init(s);
    };
    let drive = |s: &Slave, id: usize, k: usize| {
        let v = 0.5 * ((id + k) as f64 * 0.1).cos();
        assert_eq!(
            s.set_real(vr::V_OUT, v),
            fmi2_export::fmi2::fmi2Status::fmi2OK
        );
    };
    testing::check_threads::<ThermalPlant>(&fmu_api!(thermal_plant), 4, prepare, drive, 1e-3, 2000);
}

#[test]
fn model_description_file_is_up_to_date() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../modelDescription/ThermalPlant.xml");
    testing::check_model_description_file::<ThermalPlant>(&path);
    // The binary's own copy (what fmu-build packages) is the same text.
    let api = fmu_api!(thermal_plant);
    let n = unsafe { (api.model_description)(std::ptr::null_mut(), 0) };
    let mut buf = vec![0u8; n + 1];
    unsafe { (api.model_description)(buf.as_mut_ptr() as *mut std::os::raw::c_char, buf.len()) };
    buf.truncate(n);
    assert_eq!(
        String::from_utf8(buf).ok(),
        fmi2_export::description::model_description::<ThermalPlant>().ok()
    );
    assert_eq!(ThermalPlant::MODEL_IDENTIFIER, "ThermalPlant");
}

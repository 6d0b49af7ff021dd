#[test]
fn model_exchange_state_machine_refuses_every_illegal_call() {
    fmi2_export::testing_me::check_state_machine::<ambient_profile::AmbientProfile>(
        &fmi2_export::fmu_api!(ambient_profile),
        &fmi2_export::fmu_me_api!(ambient_profile),
    );
}

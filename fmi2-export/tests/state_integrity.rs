//! Serialized FMU states are checked before they are trusted: the digest refuses every
//! corruption, truncation and extension; a state that passes it is then checked like a fresh
//! one (machine state, times, and the model's own rules past initialization).

use fmi2_export::fmi2::fmi2Status::{fmi2Error, fmi2OK};
use fmi2_export::machine::MachineState;
use fmi2_export::state::{self, Snapshot, DIGEST_LEN, FORMAT_VERSION, MAGIC};
use fmi2_export::testing::{self, Recorder, Slave};
use fmi2_export::{description, fmu_api, real, Model, StepError, StepReport, Value, Variable};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// y' = p, with a parameter that must be positive.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Gauge {
    p: f64,
    y: f64,
}

impl Model for Gauge {
    const MODEL_IDENTIFIER: &'static str = "Gauge";
    const DESCRIPTION: &'static str = "gauge";
    const VARIABLES: &'static [Variable<Self>] = &[
        Variable::output("y", 0, Value::real(|m: &Gauge| m.y)),
        Variable::parameter("p", 1, real!(Gauge, |m| m.p)),
    ];
    fn instantiate() -> Self {
        Self { p: 1.0, y: 0.0 }
    }
    fn exit_initialization_mode(&mut self, _: f64) -> Result<(), String> {
        if self.p > 0.0 {
            Ok(())
        } else {
            Err(format!(
                "invalid parameter `p` = {}: must be positive",
                self.p
            ))
        }
    }
    fn do_step(&mut self, _t: f64, h: f64) -> Result<StepReport, StepError> {
        self.y += self.p * h;
        Ok(StepReport::default())
    }
}

fmi2_export::export_fmu!(Gauge);

fn guid() -> String {
    description::guid::<Gauge>().expect("guid")
}

fn snapshot(machine: MachineState, p: f64) -> Snapshot<Gauge> {
    Snapshot {
        machine,
        time: 1.0,
        start_time: 0.0,
        stop_time: None,
        last_successful_time: 1.0,
        model: Gauge { p, y: 1.0 },
    }
}

/// The layout of state.rs, written out here independently: header, payload, digest.
fn frame(version: u32, guid: &str, payload: &[u8]) -> Vec<u8> {
    let mut out = MAGIC.to_vec();
    out.extend_from_slice(&version.to_le_bytes());
    out.push(guid.len() as u8);
    out.extend_from_slice(guid.as_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let digest = Sha256::digest(&out);
    out.extend_from_slice(&digest);
    out
}

#[test]
fn the_layout_is_the_documented_one() {
    let snap = snapshot(MachineState::StepComplete, 2.0);
    let bytes = state::serialize(&snap, &guid()).expect("serialize");
    let mut payload = Vec::new();
    ciborium::into_writer(&snap, &mut payload).expect("cbor");
    assert_eq!(bytes, frame(FORMAT_VERSION, &guid(), &payload));
    assert_eq!(FORMAT_VERSION, 2);
    assert_eq!(DIGEST_LEN, 32);
}

#[test]
fn round_trip_and_every_corruption_refused() {
    // check_state_round_trip runs check_state_integrity (every single-byte corruption,
    // truncation and extension) on the state it serialized.
    testing::check_state_round_trip::<Gauge>(
        &fmu_api!(crate),
        |s| assert_eq!(s.init(0.0), fmi2OK),
        |_, _| {},
        0.1,
        10,
    );
}

/// Deserializes `bytes` into a fresh instance: Ok, or the logged error message.
fn load(bytes: &[u8]) -> Result<(), String> {
    let api = fmu_api!(crate);
    let rec = Recorder::new();
    let s = Slave::instantiate(&api, "g", &guid(), &rec, false).expect("instantiate");
    match s.deserialize(bytes) {
        Ok(st) => {
            assert_eq!(s.set_state(st), fmi2OK);
            assert_eq!(s.free_state(st), fmi2OK);
            Ok(())
        }
        Err(status) => {
            assert_eq!(status, fmi2Error);
            let r = rec.expect_error(&["fmi2DeSerializeFMUstate: "]);
            Err(r.message)
        }
    }
}

fn load_snapshot(snap: &Snapshot<Gauge>) -> Result<(), String> {
    load(&state::serialize(snap, &guid()).expect("serialize"))
}

#[test]
fn a_signed_state_is_still_validated_like_a_fresh_one() {
    use MachineState::*;
    assert_eq!(load_snapshot(&snapshot(StepComplete, 2.0)), Ok(()));
    // Past initialization the parameters passed fmi2ExitInitializationMode: they must still.
    for machine in [StepComplete, StepFailed, StepCanceled, Terminated] {
        let e = load_snapshot(&snapshot(machine, -1.0)).expect_err("invalid p");
        assert!(
            e.contains("fails validation") && e.contains("`p` = -1: must be positive"),
            "{e}"
        );
        let e = load_snapshot(&snapshot(machine, f64::NAN)).expect_err("NaN p");
        assert!(e.contains("`p` = NaN"), "{e}");
    }
    // Before it (and in the error state a refused initialization leads to), parameters may be
    // anything the setters took: fmi2ExitInitializationMode judges them later.
    for machine in [Instantiated, InitializationMode, Error] {
        assert_eq!(
            load_snapshot(&snapshot(machine, -1.0)),
            Ok(()),
            "{machine:?}"
        );
    }
    // No state can be saved in these.
    for machine in [StepInProgress, Fatal] {
        let e = load_snapshot(&snapshot(machine, 2.0)).expect_err("machine state");
        assert!(e.contains("in which no FMU state can be saved"), "{e}");
    }
    // Times.
    let mut snap = snapshot(StepComplete, 2.0);
    snap.time = f64::NAN;
    assert!(load_snapshot(&snap)
        .expect_err("NaN time")
        .contains("time = NaN is not finite"));
    let mut snap = snapshot(StepComplete, 2.0);
    snap.stop_time = Some(-1.0);
    assert!(load_snapshot(&snap)
        .expect_err("stop")
        .contains("stopTime = -1 is before"));
    let mut snap = snapshot(StepComplete, 2.0);
    snap.start_time = 5.0;
    assert!(load_snapshot(&snap)
        .expect_err("order")
        .contains("times out of order"));
}

#[test]
fn a_restored_invalid_state_is_never_stepped() {
    // The corrupted-state attack, with a forged digest: a stepping state whose parameter
    // fails validation is refused, so no call computes with it.
    let api = fmu_api!(crate);
    let rec = Recorder::new();
    let s = Slave::instantiate(&api, "g", &guid(), &rec, false).expect("instantiate");
    let bytes = state::serialize(&snapshot(MachineState::StepComplete, f64::NAN), &guid())
        .expect("serialize");
    assert!(s.deserialize(&bytes).is_err());
    rec.expect_error(&["fmi2DeSerializeFMUstate", "`p` = NaN"]);
    // The instance is in the error state, not stepping with NaN.
    assert_eq!(s.do_step(1.0, 0.1), fmi2Error);
}

#[test]
fn framing_errors_are_named() {
    let snap = snapshot(MachineState::StepComplete, 2.0);
    let mut payload = Vec::new();
    ciborium::into_writer(&snap, &mut payload).expect("cbor");
    assert_eq!(load(&frame(2, &guid(), &payload)), Ok(()));
    let e = load(&frame(1, &guid(), &payload)).expect_err("version 1");
    assert!(
        e.contains("format version 1") && e.contains("without an integrity check"),
        "{e}"
    );
    let e = load(&frame(7, &guid(), &payload)).expect_err("version 7");
    assert!(e.contains("format version 7, this FMU reads 2"), "{e}");
    let e = load(&frame(2, "{other}", &payload)).expect_err("guid");
    assert!(e.contains("belongs to GUID {other}"), "{e}");
    // Bytes after the CBOR item but inside the signed payload.
    let mut longer = payload.clone();
    longer.push(0);
    let e = load(&frame(2, &guid(), &longer)).expect_err("trailing");
    assert!(e.contains("1 bytes left after its payload"), "{e}");
    let good = frame(2, &guid(), &payload);
    let e = load(&good[..good.len() - 1]).expect_err("truncated");
    assert!(e.contains("truncated"), "{e}");
    let mut extended = good.clone();
    extended.push(0);
    let e = load(&extended).expect_err("extended");
    assert!(e.contains("1 trailing bytes"), "{e}");
    let mut flipped = good.clone();
    let last = flipped.len() - 1;
    flipped[last] ^= 0x80;
    let e = load(&flipped).expect_err("digest");
    assert!(e.contains("corrupted") && e.contains("SHA-256"), "{e}");
    // An absurd payload length (close to u64::MAX) is refused, not added up into an overflow.
    let mut absurd = good.clone();
    let at = 8 + 4 + 1 + guid().len();
    absurd[at..at + 8].copy_from_slice(&(u64::MAX - 3).to_le_bytes());
    let e = load(&absurd).expect_err("absurd length");
    assert!(e.contains("absurd") || e.contains("truncated"), "{e}");
}

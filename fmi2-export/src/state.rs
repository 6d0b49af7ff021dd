//! FMU states (`fmi2GetFMUstate` and friends) and their serialized form.
//!
//! An FMU state is a deep copy of everything that determines the instance's future: the
//! state-machine state, the time, and the whole model value (the model owns no pointers, see
//! [`crate::Model`]). It is serialized as
//!
//! ```text
//! magic "THRMFMU\0" | format version u32 LE | GUID length u8 | GUID bytes
//!   | payload length u64 LE | CBOR payload | SHA-256 of every byte before it (32 bytes)
//! ```
//!
//! The GUID ties a byte string to one model description: a state of another model, or of an
//! older build of this one, is refused with a message instead of being misread. CBOR is binary,
//! so every f64 comes back bit for bit. The digest covers the header (so the lengths are
//! authenticated) and the payload, and the byte string must end exactly after it: a corrupted,
//! truncated or extended byte string is refused before anything is decoded. A state that
//! passes these checks is then checked like a fresh one ([`Snapshot::validate`]): the machine
//! state is one a state can be saved in, the times are finite and ordered, and a model past
//! initialization passes [`Model::validate`], the rules of `fmi2ExitInitializationMode`.
//!
//! Format versions: 1 had no digest (a corrupted state could be accepted); 2 adds it. A
//! version-1 byte string is refused with a message saying so.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::machine::MachineState;
use crate::Model;

/// First bytes of every serialized FMU state of this layer.
pub const MAGIC: &[u8; 8] = b"THRMFMU\0";
/// Version of the serialized layout; bump it when [`Snapshot`] changes shape.
pub const FORMAT_VERSION: u32 = 2;
/// Length of the SHA-256 digest that ends a serialized state.
pub const DIGEST_LEN: usize = 32;

/// Tag of a live [`FmuState`] allocation, checked before a pointer from the host is trusted.
pub(crate) const STATE_TAG: u64 = 0x5448_524d_5354_4154; // "THRMSTAT"

/// Everything an instance needs to continue exactly where the snapshot was taken.
#[derive(Debug, Serialize, Deserialize)]
#[serde(bound = "M: Model")]
pub struct Snapshot<M> {
    pub machine: MachineState,
    /// Communication time reached (the `currentCommunicationPoint` the next `fmi2DoStep` must
    /// give).
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub last_successful_time: f64,
    pub model: M,
}

// Written out instead of derived: a derived `Clone` implements `clone_from` as
// `*self = source.clone()`, which would allocate the model's heap parts (a String parameter,
// a table) anew on every in-place `fmi2GetFMUstate`/`fmi2SetFMUstate`; forwarding to the
// model's `clone_from` lets a model that implements it reuse its buffers.
impl<M: Clone> Clone for Snapshot<M> {
    fn clone(&self) -> Self {
        Self {
            machine: self.machine,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            last_successful_time: self.last_successful_time,
            model: self.model.clone(),
        }
    }

    fn clone_from(&mut self, source: &Self) {
        self.machine = source.machine;
        self.time = source.time;
        self.start_time = source.start_time;
        self.stop_time = source.stop_time;
        self.last_successful_time = source.last_successful_time;
        self.model.clone_from(&source.model);
    }
}

/// The heap object behind an `fmi2FMUstate`.
pub struct FmuState<M> {
    pub(crate) tag: u64,
    pub(crate) model_identifier: &'static str,
    pub(crate) snapshot: Snapshot<M>,
}

impl<M: Model> FmuState<M> {
    pub(crate) fn new(snapshot: Snapshot<M>) -> Self {
        Self {
            tag: STATE_TAG,
            model_identifier: M::MODEL_IDENTIFIER,
            snapshot,
        }
    }

    pub(crate) fn is_ours(&self) -> bool {
        self.tag == STATE_TAG && self.model_identifier == M::MODEL_IDENTIFIER
    }
}

/// Serializes a snapshot with the header described in the module documentation.
pub fn serialize<M: Model>(snapshot: &Snapshot<M>, guid: &str) -> Result<Vec<u8>, String> {
    let mut payload = Vec::new();
    ciborium::into_writer(snapshot, &mut payload)
        .map_err(|e| format!("cannot encode the FMU state: {e}"))?;
    let guid_len =
        u8::try_from(guid.len()).map_err(|_| "GUID longer than 255 bytes".to_string())?;
    let mut out = Vec::with_capacity(8 + 4 + 1 + guid.len() + 8 + payload.len() + DIGEST_LEN);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.push(guid_len);
    out.extend_from_slice(guid.as_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let digest = Sha256::digest(&out);
    out.extend_from_slice(&digest);
    Ok(out)
}

fn take<'a>(bytes: &mut &'a [u8], n: usize, what: &str) -> Result<&'a [u8], String> {
    if bytes.len() < n {
        return Err(format!("serialized FMU state truncated in its {what}"));
    }
    let (head, tail) = bytes.split_at(n);
    *bytes = tail;
    Ok(head)
}

/// Reads a byte string written by [`serialize`] for the model with `guid`, and checks it
/// (module documentation): every refusal says why.
pub fn deserialize<M: Model>(whole: &[u8], guid: &str) -> Result<Snapshot<M>, String> {
    let mut rest = whole;
    let b = &mut rest;
    if take(b, 8, "magic")? != MAGIC {
        return Err("not a serialized FMU state of this FMU family (bad magic)".into());
    }
    let version = take(b, 4, "version")?;
    let version = u32::from_le_bytes([version[0], version[1], version[2], version[3]]);
    if version == 1 {
        return Err(format!(
            "serialized FMU state has format version 1 (written by an older build, without \
             an integrity check); this FMU reads only version {FORMAT_VERSION}: save the \
             state again with this build"
        ));
    }
    if version != FORMAT_VERSION {
        return Err(format!(
            "serialized FMU state has format version {version}, this FMU reads {FORMAT_VERSION}"
        ));
    }
    let n = take(b, 1, "GUID length")?[0] as usize;
    let their_guid = take(b, n, "GUID")?;
    let len = take(b, 8, "payload length")?;
    let len = u64::from_le_bytes(
        len.try_into()
            .map_err(|_| "bad payload length".to_string())?,
    );
    let header = whole.len() - b.len();
    // The expected total length, from the (not yet authenticated) header: a byte string of
    // another length is refused whatever it holds.
    let total = usize::try_from(len)
        .ok()
        .and_then(|len| header.checked_add(len))
        .and_then(|n| n.checked_add(DIGEST_LEN));
    let Some(total) = total else {
        return Err(format!(
            "serialized FMU state truncated or corrupted: its payload length {len} is absurd"
        ));
    };
    if whole.len() < total {
        return Err(format!(
            "serialized FMU state truncated: {} bytes where its header announces {total}",
            whole.len()
        ));
    }
    if whole.len() > total {
        return Err(format!(
            "serialized FMU state has {} trailing bytes after its {total} (extended or \
             corrupted)",
            whole.len() - total
        ));
    }
    let (signed, digest) = whole.split_at(total - DIGEST_LEN);
    if Sha256::digest(signed).as_slice() != digest {
        return Err(
            "serialized FMU state is corrupted: its SHA-256 digest does not match its bytes".into(),
        );
    }
    if their_guid != guid.as_bytes() {
        return Err(format!(
            "serialized FMU state belongs to GUID {}, this FMU is {guid}",
            String::from_utf8_lossy(their_guid)
        ));
    }
    let mut payload = &signed[header..];
    let snapshot: Snapshot<M> = ciborium::from_reader(&mut payload)
        .map_err(|e| format!("cannot decode the FMU state: {e}"))?;
    if !payload.is_empty() {
        return Err(format!(
            "cannot decode the FMU state: {} bytes left after its payload",
            payload.len()
        ));
    }
    snapshot.validate()?;
    Ok(snapshot)
}

impl<M: Model> Snapshot<M> {
    /// The checks of a restored state (module documentation); the reason if it fails.
    pub fn validate(&self) -> Result<(), String> {
        let machine = self.machine;
        let bad = |what: String| Err(format!("restored FMU state refused: {what}"));
        if matches!(machine, MachineState::StepInProgress | MachineState::Fatal) {
            return bad(format!(
                "it is in state {}, in which no FMU state can be saved",
                machine.name()
            ));
        }
        for (name, t) in [
            ("time", self.time),
            ("startTime", self.start_time),
            ("lastSuccessfulTime", self.last_successful_time),
        ] {
            if !t.is_finite() {
                return bad(format!("{name} = {t} is not finite"));
            }
        }
        if let Some(stop) = self.stop_time {
            if stop.is_nan() || stop < self.start_time {
                return bad(format!(
                    "stopTime = {stop} is before startTime = {}",
                    self.start_time
                ));
            }
        }
        if self.time < self.start_time || self.last_successful_time > self.time {
            return bad(format!(
                "times out of order: startTime = {}, lastSuccessfulTime = {}, time = {}",
                self.start_time, self.last_successful_time, self.time
            ));
        }
        // Past fmi2ExitInitializationMode the parameters were validated: they must still be.
        // Before it (and in the error state, which a refused initialization leads to) they may
        // be anything the setters accepted; fmi2ExitInitializationMode will judge them.
        let initialized = matches!(
            machine,
            MachineState::StepComplete
                | MachineState::EventMode
                | MachineState::ContinuousTimeMode
                | MachineState::StepFailed
                | MachineState::StepCanceled
                | MachineState::Terminated
        );
        if initialized {
            if let Err(reason) = self.model.validate(self.start_time) {
                return bad(format!(
                    "its model fails validation (state {}): {reason}",
                    machine.name()
                ));
            }
        }
        Ok(())
    }
}

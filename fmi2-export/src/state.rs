//! FMU states (`fmi2GetFMUstate` and friends) and their serialized form.
//!
//! An FMU state is a deep copy of everything that determines the instance's future: the
//! state-machine state, the time, and the whole model value (the model owns no pointers, see
//! [`crate::Model`]). It is serialized as
//!
//! ```text
//! magic "THRMFMU\0" | format version u32 LE | GUID length u8 | GUID bytes | payload length u64 LE | CBOR payload
//! ```
//!
//! The GUID ties a byte string to one model description: a state of another model, or of an
//! older build of this one, is refused with a message instead of being misread. CBOR is binary,
//! so every f64 comes back bit for bit.

use serde::{Deserialize, Serialize};

use crate::machine::MachineState;
use crate::Model;

/// First bytes of every serialized FMU state of this layer.
pub const MAGIC: &[u8; 8] = b"THRMFMU\0";
/// Version of the serialized layout; bump it when [`Snapshot`] changes shape.
pub const FORMAT_VERSION: u32 = 1;

/// Tag of a live [`FmuState`] allocation, checked before a pointer from the host is trusted.
pub(crate) const STATE_TAG: u64 = 0x5448_524d_5354_4154; // "THRMSTAT"

/// Everything an instance needs to continue exactly where the snapshot was taken.
#[derive(Debug, Clone, Serialize, Deserialize)]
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
    let mut out = Vec::with_capacity(8 + 4 + 1 + guid.len() + 8 + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.push(guid_len);
    out.extend_from_slice(guid.as_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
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

/// Reads a byte string written by [`serialize`] for the model with `guid`.
pub fn deserialize<M: Model>(mut bytes: &[u8], guid: &str) -> Result<Snapshot<M>, String> {
    let b = &mut bytes;
    if take(b, 8, "magic")? != MAGIC {
        return Err("not a serialized FMU state of this FMU family (bad magic)".into());
    }
    let version = take(b, 4, "version")?;
    let version = u32::from_le_bytes([version[0], version[1], version[2], version[3]]);
    if version != FORMAT_VERSION {
        return Err(format!(
            "serialized FMU state has format version {version}, this FMU reads {FORMAT_VERSION}"
        ));
    }
    let n = take(b, 1, "GUID length")?[0] as usize;
    let their_guid = take(b, n, "GUID")?;
    if their_guid != guid.as_bytes() {
        return Err(format!(
            "serialized FMU state belongs to GUID {}, this FMU is {guid}",
            String::from_utf8_lossy(their_guid)
        ));
    }
    let len = take(b, 8, "payload length")?;
    let len = u64::from_le_bytes(
        len.try_into()
            .map_err(|_| "bad payload length".to_string())?,
    );
    let len = usize::try_from(len).map_err(|_| "payload length too large".to_string())?;
    let payload = take(b, len, "payload")?;
    ciborium::from_reader(payload).map_err(|e| format!("cannot decode the FMU state: {e}"))
}

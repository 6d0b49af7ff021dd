//! FMU states serialized by an earlier build read back with today's code and continue exactly
//! as that build did. Shared by the FMU crates' `old_states` tests (through `#[path]`).
//!
//! The fixtures `fmus/<crate>/tests/fixtures/<case>.state` and `<case>.txt` are written by
//! `write_old_states.py` (beside this file; its docstring gives the format) with the FMUs of
//! that earlier build: the serialized bytes, and what that build reported after restoring
//! them: every variable, then after each action that follows (a set input, a step, the exit of
//! initialization mode) every variable again. Today's FMU, linked into the test, must accept
//! the bytes (fmi2DeSerializeFMUstate: magic, format version, GUID and SHA-256 of
//! `fmi2-export/src/state.rs`, then the CBOR payload decoded by today's types) and report the
//! same values, bit for bit, through the quick path of fmi2GetReal (one value, logging off),
//! the full path (every Real in one call, and logging on) and the other getters.

use std::fs;
use std::path::{Path, PathBuf};

use fmi2_export::fmi2::fmi2Status::fmi2OK;
use fmi2_export::testing::{Api, Recorder, Slave};
use fmi2_export::variables::VarType;
use fmi2_export::{description, state, Model};

/// The fixtures directory of the FMU crate under test.
pub fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// One value as the fixture writes it: Reals as bits.
#[derive(PartialEq)]
enum Expected {
    Real(u64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

/// Reals as their bits and, for the reader, as a decimal.
impl std::fmt::Debug for Expected {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Real(b) => write!(f, "Real({b:016x} = {:?})", f64::from_bits(*b)),
            Self::Integer(x) => write!(f, "Integer({x})"),
            Self::Boolean(x) => write!(f, "Boolean({x})"),
            Self::String(x) => write!(f, "String({x:?})"),
        }
    }
}

/// What the fixture lists, in order.
enum Item {
    /// Every variable, `(name, value, line)`.
    Values(Vec<(String, Expected, usize)>),
    SetReal(String, f64),
    Step(f64, f64),
    ExitInit,
}

fn bits(file: &Path, line: usize, text: &str) -> u64 {
    u64::from_str_radix(text, 16).unwrap_or_else(|e| {
        panic!(
            "{}:{line}: `{text}` is not the hex bits of a Real: {e}",
            file.display()
        )
    })
}

fn parse(file: &Path) -> Vec<Item> {
    let text = fs::read_to_string(file)
        .unwrap_or_else(|e| panic!("{}: cannot read the fixture: {e}", file.display()));
    let mut items = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        if raw.is_empty() || raw.starts_with('#') {
            continue;
        }
        let mut words = raw.splitn(3, ' ');
        let first = words.next().unwrap_or_default();
        let second = words.next();
        let rest = words.next();
        let bad = || -> ! { panic!("{}:{line}: cannot read `{raw}`", file.display()) };
        match (first, second, rest) {
            ("values", None, None) => items.push(Item::Values(Vec::new())),
            ("exit_init", None, None) => items.push(Item::ExitInit),
            ("set_real", Some(name), Some(x)) => items.push(Item::SetReal(
                name.to_string(),
                f64::from_bits(bits(file, line, x)),
            )),
            ("step", Some(t), Some(h)) => items.push(Item::Step(
                f64::from_bits(bits(file, line, t)),
                f64::from_bits(bits(file, line, h)),
            )),
            (name, Some(kind), value) => {
                let Some(Item::Values(values)) = items.last_mut() else {
                    panic!(
                        "{}:{line}: a value outside a `values` block",
                        file.display()
                    )
                };
                let value = value.unwrap_or_default();
                let expected = match kind {
                    // The bits, then a decimal for the reader.
                    "r" => Expected::Real(bits(
                        file,
                        line,
                        value.split(' ').next().unwrap_or_default(),
                    )),
                    "i" => Expected::Integer(value.parse().unwrap_or_else(|_| bad())),
                    "b" => match value {
                        "0" => Expected::Boolean(false),
                        "1" => Expected::Boolean(true),
                        _ => bad(),
                    },
                    "s" => Expected::String(value.to_string()),
                    _ => bad(),
                };
                values.push((name.to_string(), expected, line));
            }
            _ => bad(),
        }
    }
    items
}

fn variable<M: Model>(name: &str) -> &'static fmi2_export::Variable<M> {
    M::VARIABLES
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("{} has no variable `{name}`", M::MODEL_IDENTIFIER))
}

/// Every variable of the block read from `s` equals the fixture's, one value reference at a
/// time; the Reals also in one call (the full path of fmi2GetReal).
fn compare<M: Model>(s: &Slave, file: &Path, values: &[(String, Expected, usize)]) {
    assert_eq!(
        values.len(),
        M::VARIABLES.len(),
        "{}: a `values` block lists {} variables, {} has {}",
        file.display(),
        values.len(),
        M::MODEL_IDENTIFIER,
        M::VARIABLES.len()
    );
    let mut real_vrs = Vec::new();
    let mut real_bits = Vec::new();
    for (name, expected, line) in values {
        let v = variable::<M>(name);
        let vr = [v.value_reference];
        let got = match v.var_type() {
            VarType::Real => s.get_reals(&vr).map(|x| Expected::Real(x[0].to_bits())),
            VarType::Integer => s.get_integers(&vr).map(|x| Expected::Integer(x[0])),
            VarType::Boolean => s.get_booleans(&vr).map(|x| Expected::Boolean(x[0])),
            VarType::String => s.get_strings(&vr).map(|x| Expected::String(x[0].clone())),
        };
        let got =
            got.unwrap_or_else(|e| panic!("{}:{line}: getter of `{name}`: {e:?}", file.display()));
        assert_eq!(
            &got,
            expected,
            "{}:{line}: `{name}` as today's build reads it",
            file.display()
        );
        if let Expected::Real(b) = expected {
            real_vrs.push(v.value_reference);
            real_bits.push(*b);
        }
    }
    let all = s.get_reals(&real_vrs).expect("every Real in one call");
    let all: Vec<u64> = all.iter().map(|x| x.to_bits()).collect();
    assert_eq!(all, real_bits, "{}: every Real in one call", file.display());
}

/// The header of the fixture's bytes names today's format version and GUID: if either
/// changed, today's build refuses the state by design (`fmi2-export/src/state.rs`), and the
/// message says so instead of a bare refusal.
fn check_header<M: Model>(file: &Path, bytes: &[u8]) {
    let guid = description::guid::<M>().expect("guid");
    assert!(
        bytes.len() > 13 && &bytes[..8] == state::MAGIC,
        "{}: not a serialized FMU state",
        file.display()
    );
    let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    assert_eq!(
        version,
        state::FORMAT_VERSION,
        "{}: written in format version {version}; today's build reads only version {} and \
         refuses it",
        file.display(),
        state::FORMAT_VERSION
    );
    let n = bytes[12] as usize;
    let theirs = bytes.get(13..13 + n).map(String::from_utf8_lossy);
    assert_eq!(
        theirs.as_deref(),
        Some(guid.as_str()),
        "{}: written for another GUID than today's {guid}, so today's build refuses it \
         (the model description changed)",
        file.display()
    );
}

/// Restores the fixture `case` into an instance of today's `M` in another state (initialized
/// at 0 with the start values), then checks and replays the fixture's values and actions, with
/// logging off and on.
pub fn check<M: Model>(api: &Api, case: &str) {
    let dir = fixtures();
    let state_file = dir.join(format!("{case}.state"));
    let text_file = dir.join(format!("{case}.txt"));
    let bytes = fs::read(&state_file)
        .unwrap_or_else(|e| panic!("{}: cannot read the fixture: {e}", state_file.display()));
    check_header::<M>(&state_file, &bytes);
    // The payload decoded by today's types alone, outside the C functions, and encoded again:
    // the same bytes, so the layout of today's types is the one the fixture was written in.
    let guid = description::guid::<M>().expect("guid");
    let snapshot = state::deserialize::<M>(&bytes, &guid)
        .unwrap_or_else(|e| panic!("{}: {e}", state_file.display()));
    assert!(
        state::serialize(&snapshot, &guid).expect("serialize") == bytes,
        "{}: decoded and encoded again by today's types, the bytes differ",
        state_file.display()
    );
    let items = parse(&text_file);
    assert!(
        matches!(items.first(), Some(Item::Values(_))),
        "{}: the values after the restore come first",
        text_file.display()
    );
    for logging_on in [false, true] {
        let rec = Recorder::new();
        let s = Slave::instantiate(api, M::MODEL_IDENTIFIER, &guid, &rec, logging_on)
            .expect("instantiate");
        assert_eq!(s.init(0.0), fmi2OK);
        let restored = s.deserialize(&bytes).unwrap_or_else(|e| {
            panic!(
                "{}: fmi2DeSerializeFMUstate: {e:?}: {:#?}",
                state_file.display(),
                rec.take()
            )
        });
        assert_eq!(s.set_state(restored), fmi2OK, "{:#?}", rec.take());
        assert_eq!(s.free_state(restored), fmi2OK);
        // Saved again by today's build, right after the restore: the same bytes.
        let again = s.get_state().expect("fmi2GetFMUstate");
        assert!(
            s.serialize(again).expect("fmi2SerializeFMUstate") == bytes,
            "{}: restored and serialized again by today's build, the bytes differ",
            state_file.display()
        );
        assert_eq!(s.free_state(again), fmi2OK);
        for item in &items {
            match item {
                Item::Values(values) => compare::<M>(&s, &text_file, values),
                Item::SetReal(name, x) => {
                    assert_eq!(s.set_real(variable::<M>(name).value_reference, *x), fmi2OK)
                }
                Item::Step(t, h) => assert_eq!(
                    s.do_step(*t, *h),
                    fmi2OK,
                    "{}: fmi2DoStep({t}, {h}): {:#?}",
                    text_file.display(),
                    rec.take()
                ),
                Item::ExitInit => assert_eq!(
                    s.exit_init(),
                    fmi2OK,
                    "{}: fmi2ExitInitializationMode: {:#?}",
                    text_file.display(),
                    rec.take()
                ),
            }
        }
    }
}

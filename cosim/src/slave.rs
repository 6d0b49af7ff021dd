//! The slave: one simulator as the algorithms see it, after libcosim's `slave`. The
//! algorithms step and connect slaves only through the [`Slave`] trait, so they can be tested
//! on an in-process mock (`testing.rs`) as well as run on FMUs ([`FmuSlave`]).
//!
//! Values move in [`Batch`]es whose buffers are sized once before the run, so a step
//! allocates nothing: one `fmi2GetReal` (and one `fmi2GetInteger`/`fmi2GetBoolean` when the
//! slave has such outputs) and one set call per type for the inputs.
//!
//! Strings are the exception, and only where a batch holds String variables: the `fmi2-import`
//! calls allocate (`get_string` returns new `String`s, copied out of the FMU's memory, which
//! FMI 2.0 section 2.1.7 lets the FMU reuse at its next call; `set_string` makes a
//! NUL-terminated copy of each value), and [`FmuSlave::set_values`] gathers the `&str`s in a
//! `Vec`. A String copied along a connection or into a row reuses the capacity of the one it
//! replaces.

use fmi2_import::{FmuError, FmuState, Instance, StepOutcome, VariableType};

/// Value references and values of one batch, one vector per FMI type.
#[derive(Debug, Default, Clone)]
pub struct Batch {
    pub real_vrs: Vec<u32>,
    pub real: Vec<f64>,
    pub integer_vrs: Vec<u32>,
    pub integer: Vec<i32>,
    pub boolean_vrs: Vec<u32>,
    pub boolean: Vec<i32>,
    pub string_vrs: Vec<u32>,
    pub string: Vec<String>,
}

impl Batch {
    /// Index of `vr` in the batch of type `ty`, added if new.
    pub fn index(&mut self, ty: VariableType, vr: u32) -> usize {
        match ty {
            VariableType::Real => index_in(&mut self.real_vrs, &mut self.real, vr),
            VariableType::Integer | VariableType::Enumeration => {
                index_in(&mut self.integer_vrs, &mut self.integer, vr)
            }
            VariableType::Boolean => index_in(&mut self.boolean_vrs, &mut self.boolean, vr),
            VariableType::String => index_in(&mut self.string_vrs, &mut self.string, vr),
        }
    }

    /// Index of `vr` in the batch of type `ty`, if it is there.
    pub fn position(&self, ty: VariableType, vr: u32) -> Option<usize> {
        let vrs = match ty {
            VariableType::Real => &self.real_vrs,
            VariableType::Integer | VariableType::Enumeration => &self.integer_vrs,
            VariableType::Boolean => &self.boolean_vrs,
            VariableType::String => &self.string_vrs,
        };
        vrs.iter().position(|&v| v == vr)
    }

    /// Which calls move this batch: decided once, when the coupling is built, so that the
    /// stepping loop makes one `fmi2GetReal`/`fmi2SetReal` for a batch of Reals without
    /// testing the other three types at every step.
    pub fn calls(&self) -> Calls {
        if self.integer_vrs.is_empty() && self.boolean_vrs.is_empty() && self.string_vrs.is_empty()
        {
            if self.real_vrs.is_empty() {
                Calls::None
            } else {
                Calls::Reals
            }
        } else {
            Calls::All
        }
    }

    pub fn is_empty(&self) -> bool {
        self.real_vrs.is_empty()
            && self.integer_vrs.is_empty()
            && self.boolean_vrs.is_empty()
            && self.string_vrs.is_empty()
    }

    /// Reads value `i` of type `ty` as f64 (Booleans 0/1; NaN for a String, whose value is
    /// `string[i]`).
    pub fn get(&self, ty: VariableType, i: usize) -> f64 {
        match ty {
            VariableType::Real => self.real[i],
            VariableType::Integer | VariableType::Enumeration => f64::from(self.integer[i]),
            VariableType::Boolean => f64::from(i32::from(self.boolean[i] != 0)),
            VariableType::String => f64::NAN,
        }
    }

    /// Writes value `i` of type `ty` from f64, as [`ValuesMut::set`].
    pub fn set(&mut self, ty: VariableType, i: usize, value: f64) {
        self.values_mut().set(ty, i, value)
    }

    /// Copies the values (not the value references) of a batch of the same layout, as
    /// [`ValuesMut::copy_from`].
    pub fn copy_values_from(&mut self, other: &Batch) {
        self.values_mut().copy_from(other)
    }

    /// The values to write, beside the value references: slices, which no call can resize.
    pub fn values_mut(&mut self) -> ValuesMut<'_> {
        ValuesMut {
            real_vrs: &self.real_vrs,
            real: &mut self.real,
            integer_vrs: &self.integer_vrs,
            integer: &mut self.integer,
            boolean_vrs: &self.boolean_vrs,
            boolean: &mut self.boolean,
            string_vrs: &self.string_vrs,
            string: &mut self.string,
        }
    }
}

/// The values of a [`Batch`] as slices, beside its value references: what an FMI get call
/// writes into. A slice can have its values changed, not its length, so a holder of a
/// `ValuesMut` cannot resize the batch (what `Coupling`'s exchange relies on for its
/// unchecked indexing: the simulators' batches are lent out only this way).
#[derive(Debug)]
pub struct ValuesMut<'a> {
    pub real_vrs: &'a [u32],
    pub real: &'a mut [f64],
    pub integer_vrs: &'a [u32],
    pub integer: &'a mut [i32],
    pub boolean_vrs: &'a [u32],
    pub boolean: &'a mut [i32],
    pub string_vrs: &'a [u32],
    pub string: &'a mut [String],
}

impl ValuesMut<'_> {
    /// Writes value `i` of type `ty` from f64 (rounded for Integers, non-zero is true;
    /// nothing for a String, which no f64 stands for).
    pub fn set(&mut self, ty: VariableType, i: usize, value: f64) {
        match ty {
            VariableType::Real => self.real[i] = value,
            VariableType::Integer | VariableType::Enumeration => {
                self.integer[i] = value.round() as i32
            }
            VariableType::Boolean => self.boolean[i] = i32::from(value != 0.0),
            VariableType::String => {}
        }
    }

    /// Copies the values (not the value references) of a batch of the same layout: the
    /// outputs saved before an adaptive attempt, restored on rollback without allocating
    /// (a String only when it is longer than the one it replaces).
    pub fn copy_from(&mut self, other: &Batch) {
        self.real.copy_from_slice(&other.real);
        self.integer.copy_from_slice(&other.integer);
        self.boolean.copy_from_slice(&other.boolean);
        for (mine, theirs) in self.string.iter_mut().zip(&other.string) {
            mine.clone_from(theirs);
        }
    }
}

/// The FMI calls that move a [`Batch`] ([`Batch::calls`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Calls {
    /// Reals only: one `fmi2GetReal` or `fmi2SetReal` ([`Slave::get_reals`], [`Slave::set_reals`]).
    /// First, so that its discriminant is zero and the stepping loop's test of it is one
    /// comparison with zero.
    Reals,
    /// An empty batch: no call.
    None,
    /// Other types too: [`Slave::get_values`], [`Slave::set_values`].
    All,
}

impl Calls {
    /// `slave.set_values(batch)`, by the calls this batch needs (`self` is `batch.calls()`).
    /// A batch of Reals, what the stepping loop moves, is tested first; a batch of other
    /// types is out of the loop's straight path (11 instructions fewer per Jacobi step of
    /// the thermoregulator, callgrind).
    #[inline(always)]
    pub fn set<S: Slave>(self, slave: &mut S, batch: &Batch) -> Result<(), FmuError> {
        match self {
            Calls::Reals => slave.set_reals(&batch.real_vrs, &batch.real),
            Calls::None => Ok(()),
            Calls::All => set_all(slave, batch),
        }
    }

    // The get of a batch is `coupling.rs`'s (`get_batch`): it lends the batch's values as
    // slices only, what its unchecked indexing relies on.
}

#[cold]
#[inline(never)]
fn set_all<S: Slave>(slave: &mut S, batch: &Batch) -> Result<(), FmuError> {
    slave.set_values(batch)
}

fn index_in<T: Default>(vrs: &mut Vec<u32>, values: &mut Vec<T>, vr: u32) -> usize {
    if let Some(i) = vrs.iter().position(|&v| v == vr) {
        return i;
    }
    vrs.push(vr);
    values.push(T::default());
    vrs.len() - 1
}

/// What an algorithm needs of a simulator: FMI 2.0's batched get and set, `fmi2DoStep`, and
/// the saving and restoring of its state (`fmi2GetFMUstate`/`fmi2SetFMUstate`) for rollback.
pub trait Slave {
    /// The component's name in the system, for messages.
    fn name(&self) -> &str;
    /// Sets the batch's values (`fmi2SetReal`, `fmi2SetInteger`, `fmi2SetBoolean`,
    /// `fmi2SetString`).
    fn set_values(&mut self, batch: &Batch) -> Result<(), FmuError>;
    /// Gets the batch's values (`fmi2GetReal`, `fmi2GetInteger`, `fmi2GetBoolean`,
    /// `fmi2GetString`), into slices ([`ValuesMut`]: the batch keeps its length).
    fn get_values(&mut self, values: ValuesMut<'_>) -> Result<(), FmuError>;
    /// `fmi2SetReal` alone: what [`Self::set_values`] does for a batch of Reals only.
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError>;
    /// `fmi2GetReal` alone: what [`Self::get_values`] does for a batch of Reals only.
    fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError>;
    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint)`.
    fn do_step(
        &mut self,
        t: f64,
        h: f64,
        no_set_state_prior: bool,
    ) -> Result<StepOutcome, FmuError>;
    /// Saves the state in the slave's one slot, overwriting what it held.
    fn save_state(&mut self) -> Result<(), FmuError>;
    /// Restores the state last saved; nothing when none was.
    fn restore_state(&mut self) -> Result<(), FmuError>;
    /// The slave's last log message, so that a report carries its own words.
    fn last_log(&self) -> Option<String>;
    /// What the slave says after it discarded a step: FMI 2.0 section 4.2.3 lets a master ask
    /// `fmi2GetBooleanStatus(fmi2Terminated)` (the slave wants the simulation to end) and
    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`. A slave that cannot say: neither. An
    /// error only if the slave failed for good while asked (fmi2Fatal): then the discard is
    /// not the story to tell.
    fn after_discard(&mut self) -> Result<DiscardStatus, FmuError> {
        Ok(DiscardStatus::default())
    }
    /// Whether the slave's state can be saved and restored, so that the adaptive algorithm
    /// could retry a discarded step with a shorter one.
    fn can_roll_back(&self) -> bool {
        true
    }
}

/// The answers of a slave's status functions after fmi2Discard.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DiscardStatus {
    /// `fmi2Terminated` was true: the discard ends the simulation, it is not a failure.
    pub terminated: bool,
    /// `fmi2LastSuccessfulTime`, when the slave answered it.
    pub last_successful_time: Option<f64>,
}

/// An FMU instance as a slave.
pub struct FmuSlave {
    /// The component's name in the system.
    pub name: String,
    pub instance: Instance,
    /// The saved state for rollback (adaptive algorithm): allocated at the first save and
    /// updated in place after, so rollback allocates nothing per step.
    pub state: Option<FmuState>,
    /// The FMU declares canGetAndSetFMUstate and exports the functions
    /// ([`fmi2_import::Fmu::can_get_and_set_state`]); false until the master says so.
    pub can_roll_back: bool,
}

impl FmuSlave {
    pub fn new(name: String, instance: Instance) -> FmuSlave {
        FmuSlave {
            name,
            instance,
            state: None,
            can_roll_back: false,
        }
    }
}

impl Slave for FmuSlave {
    fn name(&self) -> &str {
        &self.name
    }

    fn set_values(&mut self, batch: &Batch) -> Result<(), FmuError> {
        if !batch.real_vrs.is_empty() {
            self.instance.set_real(&batch.real_vrs, &batch.real)?;
        }
        if !batch.integer_vrs.is_empty() {
            self.instance
                .set_integer(&batch.integer_vrs, &batch.integer)?;
        }
        if !batch.boolean_vrs.is_empty() {
            self.instance
                .set_boolean(&batch.boolean_vrs, &batch.boolean)?;
        }
        if !batch.string_vrs.is_empty() {
            let values: Vec<&str> = batch.string.iter().map(String::as_str).collect();
            self.instance.set_string(&batch.string_vrs, &values)?;
        }
        Ok(())
    }

    fn get_values(&mut self, batch: ValuesMut<'_>) -> Result<(), FmuError> {
        if !batch.real_vrs.is_empty() {
            self.instance.get_real(batch.real_vrs, batch.real)?;
        }
        if !batch.integer_vrs.is_empty() {
            self.instance
                .get_integer(batch.integer_vrs, batch.integer)?;
        }
        if !batch.boolean_vrs.is_empty() {
            self.instance
                .get_boolean(batch.boolean_vrs, batch.boolean)?;
        }
        if !batch.string_vrs.is_empty() {
            let values = self.instance.get_string(batch.string_vrs)?;
            for (slot, value) in batch.string.iter_mut().zip(values) {
                *slot = value;
            }
        }
        Ok(())
    }

    // The three calls of the stepping loop are inline down to the FMU's function
    // (`fmi2_import::Instance`'s are too): a call through each layer cost about 40
    // instructions per FMI call (docs/speed-history.md, "master side").
    #[inline]
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        self.instance.set_real(vrs, values)
    }

    #[inline]
    fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        self.instance.get_real(vrs, values)
    }

    #[inline]
    fn do_step(
        &mut self,
        t: f64,
        h: f64,
        no_set_state_prior: bool,
    ) -> Result<StepOutcome, FmuError> {
        self.instance.do_step(t, h, no_set_state_prior)
    }

    fn save_state(&mut self) -> Result<(), FmuError> {
        match self.state {
            Some(state) => self.instance.update_fmu_state(state),
            None => {
                self.state = Some(self.instance.get_fmu_state()?);
                Ok(())
            }
        }
    }

    fn restore_state(&mut self) -> Result<(), FmuError> {
        match self.state {
            Some(state) => self.instance.set_fmu_state(state),
            None => Ok(()),
        }
    }

    fn last_log(&self) -> Option<String> {
        self.instance.last_log().pop()
    }

    fn after_discard(&mut self) -> Result<DiscardStatus, FmuError> {
        Ok(DiscardStatus {
            terminated: self.instance.terminated()? == Some(true),
            last_successful_time: self.instance.last_successful_time()?,
        })
    }

    fn can_roll_back(&self) -> bool {
        self.can_roll_back
    }
}

//! One FMU instance in a run, with the value buffers of its batched get and set calls. The
//! buffers are sized once before the run, so a step allocates nothing: one `fmi2GetReal` (and
//! one `fmi2GetInteger`/`fmi2GetBoolean` when the slave has such outputs) and one call per
//! type for the inputs.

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
}

impl Batch {
    /// Index of `vr` in the batch of type `ty`, added if new; `None` for Strings, which the
    /// master neither exchanges nor observes.
    pub fn index(&mut self, ty: VariableType, vr: u32) -> Option<usize> {
        match ty {
            VariableType::Real => Some(index_in(&mut self.real_vrs, &mut self.real, vr)),
            VariableType::Integer | VariableType::Enumeration => {
                Some(index_in(&mut self.integer_vrs, &mut self.integer, vr))
            }
            VariableType::Boolean => Some(index_in(&mut self.boolean_vrs, &mut self.boolean, vr)),
            VariableType::String => None,
        }
    }

    /// Index of `vr` in the batch of type `ty`, if it is there.
    pub fn position(&self, ty: VariableType, vr: u32) -> Option<usize> {
        let vrs = match ty {
            VariableType::Real => &self.real_vrs,
            VariableType::Integer | VariableType::Enumeration => &self.integer_vrs,
            VariableType::Boolean => &self.boolean_vrs,
            VariableType::String => return None,
        };
        vrs.iter().position(|&v| v == vr)
    }

    pub fn is_empty(&self) -> bool {
        self.real_vrs.is_empty() && self.integer_vrs.is_empty() && self.boolean_vrs.is_empty()
    }

    /// Reads value `i` of type `ty` as f64 (Booleans 0/1).
    pub fn get(&self, ty: VariableType, i: usize) -> f64 {
        match ty {
            VariableType::Real => self.real[i],
            VariableType::Integer | VariableType::Enumeration => f64::from(self.integer[i]),
            VariableType::Boolean => f64::from(i32::from(self.boolean[i] != 0)),
            VariableType::String => f64::NAN,
        }
    }

    /// Writes value `i` of type `ty` from f64 (rounded for Integers, non-zero is true).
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
}

fn index_in<T: Default>(vrs: &mut Vec<u32>, values: &mut Vec<T>, vr: u32) -> usize {
    if let Some(i) = vrs.iter().position(|&v| v == vr) {
        return i;
    }
    vrs.push(vr);
    values.push(T::default());
    vrs.len() - 1
}

pub struct Slave {
    /// The component's name in the system.
    pub name: String,
    pub instance: Instance,
    /// Read after every step: the outputs that feed connections or are observed.
    pub outputs: Batch,
    /// Written before every step: the connected inputs.
    pub inputs: Batch,
    /// Read only when a row is recorded: observed variables that feed no connection.
    pub observed: Batch,
    /// The saved state for rollback (adaptive algorithm).
    pub state: Option<FmuState>,
}

impl Slave {
    pub fn read_outputs(&mut self) -> Result<(), FmuError> {
        read(&mut self.instance, &mut self.outputs)
    }

    pub fn read_observed(&mut self) -> Result<(), FmuError> {
        read(&mut self.instance, &mut self.observed)
    }

    pub fn write_inputs(&mut self) -> Result<(), FmuError> {
        let i = &self.inputs;
        if !i.real_vrs.is_empty() {
            self.instance.set_real(&i.real_vrs, &i.real)?;
        }
        if !i.integer_vrs.is_empty() {
            self.instance.set_integer(&i.integer_vrs, &i.integer)?;
        }
        if !i.boolean_vrs.is_empty() {
            self.instance.set_boolean(&i.boolean_vrs, &i.boolean)?;
        }
        Ok(())
    }

    pub fn do_step(
        &mut self,
        t: f64,
        h: f64,
        no_set_state_prior: bool,
    ) -> Result<StepOutcome, FmuError> {
        self.instance.do_step(t, h, no_set_state_prior)
    }

    /// Saves the state in this slave's slot (allocated at the first save, reused after).
    pub fn save_state(&mut self) -> Result<(), FmuError> {
        match self.state {
            Some(state) => self.instance.update_fmu_state(state),
            None => {
                self.state = Some(self.instance.get_fmu_state()?);
                Ok(())
            }
        }
    }

    pub fn restore_state(&mut self) -> Result<(), FmuError> {
        match self.state {
            Some(state) => self.instance.set_fmu_state(state),
            None => Ok(()),
        }
    }
}

/// One get call per type present in the batch.
fn read(instance: &mut Instance, batch: &mut Batch) -> Result<(), FmuError> {
    if !batch.real_vrs.is_empty() {
        instance.get_real(&batch.real_vrs, &mut batch.real)?;
    }
    if !batch.integer_vrs.is_empty() {
        instance.get_integer(&batch.integer_vrs, &mut batch.integer)?;
    }
    if !batch.boolean_vrs.is_empty() {
        instance.get_boolean(&batch.boolean_vrs, &mut batch.boolean)?;
    }
    Ok(())
}

//! `PeltierPlant` as an FMI 2.0 Model Exchange model: the continuous states `T` and `T_hs`,
//! their derivatives `der(T)`, `der(T_hs)` = the two energy balances
//! ([`physics::derivatives`], the flow map the exact step solves), no event indicators and no
//! time events. The driver's voltage limit acts on the input only (a kink in V_out, no state
//! event).

use fmi2_export::ModelExchange;

use crate::physics::{self, PlantState, TEMPERATURE};
use crate::PeltierPlant;

impl PeltierPlant {
    /// `(dT/dt, dT_hs/dt)` (K/s) at the current state and inputs.
    fn flow(&self) -> (f64, f64) {
        let (p, x) = self.output_basis();
        physics::derivatives(&p, x, self.t_amb, self.v_out)
    }

    /// Output `der(T)` (K/s).
    pub fn der_t(&self) -> f64 {
        self.flow().0
    }

    /// Output `der(T_hs)` (K/s).
    pub fn der_t_hs(&self) -> f64 {
        self.flow().1
    }
}

impl ModelExchange for PeltierPlant {
    /// Both energy balances from one evaluation, the values of [`Self::der_t`] and
    /// [`Self::der_t_hs`].
    fn derivatives(&self, dx: &mut [f64]) {
        let (d_t, d_t_hs) = self.flow();
        dx[0] = d_t;
        dx[1] = d_t_hs;
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        if self.state.is_none() {
            return Err("the plant is not initialized".into());
        }
        // A state outside the physical range (below absolute zero) is refused like a start
        // value outside it.
        TEMPERATURE.check("T", x[0])?;
        TEMPERATURE.check("T_hs", x[1])?;
        self.state = Some(PlantState {
            t: x[0],
            t_hs: x[1],
        });
        Ok(())
    }

    /// Temperatures in tens of degrees (an absolute tolerance relative to that scale).
    fn nominals(&self, nominal: &mut [f64]) {
        nominal.fill(10.0);
    }
}

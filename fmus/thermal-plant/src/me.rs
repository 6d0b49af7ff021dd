//! `ThermalPlant` as an FMI 2.0 Model Exchange model: one continuous state `T`, its derivative
//! `der(T)` = eq. 1 of the paper (the flow map [`thermoreg::circuit::plant::dt`] the hybrid
//! models integrate), no event indicators and no time events. The importer's integrator
//! replaces the closed-form step of Co-Simulation.

use fmi2_export::ModelExchange;
use thermoreg::circuit::plant::dt;
use thermoreg::params::PLANT_TEMPERATURE;

use crate::ThermalPlant;

impl ThermalPlant {
    /// `der(T)` (K/s) at the current temperature and inputs: `alpha (T_amb - T) - gain V_out`.
    pub fn derivative(&self) -> f64 {
        dt(&self.params, self.temperature(), self.t_amb, self.v_out)
    }
}

impl ModelExchange for ThermalPlant {
    fn derivatives(&self, dx: &mut [f64]) {
        dx[0] = self.derivative();
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        // The integrator may try any value; one outside the plant's physical range (below
        // absolute zero) is refused like an out-of-range T_start.
        PLANT_TEMPERATURE
            .check("T", x[0])
            .map_err(|e| e.to_string())?;
        self.set_state(x[0]);
        Ok(())
    }

    /// A typical temperature scale (degC), so that an absolute tolerance of the importer is
    /// relative to tens of degrees, not to 1.
    fn nominals(&self, nominal: &mut [f64]) {
        nominal[0] = 10.0;
    }
}

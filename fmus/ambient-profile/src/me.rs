//! `AmbientProfile` as an FMI 2.0 Model Exchange model: no continuous state, the output
//! `T_amb` is the profile at the time the importer set, and every time at which the profile is
//! not smooth (a ramp's start and end, the points of `steps` and `table`) is a time event:
//! `fmi2NewDiscreteStates` reports the next one as `nextEventTime`, so the importer stops
//! there (a step of `steps` mode takes its new value at the event, right-continuous as in
//! Co-Simulation).

use fmi2_export::{EventUpdate, ModelExchange};

use crate::{AmbientProfile, Profile};

impl Profile {
    /// The first time after `t` at which the profile is not smooth (a step or a kink).
    pub fn next_breakpoint_after(&self, t: f64) -> Option<f64> {
        match self {
            Self::Constant(_) => None,
            Self::Ramp { t_start, t_end, .. } => [*t_start, *t_end].into_iter().find(|&tk| tk > t),
            Self::Steps(points) | Self::Table(points) => {
                points.iter().map(|&(tk, _)| tk).find(|&tk| tk > t)
            }
        }
    }
}

impl ModelExchange for AmbientProfile {
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        let _ = x; // no continuous state (nx = 0)
        Ok(())
    }

    fn derivatives(&self, dx: &mut [f64]) {
        let _ = dx; // no continuous state (nx = 0)
    }

    fn set_time(&mut self, t: f64) {
        self.set_time_reached(t);
    }

    fn update_discrete_states(&mut self, t: f64) -> Result<EventUpdate, String> {
        let Some(profile) = &self.profile else {
            return Err("the profile is missing (not initialized)".into());
        };
        let next_event_time = profile.next_breakpoint_after(t);
        self.set_time_reached(t);
        Ok(EventUpdate {
            next_event_time,
            ..EventUpdate::default()
        })
    }
}

//! `Panicking`: a test FMU whose model panics on demand, in each kind of FMU call the glue
//! guards differently (module documentation of `fmi2_export::ffi`): `fmi2DoStep` and
//! `fmi2GetDerivatives` through the guard of every call, a getter through the quick path of
//! `fmi2GetReal` (one value), a setter through `fmi2SetReal`'s path of the inputs with a
//! setter. Built as a `cdylib` and loaded by `tests/cdylib_panics.rs` through `fmi2-import`:
//! a real shared library with its own standard library, where the panic hook is quiet about
//! every panic and the calls keep no thread-local depth.
//!
//! The input `panic_in` says where to panic ([`PANIC_IN_STEP`], ...); the input `u` panics in
//! its setter when set to [`U_PANICS_AT`]. Half of the panics carry a `String` payload (a
//! formatted message), the other half a `&str` (a literal), the two kinds the glue reads.

use fmi2_export::{
    real, Model, ModelExchange, ModelExchangeInfo, StepError, StepReport, Value, Variable,
};
use serde::{Deserialize, Serialize};

/// The source file of the panics, as the panic locations name it.
pub const SOURCE_FILE: &str = file!();

/// `panic_in` = this: `fmi2DoStep` panics (a `String` payload).
pub const PANIC_IN_STEP: f64 = 1.0;
/// `panic_in` = this: the getter of `y` panics (a `&str` payload).
pub const PANIC_IN_GETTER: f64 = 2.0;
/// `panic_in` = this: `fmi2GetDerivatives` panics (a `&str` payload).
pub const PANIC_IN_DERIVATIVES: f64 = 3.0;
/// Setting `u` to this panics in its setter (a `String` payload).
pub const U_PANICS_AT: f64 = 13.0;

pub mod vr {
    pub const X: u32 = 0;
    pub const DER_X: u32 = 1;
    pub const PANIC_IN: u32 = 2;
    pub const U: u32 = 3;
    pub const Y: u32 = 4;
}

/// x' = u - x, with the output y = x.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Panicking {
    x: f64,
    u: f64,
    panic_in: f64,
}

impl Panicking {
    fn y(&self) -> f64 {
        if self.panic_in == PANIC_IN_GETTER {
            panic!("the getter of y panicked on demand");
        }
        self.x
    }

    fn set_u(&mut self, u: f64) -> Result<(), String> {
        if u == U_PANICS_AT {
            panic!("the setter of u panicked on demand at u = {u}");
        }
        self.u = u;
        Ok(())
    }
}

impl Model for Panicking {
    const MODEL_IDENTIFIER: &'static str = "Panicking";
    const DESCRIPTION: &'static str = "panics on demand (a test FMU of fmi2-export)";
    const VARIABLES: &'static [Variable<Self>] = &[
        Variable::output("x", vr::X, real!(Panicking, |m| m.x)),
        Variable::local("der(x)", vr::DER_X, Value::real(|m: &Panicking| m.u - m.x))
            .derivative_of("x"),
        Variable::input("panic_in", vr::PANIC_IN, real!(Panicking, |m| m.panic_in)),
        Variable::input(
            "u",
            vr::U,
            Value::real_with_setter(|m: &Panicking| m.u, Panicking::set_u),
        ),
        Variable::output("y", vr::Y, Value::real(Panicking::y)),
    ];
    const MODEL_EXCHANGE: Option<ModelExchangeInfo> = Some(ModelExchangeInfo {
        number_of_event_indicators: 0,
    });

    fn instantiate() -> Self {
        Self {
            x: 1.0,
            u: 0.0,
            panic_in: 0.0,
        }
    }

    fn exit_initialization_mode(&mut self, _start_time: f64) -> Result<(), String> {
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<StepReport, StepError> {
        if self.panic_in == PANIC_IN_STEP {
            panic!("do_step panicked on demand at t = {t}");
        }
        // The exact step of x' = u - x with u held.
        self.x = self.u + (self.x - self.u) * (-h).exp();
        Ok(StepReport::default())
    }
}

impl ModelExchange for Panicking {
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        self.x = x[0];
        Ok(())
    }

    fn derivatives(&self, dx: &mut [f64]) {
        if self.panic_in == PANIC_IN_DERIVATIVES {
            panic!("the derivatives panicked on demand");
        }
        dx[0] = self.u - self.x;
    }
}

fmi2_export::export_fmu!(Panicking, ModelExchange);

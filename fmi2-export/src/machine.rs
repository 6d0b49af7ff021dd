//! The FMI 2.0 state machines as data: their states as bits and, for every function that takes
//! an instance, the mask of states it may be called in (Co-Simulation: FMI 2.0.4 section
//! 4.2.4; Model Exchange: section 3.2.3, whose eventMode and continuousTimeMode are the two
//! states Co-Simulation lacks). A leaf module: `instance` checks calls against it and `state` saves the current
//! state with an FMU state.

use serde::{Deserialize, Serialize};

/// The states of the FMI 2.0 state machines (Co-Simulation: FMI 2.0.4 section 4.2.4; Model
/// Exchange: section 3.2.3). The bit values are those of the Reference FMUs, so masks read the
/// same. instantiated, initializationMode, terminated, error and fatal are common to both;
/// eventMode and continuousTimeMode are Model Exchange's, the step states Co-Simulation's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MachineState {
    Instantiated = 1 << 1,
    InitializationMode = 1 << 2,
    EventMode = 1 << 3,
    ContinuousTimeMode = 1 << 4,
    StepComplete = 1 << 5,
    StepInProgress = 1 << 6,
    StepFailed = 1 << 7,
    StepCanceled = 1 << 8,
    Terminated = 1 << 9,
    Error = 1 << 10,
    Fatal = 1 << 11,
}

impl MachineState {
    #[inline]
    pub fn bit(self) -> u32 {
        self as u32
    }

    /// The name the standard's state diagram uses.
    pub fn name(self) -> &'static str {
        match self {
            Self::Instantiated => "instantiated",
            Self::InitializationMode => "initializationMode",
            Self::EventMode => "eventMode",
            Self::ContinuousTimeMode => "continuousTimeMode",
            Self::StepComplete => "stepComplete",
            Self::StepInProgress => "stepInProgress",
            Self::StepFailed => "stepFailed",
            Self::StepCanceled => "stepCanceled",
            Self::Terminated => "terminated",
            Self::Error => "error",
            Self::Fatal => "fatal",
        }
    }

    /// Whether the state belongs to one interface only: `Some(true)` for Model Exchange's
    /// eventMode and continuousTimeMode, `Some(false)` for Co-Simulation's step states, `None`
    /// for the common ones.
    pub fn model_exchange_only(self) -> Option<bool> {
        match self {
            Self::EventMode | Self::ContinuousTimeMode => Some(true),
            Self::StepComplete | Self::StepInProgress | Self::StepFailed | Self::StepCanceled => {
                Some(false)
            }
            _ => None,
        }
    }

    pub(crate) const ALL: [MachineState; 11] = [
        Self::Instantiated,
        Self::InitializationMode,
        Self::EventMode,
        Self::ContinuousTimeMode,
        Self::StepComplete,
        Self::StepInProgress,
        Self::StepFailed,
        Self::StepCanceled,
        Self::Terminated,
        Self::Error,
        Self::Fatal,
    ];
}

use MachineState as S;

const fn bits(states: &[MachineState]) -> u32 {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= states[i] as u32;
        i += 1;
    }
    m
}

/// Every function that takes an instance, with the mask of states it may be called in
/// (FMI 2.0.4 section 4.2.4 table; the same masks as the Reference FMUs' `MASK_fmi2*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Function {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    // Model Exchange (section 3.2.2)
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
}

impl Function {
    pub fn name(self) -> &'static str {
        match self {
            Self::SetDebugLogging => "fmi2SetDebugLogging",
            Self::FreeInstance => "fmi2FreeInstance",
            Self::SetupExperiment => "fmi2SetupExperiment",
            Self::EnterInitializationMode => "fmi2EnterInitializationMode",
            Self::ExitInitializationMode => "fmi2ExitInitializationMode",
            Self::Terminate => "fmi2Terminate",
            Self::Reset => "fmi2Reset",
            Self::GetReal => "fmi2GetReal",
            Self::GetInteger => "fmi2GetInteger",
            Self::GetBoolean => "fmi2GetBoolean",
            Self::GetString => "fmi2GetString",
            Self::SetReal => "fmi2SetReal",
            Self::SetInteger => "fmi2SetInteger",
            Self::SetBoolean => "fmi2SetBoolean",
            Self::SetString => "fmi2SetString",
            Self::GetFMUstate => "fmi2GetFMUstate",
            Self::SetFMUstate => "fmi2SetFMUstate",
            Self::FreeFMUstate => "fmi2FreeFMUstate",
            Self::SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
            Self::SerializeFMUstate => "fmi2SerializeFMUstate",
            Self::DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
            Self::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Self::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Self::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Self::DoStep => "fmi2DoStep",
            Self::CancelStep => "fmi2CancelStep",
            Self::GetStatus => "fmi2GetStatus",
            Self::GetRealStatus => "fmi2GetRealStatus",
            Self::GetIntegerStatus => "fmi2GetIntegerStatus",
            Self::GetBooleanStatus => "fmi2GetBooleanStatus",
            Self::GetStringStatus => "fmi2GetStringStatus",
            Self::EnterEventMode => "fmi2EnterEventMode",
            Self::NewDiscreteStates => "fmi2NewDiscreteStates",
            Self::EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
            Self::CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
            Self::SetTime => "fmi2SetTime",
            Self::SetContinuousStates => "fmi2SetContinuousStates",
            Self::GetDerivatives => "fmi2GetDerivatives",
            Self::GetEventIndicators => "fmi2GetEventIndicators",
            Self::GetContinuousStates => "fmi2GetContinuousStates",
            Self::GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates",
        }
    }

    /// Whether the function is one of Model Exchange's own (an instance of the Co-Simulation
    /// interface refuses them whatever its state).
    #[inline]
    pub fn model_exchange_only(self) -> bool {
        matches!(
            self,
            Self::EnterEventMode
                | Self::NewDiscreteStates
                | Self::EnterContinuousTimeMode
                | Self::CompletedIntegratorStep
                | Self::SetTime
                | Self::SetContinuousStates
                | Self::GetDerivatives
                | Self::GetEventIndicators
                | Self::GetContinuousStates
                | Self::GetNominalsOfContinuousStates
        )
    }

    /// Whether the function is one of Co-Simulation's own (section 4.2).
    #[inline]
    pub fn co_simulation_only(self) -> bool {
        matches!(
            self,
            Self::SetRealInputDerivatives
                | Self::GetRealOutputDerivatives
                | Self::DoStep
                | Self::CancelStep
                | Self::GetStatus
                | Self::GetRealStatus
                | Self::GetIntegerStatus
                | Self::GetBooleanStatus
                | Self::GetStringStatus
        )
    }

    /// Whether every state the function may be called in belongs to the function's own
    /// interface (a Co-Simulation function allowed in Co-Simulation's step states only, a
    /// Model Exchange one in eventMode and continuousTimeMode only): an instance of the other
    /// interface never reaches those states (a restored FMU state of the other interface is
    /// refused), so the state test alone refuses the call there, and
    /// [`Instance::enter`](crate::instance::Instance::enter) need not test the interface
    /// first (fmi2DoStep: stepComplete only). A constant where `self` is.
    #[inline]
    pub fn states_imply_interface(self) -> bool {
        const CO_SIMULATION: u32 = bits(&[
            S::StepComplete,
            S::StepInProgress,
            S::StepFailed,
            S::StepCanceled,
        ]);
        const MODEL_EXCHANGE: u32 = bits(&[S::EventMode, S::ContinuousTimeMode]);
        let own = if self.co_simulation_only() {
            CO_SIMULATION
        } else if self.model_exchange_only() {
            MODEL_EXCHANGE
        } else {
            return false;
        };
        self.allowed() & !own == 0
    }

    /// The states in which the function may be called. The common functions' masks are the
    /// union of the two interfaces' (an instance only ever reaches the states of its own); the
    /// Model Exchange masks are the Reference FMUs' `MASK_fmi2*` of section 3.2.3.
    #[inline]
    pub fn allowed(self) -> u32 {
        const ANY_BUT_FATAL: u32 = bits(&[
            S::Instantiated,
            S::InitializationMode,
            S::EventMode,
            S::ContinuousTimeMode,
            S::StepComplete,
            S::StepInProgress,
            S::StepFailed,
            S::StepCanceled,
            S::Terminated,
            S::Error,
        ]);
        // FreeInstance and Reset: every state but stepInProgress. The standard forbids every
        // call after fmi2Fatal; freeing is still accepted then so that a host can reclaim the
        // memory (documented leniency, it cannot make anything worse).
        const FREE: u32 = bits(&[
            S::Instantiated,
            S::InitializationMode,
            S::EventMode,
            S::ContinuousTimeMode,
            S::StepComplete,
            S::StepFailed,
            S::StepCanceled,
            S::Terminated,
            S::Error,
        ]);
        const GET: u32 = bits(&[
            S::InitializationMode,
            S::EventMode,
            S::ContinuousTimeMode,
            S::StepComplete,
            S::StepFailed,
            S::StepCanceled,
            S::Terminated,
            S::Error,
        ]);
        const SET: u32 = bits(&[
            S::Instantiated,
            S::InitializationMode,
            S::EventMode,
            S::ContinuousTimeMode,
            S::StepComplete,
        ]);
        const FMU_STATE: u32 = bits(&[
            S::Instantiated,
            S::InitializationMode,
            S::EventMode,
            S::ContinuousTimeMode,
            S::StepComplete,
            S::StepFailed,
            S::StepCanceled,
            S::Terminated,
            S::Error,
        ]);
        const STATUS: u32 = bits(&[
            S::StepComplete,
            S::StepInProgress,
            S::StepFailed,
            S::Terminated,
        ]);
        match self {
            Self::SetDebugLogging => ANY_BUT_FATAL,
            Self::FreeInstance => FREE | S::Fatal.bit(),
            Self::Reset => FREE,
            Self::SetupExperiment | Self::EnterInitializationMode => S::Instantiated.bit(),
            Self::ExitInitializationMode => S::InitializationMode.bit(),
            Self::Terminate => bits(&[
                S::EventMode,
                S::ContinuousTimeMode,
                S::StepComplete,
                S::StepFailed,
            ]),
            Self::GetReal | Self::GetInteger | Self::GetBoolean | Self::GetString => GET,
            Self::SetReal | Self::SetInteger | Self::SetBoolean | Self::SetString => SET,
            Self::GetFMUstate
            | Self::SetFMUstate
            | Self::FreeFMUstate
            | Self::SerializedFMUstateSize
            | Self::SerializeFMUstate
            | Self::DeSerializeFMUstate => FMU_STATE,
            Self::GetDirectionalDerivative => GET,
            Self::SetRealInputDerivatives => SET,
            Self::GetRealOutputDerivatives => bits(&[
                S::StepComplete,
                S::StepFailed,
                S::StepCanceled,
                S::Terminated,
                S::Error,
            ]),
            Self::DoStep => S::StepComplete.bit(),
            Self::CancelStep => S::StepInProgress.bit(),
            Self::GetStatus
            | Self::GetRealStatus
            | Self::GetIntegerStatus
            | Self::GetBooleanStatus
            | Self::GetStringStatus => STATUS,
            Self::SetTime | Self::EnterEventMode => bits(&[S::EventMode, S::ContinuousTimeMode]),
            Self::NewDiscreteStates | Self::EnterContinuousTimeMode => S::EventMode.bit(),
            Self::SetContinuousStates | Self::CompletedIntegratorStep => {
                S::ContinuousTimeMode.bit()
            }
            Self::GetDerivatives | Self::GetEventIndicators | Self::GetContinuousStates => {
                bits(&[S::EventMode, S::ContinuousTimeMode, S::Terminated, S::Error])
            }
            Self::GetNominalsOfContinuousStates => bits(&[
                S::Instantiated,
                S::EventMode,
                S::ContinuousTimeMode,
                S::Terminated,
                S::Error,
            ]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `every!(Enum: A, B, ...)`: the array `[Enum::A, Enum::B, ...]`, with a `match` on the
    /// same list and no wildcard arm beside it, so that a variant added to the enum and not to
    /// the list fails to compile here (non-exhaustive patterns) instead of being silently left
    /// out of the tests that go through the list; a variant listed twice is an unreachable
    /// pattern (clippy -D warnings) and fails [`distinct`] too.
    macro_rules! every {
        ($enum:ident: $($variant:ident),+ $(,)?) => {{
            #[allow(dead_code)]
            fn exhaustive(x: $enum) {
                match x {
                    $($enum::$variant)|+ => {}
                }
            }
            [$($enum::$variant),+]
        }};
    }

    /// No value twice in `all`.
    fn distinct<T: PartialEq + std::fmt::Debug>(all: &[T]) {
        for (i, a) in all.iter().enumerate() {
            assert!(!all[..i].contains(a), "{a:?} listed twice");
        }
    }

    /// [`MachineState::ALL`], which the messages naming the allowed states and the tests go
    /// through, holds every state once (the list beside it is checked by an exhaustive match).
    #[test]
    fn machine_state_all_holds_every_state() {
        let every = every!(
            MachineState:
            Instantiated,
            InitializationMode,
            EventMode,
            ContinuousTimeMode,
            StepComplete,
            StepInProgress,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
            Fatal,
        );
        distinct(&MachineState::ALL);
        assert_eq!(MachineState::ALL.len(), every.len());
        for s in every {
            assert!(MachineState::ALL.contains(&s), "{s:?} missing from ALL");
        }
        // The bits are distinct too, so that a mask names each state alone.
        let mut mask = 0;
        for s in every {
            assert_eq!(mask & s.bit(), 0, "{s:?} shares a bit");
            mask |= s.bit();
        }
    }

    /// Every state of a function whose states imply its interface is a state of that
    /// interface only ([`MachineState::model_exchange_only`]); fmi2DoStep is one of them. The
    /// functions are every `Function` ([`every!`]: one added later does not compile until it is
    /// listed here).
    #[test]
    fn states_that_imply_the_interface_belong_to_it() {
        use Function as F;
        let all = every!(
            Function:
            SetDebugLogging,
            FreeInstance,
            SetupExperiment,
            EnterInitializationMode,
            ExitInitializationMode,
            Terminate,
            Reset,
            GetReal,
            GetInteger,
            GetBoolean,
            GetString,
            SetReal,
            SetInteger,
            SetBoolean,
            SetString,
            GetFMUstate,
            SetFMUstate,
            FreeFMUstate,
            SerializedFMUstateSize,
            SerializeFMUstate,
            DeSerializeFMUstate,
            GetDirectionalDerivative,
            SetRealInputDerivatives,
            GetRealOutputDerivatives,
            DoStep,
            CancelStep,
            GetStatus,
            GetRealStatus,
            GetIntegerStatus,
            GetBooleanStatus,
            GetStringStatus,
            SetTime,
            EnterEventMode,
            NewDiscreteStates,
            EnterContinuousTimeMode,
            SetContinuousStates,
            CompletedIntegratorStep,
            GetDerivatives,
            GetEventIndicators,
            GetContinuousStates,
            GetNominalsOfContinuousStates,
        );
        distinct(&all);
        let mut implied = Vec::new();
        for f in all {
            if !f.states_imply_interface() {
                continue;
            }
            implied.push(f);
            let me = f.model_exchange_only();
            assert!(me || f.co_simulation_only(), "{f:?} is a common function");
            for s in MachineState::ALL {
                if f.allowed() & s.bit() != 0 {
                    assert_eq!(s.model_exchange_only(), Some(me), "{f:?} in {s:?}");
                }
            }
        }
        assert!(implied.contains(&F::DoStep) && implied.contains(&F::SetTime));
        assert!(!implied.contains(&F::GetStatus), "allowed in terminated");
    }
}

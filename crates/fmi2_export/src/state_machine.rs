//! The co-simulation state machine of FMI 2.0 (section 4.2.4) and the rules of which
//! variables may be set in which state (section 4.2.4 and the table of section 2.2.7).
//!
//! Plain Rust, no FFI: the exported functions ask here before doing anything.

use crate::model::{Causality, Initial, Variability, VariableInfo};

/// The states of a co-simulation instance. A synchronous FMU never reaches
/// `StepInProgress` or `StepCanceled`: `fmi2DoStep` always finishes before returning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum MachineState {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
}

impl MachineState {
    pub fn name(self) -> &'static str {
        match self {
            Self::Instantiated => "instantiated",
            Self::InitializationMode => "initialization mode",
            Self::StepComplete => "step complete",
            Self::StepFailed => "step failed",
            Self::Terminated => "terminated",
            Self::Error => "error",
        }
    }

    /// This state as one bit, for the masks of [`settable_mask`].
    pub fn bit(self) -> u8 {
        1 << (self as u8)
    }

    pub const ALL: [MachineState; 6] = [
        Self::Instantiated,
        Self::InitializationMode,
        Self::StepComplete,
        Self::StepFailed,
        Self::Terminated,
        Self::Error,
    ];
}

/// An exported function, for the rule of which states it may be called in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    Get,
    Set,
    FmuState,
    DoStep,
    CancelStep,
    GetStatus,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    GetDirectionalDerivative,
}

impl Call {
    /// Whether the call is allowed in `s` (FMI 2.0, the table of section 4.2.4).
    pub fn allowed_in(self, s: MachineState) -> bool {
        use MachineState as S;
        match self {
            Call::SetDebugLogging | Call::FreeInstance | Call::Reset | Call::FmuState => true,
            Call::SetupExperiment | Call::EnterInitializationMode => s == S::Instantiated,
            Call::ExitInitializationMode => s == S::InitializationMode,
            Call::Terminate => matches!(s, S::StepComplete | S::StepFailed),
            Call::Get | Call::GetDirectionalDerivative => !matches!(s, S::Instantiated),
            // Not in initialization mode either (the table of section 4.2.4).
            Call::GetRealOutputDerivatives => !matches!(s, S::Instantiated | S::InitializationMode),
            Call::Set | Call::SetRealInputDerivatives => {
                matches!(s, S::Instantiated | S::InitializationMode | S::StepComplete)
            }
            Call::DoStep => s == S::StepComplete,
            // Only in stepInProgress, which a synchronous FMU never is in.
            Call::CancelStep => false,
            Call::GetStatus => matches!(s, S::StepComplete | S::StepFailed | S::Terminated),
        }
    }
}

/// The states in which `v` may be set (by [`may_set`]), one bit per
/// [`MachineState::bit`]: the rules evaluated once per variable, so that setting a value
/// costs a table look-up.
pub fn settable_mask(v: &VariableInfo) -> u8 {
    MachineState::ALL
        .iter()
        .filter(|s| may_set(v, **s).is_ok())
        .fold(0, |m, s| m | s.bit())
}

/// Whether variable `v` may be set in state `s`; the error says why not.
pub fn may_set(v: &VariableInfo, s: MachineState) -> Result<(), String> {
    use MachineState as S;
    if v.variability == Variability::Constant {
        return Err(format!("'{}' is a constant", v.name));
    }
    let allowed = match s {
        S::Instantiated => {
            v.causality == Causality::Input
                || matches!(v.initial, Some(Initial::Exact | Initial::Approx))
        }
        S::InitializationMode => {
            v.causality == Causality::Input || v.initial == Some(Initial::Exact)
        }
        S::StepComplete => {
            v.causality == Causality::Input
                || (v.causality == Causality::Parameter && v.variability == Variability::Tunable)
        }
        _ => false,
    };
    if allowed {
        return Ok(());
    }
    let what = match (v.causality, v.variability) {
        (Causality::Output, _) => "an output".to_string(),
        (Causality::CalculatedParameter, _) => "a calculated parameter".to_string(),
        (Causality::Parameter, Variability::Fixed) => {
            "a fixed parameter, settable only before fmi2ExitInitializationMode".to_string()
        }
        (c, _) => format!("{c:?}").to_lowercase(),
    };
    Err(format!(
        "'{}' is {what} and cannot be set in state {}",
        v.name,
        s.name()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::VarType;

    fn var(c: Causality, v: Variability, i: Option<Initial>) -> VariableInfo {
        VariableInfo {
            name: "x",
            value_reference: 0,
            ty: VarType::Real,
            causality: c,
            variability: v,
            initial: i,
            min: None,
            max: None,
        }
    }

    #[test]
    fn fixed_parameters_only_before_initialization_ends() {
        let p = var(
            Causality::Parameter,
            Variability::Fixed,
            Some(Initial::Exact),
        );
        assert!(may_set(&p, MachineState::Instantiated).is_ok());
        assert!(may_set(&p, MachineState::InitializationMode).is_ok());
        let e = may_set(&p, MachineState::StepComplete).unwrap_err();
        assert!(e.contains("fixed parameter"), "{e}");
        let t = var(
            Causality::Parameter,
            Variability::Tunable,
            Some(Initial::Exact),
        );
        assert!(may_set(&t, MachineState::StepComplete).is_ok());
    }

    #[test]
    fn outputs_are_never_settable_and_inputs_always_before_terminate() {
        let o = var(
            Causality::Output,
            Variability::Continuous,
            Some(Initial::Calculated),
        );
        for s in [
            MachineState::Instantiated,
            MachineState::InitializationMode,
            MachineState::StepComplete,
        ] {
            assert!(may_set(&o, s).unwrap_err().contains("an output"));
        }
        let i = var(Causality::Input, Variability::Continuous, None);
        for s in [
            MachineState::Instantiated,
            MachineState::InitializationMode,
            MachineState::StepComplete,
        ] {
            assert!(may_set(&i, s).is_ok());
        }
        assert!(may_set(&i, MachineState::Terminated).is_err());
    }

    #[test]
    fn call_sequence_rules() {
        use MachineState as S;
        assert!(Call::DoStep.allowed_in(S::StepComplete));
        assert!(!Call::DoStep.allowed_in(S::InitializationMode));
        assert!(!Call::DoStep.allowed_in(S::Terminated));
        assert!(!Call::Get.allowed_in(S::Instantiated));
        assert!(Call::Get.allowed_in(S::Error));
        assert!(!Call::Set.allowed_in(S::Terminated));
        assert!(!Call::CancelStep.allowed_in(S::StepComplete));
        assert!(Call::Terminate.allowed_in(S::StepComplete));
        assert!(!Call::Terminate.allowed_in(S::Instantiated));
        assert!(!Call::ExitInitializationMode.allowed_in(S::Instantiated));
        assert!(!Call::GetRealOutputDerivatives.allowed_in(S::InitializationMode));
        assert!(Call::GetRealOutputDerivatives.allowed_in(S::Error));
        assert!(Call::GetDirectionalDerivative.allowed_in(S::InitializationMode));
    }

    #[test]
    fn masks_agree_with_the_rules() {
        let vars = [
            var(Causality::Input, Variability::Continuous, None),
            var(
                Causality::Output,
                Variability::Continuous,
                Some(Initial::Calculated),
            ),
            var(
                Causality::Parameter,
                Variability::Fixed,
                Some(Initial::Exact),
            ),
            var(
                Causality::Parameter,
                Variability::Tunable,
                Some(Initial::Exact),
            ),
            var(
                Causality::Local,
                Variability::Continuous,
                Some(Initial::Approx),
            ),
        ];
        for v in &vars {
            let m = settable_mask(v);
            for s in MachineState::ALL {
                assert_eq!(m & s.bit() != 0, may_set(v, s).is_ok(), "{v:?} in {s:?}");
            }
        }
    }
}

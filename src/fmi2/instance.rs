//! One FMU instance: a model, the state machine around it, its logger and its clock.
//!
//! [`Instance`] is generic over the model; the exported functions see it as a
//! `dyn` [`Component`], so one shared library serves all three FMUs and the choice is
//! made once, in `fmi2Instantiate`, by the GUID the master passes.
//!
//! Everything here is safe Rust: the exported functions in `mod.rs` turn pointers into
//! slices and strings before calling in.

use super::fmu_state::{self, Snapshot};
use super::logger::Logger;
use super::state_machine::{may_set, Call, MachineState};
use super::status::Status;
use super::types::{
    FMI2_DO_STEP_STATUS, FMI2_LAST_SUCCESSFUL_TIME, FMI2_PENDING_STATUS, FMI2_TERMINATED,
};
use crate::model::{Environment, Log, Model, VarType, VariableAccess, VariableInfo};
use std::any::Any;
use std::ffi::{c_char, c_int, CString};

/// An FMU state handed to the master by `fmi2GetFMUstate`.
pub struct FmuStateBox {
    pub(super) magic: u64,
    pub(super) owner: &'static str,
    pub(super) snapshot: Box<dyn Any + Send>,
}

/// Marks a live [`FmuStateBox`], so that a pointer the master made up is refused.
pub const STATE_MAGIC: u64 = 0x5146_4d55_5354_4154;

/// The operations the exported functions need, independent of the model type.
pub trait Component {
    fn logger(&self) -> &Logger;
    fn state(&self) -> MachineState;
    /// Refuses `call` with a log line when the state does not allow it.
    fn check_call(&mut self, call: Call, function: &str) -> Result<(), Status>;
    /// Logs `message` as an error and moves to the error state.
    fn fail(&mut self, message: &str) -> Status;
    fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Status;
    fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Status;
    fn enter_initialization_mode(&mut self) -> Status;
    fn exit_initialization_mode(&mut self) -> Status;
    fn terminate(&mut self) -> Status;
    fn reset(&mut self) -> Status;
    fn get_real(&mut self, vr: &[u32], out: &mut [f64]) -> Status;
    fn get_integer(&mut self, vr: &[u32], out: &mut [i32]) -> Status;
    fn get_boolean(&mut self, vr: &[u32], out: &mut [bool]) -> Status;
    fn get_string(&mut self, vr: &[u32], out: &mut [*const c_char]) -> Status;
    fn set_real(&mut self, vr: &[u32], values: &[f64]) -> Status;
    fn set_integer(&mut self, vr: &[u32], values: &[i32]) -> Status;
    fn set_boolean(&mut self, vr: &[u32], values: &[bool]) -> Status;
    fn set_string(&mut self, vr: &[u32], values: &[String]) -> Status;
    fn do_step(&mut self, t: f64, h: f64) -> Status;
    fn get_status(&mut self, kind: c_int) -> Status;
    fn get_real_status(&mut self, kind: c_int, value: &mut f64) -> Status;
    fn get_boolean_status(&mut self, kind: c_int, value: &mut bool) -> Status;
    fn get_fmu_state(
        &mut self,
        reuse: Option<&mut FmuStateBox>,
    ) -> Result<Option<FmuStateBox>, Status>;
    fn set_fmu_state(&mut self, state: &FmuStateBox) -> Status;
    fn serialize_fmu_state(&mut self, state: &FmuStateBox) -> Result<Vec<u8>, Status>;
    fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<FmuStateBox, Status>;
    fn model_identifier(&self) -> &'static str;
}

pub struct Instance<M: Model> {
    env: Environment,
    logger: Logger,
    model: M,
    machine: MachineState,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    /// A tunable parameter was set since the last step.
    tunables_changed: bool,
    /// Owns the strings handed out by fmi2GetString until the next call.
    strings: Vec<CString>,
    log: Log,
}

impl<M: Model> Instance<M> {
    pub fn new(env: Environment, logger: Logger) -> Self {
        let model = M::new(&env);
        Instance {
            env,
            logger,
            model,
            machine: MachineState::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            tunables_changed: false,
            strings: Vec::new(),
            log: Log::default(),
        }
    }

    /// Sends what the model logged to the master.
    fn flush(&mut self) {
        for e in self.log.drain() {
            self.logger.model_message(e.level, &e.message);
        }
    }

    fn info(&self, ty: VarType, vr: u32) -> Result<&'static VariableInfo, String> {
        M::Vars::index_of(ty, vr)
            .map(|i| &M::Vars::variables()[i])
            .ok_or_else(|| {
                format!(
                    "{} has no {ty:?} variable with value reference {vr}",
                    M::MODEL_IDENTIFIER
                )
            })
    }

    fn check_set(
        &self,
        ty: VarType,
        vr: u32,
        value: Option<f64>,
    ) -> Result<&'static VariableInfo, String> {
        let v = self.info(ty, vr)?;
        may_set(v, self.machine)?;
        if let Some(x) = value {
            if !x.is_finite() {
                return Err(format!("'{}' set to {x}: values must be finite", v.name));
            }
            if v.min.is_some_and(|lo| x < lo) || v.max.is_some_and(|hi| x > hi) {
                return Err(format!(
                    "'{}' set to {x}, outside its range [{}, {}]",
                    v.name,
                    v.min.unwrap_or(f64::NEG_INFINITY),
                    v.max.unwrap_or(f64::INFINITY)
                ));
            }
        }
        Ok(v)
    }

    fn after_set(&mut self, v: &VariableInfo) {
        if self.machine == MachineState::StepComplete
            && v.causality == crate::model::Causality::Parameter
        {
            self.tunables_changed = true;
        }
    }

    fn get_values<T: Copy>(
        &mut self,
        ty: VarType,
        vr: &[u32],
        out: &mut [T],
        get: impl Fn(&M::Vars, u32) -> Option<T>,
    ) -> Status {
        for (r, o) in vr.iter().zip(out.iter_mut()) {
            match get(self.model.vars(), *r) {
                Some(x) => *o = x,
                None => {
                    let msg = self.info(ty, *r).err().unwrap_or_default();
                    return self.fail(&msg);
                }
            }
        }
        Status::Ok
    }

    fn set_values<T: Copy>(
        &mut self,
        ty: VarType,
        vr: &[u32],
        values: &[T],
        as_f64: impl Fn(T) -> Option<f64>,
        set: impl Fn(&mut M::Vars, u32, T) -> bool,
    ) -> Status {
        // Check every value first, so a refused call changes nothing.
        for (r, x) in vr.iter().zip(values) {
            if let Err(msg) = self.check_set(ty, *r, as_f64(*x)) {
                return self.fail(&msg);
            }
        }
        for (r, x) in vr.iter().zip(values) {
            let v = self.info(ty, *r).expect("checked above");
            let done = set(self.model.vars_mut(), *r, *x);
            debug_assert!(done);
            self.after_set(v);
        }
        Status::Ok
    }

    fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            machine: self.machine,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            tunables_changed: self.tunables_changed,
            model: self.model.clone(),
        }
    }

    fn restore(&mut self, s: &Snapshot<M>) {
        self.machine = s.machine;
        self.time = s.time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.tunables_changed = s.tunables_changed;
        self.model = s.model.clone();
    }

    fn not_pending(&mut self, kind: c_int) -> Status {
        let what = match kind {
            FMI2_DO_STEP_STATUS => "fmi2DoStepStatus",
            FMI2_PENDING_STATUS => "fmi2PendingStatus",
            FMI2_LAST_SUCCESSFUL_TIME => "fmi2LastSuccessfulTime",
            FMI2_TERMINATED => "fmi2Terminated",
            _ => "an unknown status kind",
        };
        self.logger.log(
            Status::Discard,
            super::logger::CAT_WARNING,
            &format!(
                "{what} is not available: this FMU steps synchronously, no step is ever pending"
            ),
        );
        Status::Discard
    }
}

impl<M: Model> Component for Instance<M> {
    fn logger(&self) -> &Logger {
        &self.logger
    }

    fn state(&self) -> MachineState {
        self.machine
    }

    fn model_identifier(&self) -> &'static str {
        M::MODEL_IDENTIFIER
    }

    fn check_call(&mut self, call: Call, function: &str) -> Result<(), Status> {
        self.logger
            .call(|| format!("{function} in state {}", self.machine.name()));
        if call.allowed_in(self.machine) {
            Ok(())
        } else {
            let why = if call == Call::CancelStep {
                "this FMU steps synchronously, so there is never a step in progress to cancel"
                    .to_string()
            } else {
                format!("not allowed in state {}", self.machine.name())
            };
            self.logger
                .error(&format!("{function}: illegal call sequence, {why}"));
            Err(Status::Error)
        }
    }

    fn fail(&mut self, message: &str) -> Status {
        self.flush();
        self.logger.error(message);
        self.machine = MachineState::Error;
        Status::Error
    }

    fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Status {
        match self.logger.set_debug_logging(on, categories) {
            Ok(()) => Status::Ok,
            Err(e) => {
                // An unknown category is the master's mistake, not the model's: refuse it
                // without ending the instance.
                self.logger.error(&format!("fmi2SetDebugLogging: {e}"));
                Status::Error
            }
        }
    }

    fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Status {
        if !start.is_finite() || stop.is_some_and(|s| !s.is_finite() || s < start) {
            return self.fail(&format!(
                "fmi2SetupExperiment: startTime {start} and stopTime {stop:?} are not a valid interval"
            ));
        }
        self.start_time = start;
        self.time = start;
        self.stop_time = stop;
        Status::Ok
    }

    fn enter_initialization_mode(&mut self) -> Status {
        self.machine = MachineState::InitializationMode;
        Status::Ok
    }

    fn exit_initialization_mode(&mut self) -> Status {
        let r = self.model.initialize(self.start_time, &mut self.log);
        self.flush();
        match r {
            Ok(()) => {
                self.time = self.start_time;
                self.machine = MachineState::StepComplete;
                Status::Ok
            }
            Err(e) => self.fail(&format!("fmi2ExitInitializationMode: {e}")),
        }
    }

    fn terminate(&mut self) -> Status {
        self.machine = MachineState::Terminated;
        Status::Ok
    }

    fn reset(&mut self) -> Status {
        self.model = M::new(&self.env);
        self.machine = MachineState::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.tunables_changed = false;
        self.log = Log::default();
        Status::Ok
    }

    fn get_real(&mut self, vr: &[u32], out: &mut [f64]) -> Status {
        self.get_values(VarType::Real, vr, out, |v, r| v.get_real(r))
    }

    fn get_integer(&mut self, vr: &[u32], out: &mut [i32]) -> Status {
        self.get_values(VarType::Integer, vr, out, |v, r| v.get_integer(r))
    }

    fn get_boolean(&mut self, vr: &[u32], out: &mut [bool]) -> Status {
        self.get_values(VarType::Boolean, vr, out, |v, r| v.get_boolean(r))
    }

    fn get_string(&mut self, vr: &[u32], out: &mut [*const c_char]) -> Status {
        let mut strings = Vec::with_capacity(vr.len());
        for r in vr {
            match self.model.vars().get_string(*r) {
                Some(s) => strings.push(CString::new(s.replace('\0', "")).expect("no NUL")),
                None => {
                    let msg = self.info(VarType::String, *r).err().unwrap_or_default();
                    return self.fail(&msg);
                }
            }
        }
        for (o, s) in out.iter_mut().zip(&strings) {
            *o = s.as_ptr();
        }
        self.strings = strings;
        Status::Ok
    }

    fn set_real(&mut self, vr: &[u32], values: &[f64]) -> Status {
        self.set_values(VarType::Real, vr, values, Some, |v, r, x| v.set_real(r, x))
    }

    fn set_integer(&mut self, vr: &[u32], values: &[i32]) -> Status {
        self.set_values(
            VarType::Integer,
            vr,
            values,
            |x| Some(f64::from(x)),
            |v, r, x| v.set_integer(r, x),
        )
    }

    fn set_boolean(&mut self, vr: &[u32], values: &[bool]) -> Status {
        self.set_values(
            VarType::Boolean,
            vr,
            values,
            |_| None,
            |v, r, x| v.set_boolean(r, x),
        )
    }

    fn set_string(&mut self, vr: &[u32], values: &[String]) -> Status {
        for r in vr {
            if let Err(msg) = self.check_set(VarType::String, *r, None) {
                return self.fail(&msg);
            }
        }
        for (r, x) in vr.iter().zip(values) {
            let v = self.info(VarType::String, *r).expect("checked above");
            self.model.vars_mut().set_string(*r, x);
            self.after_set(v);
        }
        Status::Ok
    }

    fn do_step(&mut self, t: f64, h: f64) -> Status {
        if !h.is_finite() || h <= 0.0 {
            return self.fail(&format!(
                "fmi2DoStep: communicationStepSize is {h}, it must be finite and > 0"
            ));
        }
        let tol = 1e-9 * self.time.abs().max(1.0);
        if !t.is_finite() || (t - self.time).abs() > tol {
            return self.fail(&format!(
                "fmi2DoStep: currentCommunicationPoint {t} does not match the FMU's time {}; \
                 this FMU does not roll back without fmi2SetFMUstate",
                self.time
            ));
        }
        if self.tunables_changed {
            let r = self.model.parameters_changed(&mut self.log);
            if let Err(e) = r {
                return self.fail(&format!("fmi2DoStep: applying the changed parameters: {e}"));
            }
            self.tunables_changed = false;
        }
        let r = self.model.do_step(t, h, &mut self.log);
        self.flush();
        match r {
            Ok(()) => {
                self.time = t + h;
                Status::Ok
            }
            Err(e) => self.fail(&format!("fmi2DoStep at t = {t}: {e}")),
        }
    }

    fn get_status(&mut self, kind: c_int) -> Status {
        self.not_pending(kind)
    }

    fn get_real_status(&mut self, kind: c_int, value: &mut f64) -> Status {
        if kind == FMI2_LAST_SUCCESSFUL_TIME {
            *value = self.time;
            Status::Ok
        } else {
            self.not_pending(kind)
        }
    }

    fn get_boolean_status(&mut self, kind: c_int, value: &mut bool) -> Status {
        if kind == FMI2_TERMINATED {
            // The FMU never asks the master to stop: a finished mission sits on the pad.
            *value = false;
            Status::Ok
        } else {
            self.not_pending(kind)
        }
    }

    fn get_fmu_state(
        &mut self,
        reuse: Option<&mut FmuStateBox>,
    ) -> Result<Option<FmuStateBox>, Status> {
        let snap = Box::new(self.snapshot());
        match reuse {
            Some(b) => {
                if b.owner != M::MODEL_IDENTIFIER {
                    return Err(self.fail(&format!(
                        "fmi2GetFMUstate: the state to overwrite belongs to {}, not to {}",
                        b.owner,
                        M::MODEL_IDENTIFIER
                    )));
                }
                b.snapshot = snap;
                Ok(None)
            }
            None => Ok(Some(FmuStateBox {
                magic: STATE_MAGIC,
                owner: M::MODEL_IDENTIFIER,
                snapshot: snap,
            })),
        }
    }

    fn set_fmu_state(&mut self, state: &FmuStateBox) -> Status {
        match state.snapshot.downcast_ref::<Snapshot<M>>() {
            Some(s) => {
                self.restore(s);
                Status::Ok
            }
            None => self.fail(&format!(
                "fmi2SetFMUstate: the state belongs to {}, not to {}",
                state.owner,
                M::MODEL_IDENTIFIER
            )),
        }
    }

    fn serialize_fmu_state(&mut self, state: &FmuStateBox) -> Result<Vec<u8>, Status> {
        let Some(s) = state.snapshot.downcast_ref::<Snapshot<M>>() else {
            return Err(self.fail(&format!(
                "fmi2SerializeFMUstate: the state belongs to {}, not to {}",
                state.owner,
                M::MODEL_IDENTIFIER
            )));
        };
        fmu_state::encode(s, M::MODEL_IDENTIFIER, M::GUID).map_err(|e| self.fail(&e))
    }

    fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<FmuStateBox, Status> {
        let snap: Snapshot<M> = fmu_state::decode(bytes, M::MODEL_IDENTIFIER, M::GUID)
            .map_err(|e| self.fail(&format!("fmi2DeSerializeFMUstate: {e}")))?;
        snap.model
            .validate_restored()
            .map_err(|e| self.fail(&format!("fmi2DeSerializeFMUstate: invalid state: {e}")))?;
        Ok(FmuStateBox {
            magic: STATE_MAGIC,
            owner: M::MODEL_IDENTIFIER,
            snapshot: Box::new(snap),
        })
    }
}

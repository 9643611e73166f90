//! One FMU instance: a model, the state machine around it, its logger and its clock.
//!
//! [`Instance`] is generic over the model; the exported functions see it as a
//! `dyn` [`Component`], so one shared library serves all three FMUs and the choice is
//! made once, in `fmi2Instantiate`, by the GUID the master passes.
//!
//! Everything here is safe Rust: the exported functions in `mod.rs` turn pointers into
//! slices and strings before calling in.
//!
//! Values: a set is checked whole before anything is applied (the variable exists with
//! that type, may be set in this state, is finite and within its min/max), so a refused
//! call changes nothing. No NaN or infinity is ever reported with fmi2OK: a step (or an
//! initialization) that leaves a Real output non-finite fails naming the output, and
//! fmi2GetReal refuses to return one (after a failed step the values are for debugging
//! only). A step past the `stopTime` given to fmi2SetupExperiment is refused, as the
//! standard requires.

use super::fmu_state::{self, Snapshot};
use super::logger::Logger;
use super::state_machine::{may_set, settable_mask, Call, MachineState};
use super::status::Status;
use super::types::{
    Fmi2Boolean, FMI2_DO_STEP_STATUS, FMI2_FALSE, FMI2_LAST_SUCCESSFUL_TIME, FMI2_PENDING_STATUS,
    FMI2_TERMINATED, FMI2_TRUE,
};
use crate::model::{Causality, Environment, Log, Model, VarType, VariableAccess, VariableInfo};
use std::any::{Any, TypeId};
use std::ffi::{c_char, c_int, CString};
use std::sync::Mutex;

/// An FMU state handed to the master by `fmi2GetFMUstate`.
pub struct FmuStateBox {
    pub(super) magic: u64,
    pub(super) owner: &'static str,
    pub(super) snapshot: Box<dyn Any + Send>,
}

/// Marks a live [`FmuStateBox`], so that a pointer the master made up is refused.
pub const STATE_MAGIC: u64 = 0x5146_4d55_5354_4154;

/// What the set and get paths need to know about a model's variables, computed once per
/// model type from its generated table: where each value reference is, in which states
/// its variable may be set ([`settable_mask`], the rules of [`may_set`]), and which Real
/// variables are outputs (checked for finiteness after every step).
struct VarTable {
    /// Per [`VarType`] (in the order Real, Integer, Boolean, String): value reference to
    /// position in `VariableAccess::variables()`.
    lookup: [Lookup; 4],
    /// Per position in `variables()`: the states it may be set in, one bit each.
    settable: Vec<u8>,
    /// The Real outputs (to name the one that is not finite).
    real_outputs: Vec<&'static VariableInfo>,
}

enum Lookup {
    /// `index[vr]` is the position + 1, 0 for none.
    Dense(Vec<u16>),
    /// Sorted (vr, position) pairs, for value references too large to index.
    Sparse(Vec<(u32, usize)>),
}

fn type_slot(ty: VarType) -> usize {
    match ty {
        VarType::Real => 0,
        VarType::Integer => 1,
        VarType::Boolean => 2,
        VarType::String => 3,
    }
}

impl VarTable {
    fn build(vars: &'static [VariableInfo]) -> VarTable {
        let lookup = [
            VarType::Real,
            VarType::Integer,
            VarType::Boolean,
            VarType::String,
        ]
        .map(|ty| {
            let mine: Vec<(u32, usize)> = vars
                .iter()
                .enumerate()
                .filter(|(_, v)| v.ty == ty)
                .map(|(i, v)| (v.value_reference, i))
                .collect();
            let max = mine.iter().map(|(r, _)| *r as usize).max().unwrap_or(0);
            if max < 4096 && vars.len() < usize::from(u16::MAX) {
                let mut d = vec![0u16; max + 1];
                for (r, i) in &mine {
                    d[*r as usize] = (*i + 1) as u16;
                }
                Lookup::Dense(d)
            } else {
                let mut s = mine;
                s.sort_unstable();
                Lookup::Sparse(s)
            }
        });
        let real_outputs: Vec<&'static VariableInfo> = vars
            .iter()
            .filter(|v| v.ty == VarType::Real && v.causality == Causality::Output)
            .collect();
        VarTable {
            lookup,
            settable: vars.iter().map(settable_mask).collect(),
            real_outputs,
        }
    }

    fn index(&self, ty: VarType, vr: u32) -> Option<usize> {
        match &self.lookup[type_slot(ty)] {
            Lookup::Dense(d) => match d.get(vr as usize) {
                Some(&i) if i > 0 => Some(usize::from(i) - 1),
                _ => None,
            },
            Lookup::Sparse(s) => s
                .binary_search_by_key(&vr, |(r, _)| *r)
                .ok()
                .map(|k| s[k].1),
        }
    }

    /// The table of model `M`, built on first use and kept for the life of the process
    /// (one per model type, so instances share it).
    fn of<M: Model>() -> &'static VarTable {
        static TABLES: Mutex<Vec<(TypeId, &'static VarTable)>> = Mutex::new(Vec::new());
        let id = TypeId::of::<M>();
        let mut tables = TABLES.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, t)) = tables.iter().find(|(i, _)| *i == id) {
            return t;
        }
        let t: &'static VarTable = Box::leak(Box::new(VarTable::build(M::Vars::variables())));
        tables.push((id, t));
        t
    }
}

/// Whether `x` passes the value checks of fmi2Set for `v`: finite and within its min/max.
fn value_allowed(v: &VariableInfo, x: f64) -> bool {
    x.is_finite() && !v.min.is_some_and(|lo| x < lo) && !v.max.is_some_and(|hi| x > hi)
}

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
    fn get_boolean(&mut self, vr: &[u32], out: &mut [Fmi2Boolean]) -> Status;
    fn get_string(&mut self, vr: &[u32], out: &mut [*const c_char]) -> Status;
    fn set_real(&mut self, vr: &[u32], values: &[f64]) -> Status;
    fn set_integer(&mut self, vr: &[u32], values: &[i32]) -> Status;
    fn set_boolean(&mut self, vr: &[u32], values: &[Fmi2Boolean]) -> Status;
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
    /// The bytes of `state`; `function` names the exported function in messages.
    fn serialize_fmu_state(
        &mut self,
        function: &str,
        state: &FmuStateBox,
    ) -> Result<Vec<u8>, Status>;
    fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<FmuStateBox, Status>;
    fn model_identifier(&self) -> &'static str;
}

pub struct Instance<M: Model> {
    env: Environment,
    logger: Logger,
    table: &'static VarTable,
    model: M,
    machine: MachineState,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    /// A tunable parameter was set since the last step.
    tunables_changed: bool,
    /// In initialization mode: the outputs and InitialUnknowns were evaluated from the
    /// values set so far ([`Model::evaluate_initial`]), and nothing was set since.
    initial_current: bool,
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
            table: VarTable::of::<M>(),
            model,
            machine: MachineState::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            tunables_changed: false,
            initial_current: false,
            strings: Vec::new(),
            log: Log::default(),
        }
    }

    /// Sends what the model logged to the master; true if a warning to the master was
    /// among it (forwarded whatever the categories; fmi2ExitInitializationMode then
    /// returns fmi2Warning).
    fn flush(&mut self) -> bool {
        let mut to_master = false;
        for e in self.log.drain() {
            if e.to_master {
                to_master = true;
                self.logger.warning_always(&e.message);
            } else {
                self.logger.model_message(e.level, &e.message);
            }
        }
        to_master
    }

    /// `Ok`, or `Warning` after a warning to the master.
    fn ok_or_warning(warned: bool) -> Status {
        if warned {
            Status::Warning
        } else {
            Status::Ok
        }
    }

    fn no_variable(ty: VarType, vr: u32) -> String {
        format!(
            "{} has no {ty:?} variable with value reference {vr}",
            M::MODEL_IDENTIFIER
        )
    }

    /// Position of the variable in the generated table.
    fn index(&self, ty: VarType, vr: u32) -> Result<usize, String> {
        self.table
            .index(ty, vr)
            .ok_or_else(|| Self::no_variable(ty, vr))
    }

    /// Whether `vr` may be set to `value` now: the path every accepted value takes, a
    /// table look-up and the range checks. [`Self::refusal`] says why not.
    #[inline]
    fn settable(&self, ty: VarType, vr: u32, value: Option<f64>) -> bool {
        let Some(i) = self.table.index(ty, vr) else {
            return false;
        };
        if self.table.settable[i] & self.machine.bit() == 0 {
            return false;
        }
        match value {
            None => true,
            Some(x) => value_allowed(&M::Vars::variables()[i], x),
        }
    }

    /// Why the snapshot `s` may not be restored, if it may not: every field checked as
    /// the call that set it checks it.
    ///
    /// - The clock: start time finite, stop time (if any) finite and not before it, the
    ///   instance time finite and within [start, stop] (with the tolerance of fmi2DoStep).
    /// - The state machine against the model: step complete and terminated need an
    ///   initialized model, instantiated and initialization mode an uninitialized one.
    /// - The model ([`Model::validate_restored`]): parameter checks of the initialization,
    ///   internal copies, internal state.
    /// - Every input and parameter value passes the checks of fmi2Set (finite, within the
    ///   description's min/max) and, once initialized, the tunables the model's checks
    ///   ([`Model::check_tunables`]).
    fn check_restored(s: &Snapshot<M>) -> Result<(), String> {
        if !s.start_time.is_finite() {
            return Err(format!("the start time is {}", s.start_time));
        }
        if let Some(stop) = s.stop_time {
            if !stop.is_finite() || stop < s.start_time {
                return Err(format!(
                    "the stop time is {stop}, not a finite time after the start time {}",
                    s.start_time
                ));
            }
        }
        let late = |t: f64| {
            s.stop_time
                .is_some_and(|stop| t > stop + 1e-9 * stop.abs().max(1.0))
        };
        if !s.time.is_finite() || s.time < s.start_time || late(s.time) {
            return Err(format!(
                "the instance time is {}, outside [{}, {}]",
                s.time,
                s.start_time,
                s.stop_time.unwrap_or(f64::INFINITY)
            ));
        }
        let initialized = s.model.is_initialized();
        let consistent = match s.machine {
            MachineState::StepComplete | MachineState::StepFailed | MachineState::Terminated => {
                initialized
            }
            MachineState::Instantiated => !initialized,
            // A get in initialization mode evaluates the initial values, which builds the
            // model from the values set so far ([`Model::evaluate_initial`]).
            MachineState::InitializationMode | MachineState::Error => true,
        };
        if !consistent {
            return Err(format!(
                "the state is {} but the model {}",
                s.machine.name(),
                if initialized {
                    "is already initialized"
                } else {
                    "was never initialized"
                }
            ));
        }
        // In initialization mode what a get built is provisional: fmi2ExitInitializationMode
        // builds the model again from the variables (checked below), so only a model past
        // initialization must agree with them.
        if matches!(
            s.machine,
            MachineState::StepComplete | MachineState::StepFailed | MachineState::Terminated
        ) {
            s.model.validate_restored().map_err(|e| e.to_string())?;
        }
        let vars = s.model.vars();
        for v in M::Vars::variables() {
            if !matches!(v.causality, Causality::Input | Causality::Parameter) {
                continue;
            }
            let x = match v.ty {
                VarType::Real => vars.get_real(v.value_reference),
                VarType::Integer => vars.get_integer(v.value_reference).map(f64::from),
                VarType::Boolean | VarType::String => None,
            };
            if let Some(x) = x {
                if !value_allowed(v, x) {
                    return Err(format!(
                        "'{}' is {x}, outside its range [{}, {}] or not finite",
                        v.name,
                        v.min.unwrap_or(f64::NEG_INFINITY),
                        v.max.unwrap_or(f64::INFINITY)
                    ));
                }
            }
        }
        if initialized {
            M::check_tunables(vars).map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    /// Why `vr` may not be set to `value` now.
    #[cold]
    fn refusal(&self, ty: VarType, vr: u32, value: Option<f64>) -> String {
        let i = match self.index(ty, vr) {
            Ok(i) => i,
            Err(e) => return e,
        };
        let v = &M::Vars::variables()[i];
        if let Err(e) = may_set(v, self.machine) {
            return e;
        }
        match value {
            Some(x) if !x.is_finite() => {
                format!("'{}' set to {x}: values must be finite", v.name)
            }
            Some(x) => format!(
                "'{}' set to {x}, outside its range [{}, {}]",
                v.name,
                v.min.unwrap_or(f64::NEG_INFINITY),
                v.max.unwrap_or(f64::INFINITY)
            ),
            None => format!(
                "'{}' cannot be set in state {}",
                v.name,
                self.machine.name()
            ),
        }
    }

    /// A set of a tunable parameter in step complete takes effect at the next step.
    fn after_set(&mut self, ty: VarType, vr: u32) {
        if self.machine == MachineState::StepComplete
            && self
                .table
                .index(ty, vr)
                .is_some_and(|i| M::Vars::variables()[i].causality == Causality::Parameter)
        {
            self.tunables_changed = true;
        }
    }

    /// In initialization mode, evaluates the outputs and InitialUnknowns before a get if a
    /// value was set since they were last evaluated, so that a get returns what the
    /// variable will hold right after fmi2ExitInitializationMode. What the model logs is
    /// dropped when it succeeds (fmi2ExitInitializationMode evaluates again and logs it
    /// then); a failure (a parameter out of what the model accepts) is fmi2Error naming
    /// the parameter, as fmi2ExitInitializationMode would answer.
    fn evaluate_initial(&mut self, ty: VarType) -> Result<(), Status> {
        if self.machine != MachineState::InitializationMode || self.initial_current {
            return Ok(());
        }
        let mut scratch = Log::default();
        match self.model.evaluate_initial(self.start_time, &mut scratch) {
            Ok(()) => {
                self.initial_current = true;
                Ok(())
            }
            Err(e) => {
                self.log.extend(scratch);
                Err(self.fail(&format!(
                    "fmi2Get{ty:?} in initialization mode: the initial values cannot be \
                     computed from the values set so far: {e}"
                )))
            }
        }
    }

    fn get_values<T: Copy, U>(
        &mut self,
        ty: VarType,
        vr: &[u32],
        out: &mut [U],
        get: impl Fn(&M::Vars, u32) -> Option<T>,
        convert: impl Fn(T) -> U,
    ) -> Status {
        if let Err(s) = self.evaluate_initial(ty) {
            return s;
        }
        for (r, o) in vr.iter().zip(out.iter_mut()) {
            match get(self.model.vars(), *r) {
                Some(x) => *o = convert(x),
                None => return self.fail(&Self::no_variable(ty, *r)),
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
            if !self.settable(ty, *r, as_f64(*x)) {
                let msg = self.refusal(ty, *r, as_f64(*x));
                return self.fail(&msg);
            }
        }
        if self.sets_tunable(ty, vr) {
            // The model's own checks of its tunables, on a copy with the new values.
            let mut trial = self.model.vars().clone();
            for (r, x) in vr.iter().zip(values) {
                set(&mut trial, *r, *x);
            }
            if let Err(e) = M::check_tunables(&trial) {
                return self.fail(&format!(
                    "fmi2Set{ty:?}: {e}; the tunable parameter keeps its value"
                ));
            }
        }
        for (r, x) in vr.iter().zip(values) {
            let done = set(self.model.vars_mut(), *r, *x);
            debug_assert!(done);
            self.after_set(ty, *r);
        }
        self.initial_current = false;
        Status::Ok
    }

    /// Whether this set changes a tunable parameter after initialization.
    fn sets_tunable(&self, ty: VarType, vr: &[u32]) -> bool {
        self.machine == MachineState::StepComplete
            && vr.iter().any(|r| {
                self.table
                    .index(ty, *r)
                    .is_some_and(|i| M::Vars::variables()[i].causality == Causality::Parameter)
            })
    }

    /// The first Real output that is NaN or infinite, with its value.
    fn non_finite_output(&self) -> Option<(&'static str, f64)> {
        let vars = self.model.vars();
        // One generated test for all outputs on the path taken after every step; the
        // search by value reference only when it fails.
        if vars.real_outputs_finite() {
            return None;
        }
        self.table.real_outputs.iter().find_map(|v| {
            let x = vars.get_real(v.value_reference)?;
            (!x.is_finite()).then_some((v.name, x))
        })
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
        self.initial_current = false;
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
        self.initial_current = false;
        Status::Ok
    }

    fn exit_initialization_mode(&mut self) -> Status {
        let r = self.model.initialize(self.start_time, &mut self.log);
        // A warning to the master (the shipped calibration missing, say) makes the call
        // return fmi2Warning, and reaches the master in every logging configuration.
        let warned = self.flush();
        if let Err(e) = r {
            return self.fail(&format!("fmi2ExitInitializationMode: {e}"));
        }
        if let Some((name, x)) = self.non_finite_output() {
            return self.fail(&format!(
                "fmi2ExitInitializationMode: output '{name}' is {x} at the start time; \
                 the parameters or start values are outside what the model can compute"
            ));
        }
        self.time = self.start_time;
        self.machine = MachineState::StepComplete;
        Self::ok_or_warning(warned)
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
        let s = self.get_values(VarType::Real, vr, out, |v, r| v.get_real(r), |x| x);
        if s != Status::Ok {
            return s;
        }
        // Never hand out a NaN or an infinity with fmi2OK: after a failed step the
        // variables may hold them (the values are then for debugging only).
        match vr.iter().zip(out.iter()).find(|(_, x)| !x.is_finite()) {
            None => Status::Ok,
            Some((r, x)) => {
                let name = self
                    .table
                    .index(VarType::Real, *r)
                    .map_or("?", |i| M::Vars::variables()[i].name);
                let msg = format!(
                    "fmi2GetReal: '{name}' is {x}; the instance cannot provide a valid value \
                     (state {})",
                    self.machine.name()
                );
                self.fail(&msg)
            }
        }
    }

    fn get_integer(&mut self, vr: &[u32], out: &mut [i32]) -> Status {
        self.get_values(VarType::Integer, vr, out, |v, r| v.get_integer(r), |x| x)
    }

    fn get_boolean(&mut self, vr: &[u32], out: &mut [Fmi2Boolean]) -> Status {
        self.get_values(
            VarType::Boolean,
            vr,
            out,
            |v, r| v.get_boolean(r),
            |b| if b { FMI2_TRUE } else { FMI2_FALSE },
        )
    }

    fn get_string(&mut self, vr: &[u32], out: &mut [*const c_char]) -> Status {
        let mut strings = Vec::with_capacity(vr.len());
        for r in vr {
            match self.model.vars().get_string(*r) {
                Some(s) => strings.push(CString::new(s.replace('\0', "")).expect("no NUL")),
                None => return self.fail(&Self::no_variable(VarType::String, *r)),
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

    fn set_boolean(&mut self, vr: &[u32], values: &[Fmi2Boolean]) -> Status {
        self.set_values(
            VarType::Boolean,
            vr,
            values,
            |_| None,
            |v, r, x| v.set_boolean(r, x != FMI2_FALSE),
        )
    }

    fn set_string(&mut self, vr: &[u32], values: &[String]) -> Status {
        for r in vr {
            if !self.settable(VarType::String, *r, None) {
                let msg = self.refusal(VarType::String, *r, None);
                return self.fail(&msg);
            }
        }
        for (r, x) in vr.iter().zip(values) {
            self.model.vars_mut().set_string(*r, x);
            self.after_set(VarType::String, *r);
        }
        self.initial_current = false;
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
        if let Some(stop) = self.stop_time {
            // FMI 2.0, fmi2SetupExperiment: "if the environment tries to compute past
            // stopTime the FMU has to return fmi2Error".
            if t + h > stop + 1e-9 * stop.abs().max(1.0) {
                return self.fail(&format!(
                    "fmi2DoStep: the step from {t} to {} ends after stopTime = {stop}, set by \
                     fmi2SetupExperiment",
                    t + h
                ));
            }
        }
        if self.tunables_changed {
            let r = self.model.parameters_changed(&mut self.log);
            if let Err(e) = r {
                return self.fail(&format!("fmi2DoStep: applying the changed parameters: {e}"));
            }
            self.tunables_changed = false;
        }
        let r = self.model.do_step(t, h, &mut self.log);
        // A warning to the master is forwarded whatever the categories, but the step itself
        // went well: fmi2OK. Some masters (OMSimulator) end the simulation on an
        // fmi2Warning from fmi2DoStep.
        self.flush();
        if let Err(e) = r {
            return self.fail(&format!("fmi2DoStep at t = {t}: {e}"));
        }
        if let Some((name, x)) = self.non_finite_output() {
            return self.fail(&format!(
                "fmi2DoStep at t = {t}: output '{name}' is {x} after the step; the inputs or \
                 parameters are outside what the model can compute"
            ));
        }
        self.time = t + h;
        Status::Ok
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
                if let Err(e) = Self::check_restored(s) {
                    // Nothing restored: the model, its clock and parameters stay as they were.
                    return self.fail(&format!("fmi2SetFMUstate: invalid state: {e}"));
                }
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

    fn serialize_fmu_state(
        &mut self,
        function: &str,
        state: &FmuStateBox,
    ) -> Result<Vec<u8>, Status> {
        let Some(s) = state.snapshot.downcast_ref::<Snapshot<M>>() else {
            return Err(self.fail(&format!(
                "{function}: the state belongs to {}, not to {}",
                state.owner,
                M::MODEL_IDENTIFIER
            )));
        };
        fmu_state::encode(s, M::MODEL_IDENTIFIER, M::GUID)
            .map_err(|e| self.fail(&format!("{function}: {e}")))
    }

    fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<FmuStateBox, Status> {
        let snap: Snapshot<M> = fmu_state::decode(bytes, M::MODEL_IDENTIFIER, M::GUID)
            .map_err(|e| self.fail(&format!("fmi2DeSerializeFMUstate: {e}")))?;
        Self::check_restored(&snap)
            .map_err(|e| self.fail(&format!("fmi2DeSerializeFMUstate: invalid state: {e}")))?;
        Ok(FmuStateBox {
            magic: STATE_MAGIC,
            owner: M::MODEL_IDENTIFIER,
            snapshot: Box::new(snap),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_model::Drain;

    fn stepped() -> Instance<Drain> {
        let logger = Logger::new(None, std::ptr::null_mut(), "t", &[], false);
        let mut i = Instance::<Drain>::new(Environment::default(), logger);
        assert_eq!(i.setup_experiment(0.0, Some(10.0)), Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Status::Ok);
        i.model.vars_mut().power = 100.0; // so that every step changes the level
        assert_eq!(i.exit_initialization_mode(), Status::Ok);
        assert_eq!(i.do_step(0.0, 0.01), Status::Ok);
        i
    }

    #[test]
    fn set_fmu_state_refuses_a_forged_in_memory_state_and_restores_nothing() {
        type Forge = fn(&mut Snapshot<Drain>);
        let forgeries: [(&str, Forge); 4] = [
            ("NaN clock", |s| s.time = f64::NAN),
            ("clock after stop", |s| s.time = 11.0),
            ("NaN stop time", |s| s.stop_time = Some(f64::NAN)),
            ("step complete, never initialized", |s| {
                s.model = Drain::new(&Environment::default())
            }),
        ];
        for (what, forge) in forgeries {
            let mut i = stepped();
            let mut state = i.get_fmu_state(None).unwrap().unwrap();
            let level_then = i.model.vars().level;
            assert_eq!(i.do_step(0.01, 0.01), Status::Ok);
            let level = i.model.vars().level;
            assert!(level < level_then);
            forge(state.snapshot.downcast_mut::<Snapshot<Drain>>().unwrap());
            assert_eq!(i.set_fmu_state(&state), Status::Error, "{what}");
            // Nothing was restored: the clock and the model are those after the 2nd step.
            assert_eq!(i.time, 0.02, "{what}");
            assert_eq!(i.model.vars().level, level, "{what}");
            assert!(i.model.is_initialized(), "{what}");
        }
        // The unforged state restores.
        let mut i = stepped();
        let state = i.get_fmu_state(None).unwrap().unwrap();
        assert_eq!(i.do_step(0.01, 0.01), Status::Ok);
        assert_eq!(i.set_fmu_state(&state), Status::Ok);
        assert_eq!(i.time, 0.01);
    }
}

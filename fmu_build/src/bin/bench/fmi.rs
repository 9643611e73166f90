//! The three FMUs and one instance of each, called through the C ABI their libraries
//! export (the FMI layer linked into this binary; `fmi2Instantiate` is each FMU crate's
//! `fmi2_export::instantiate` for its model).

use quadfmu::fmi2::types::{
    CallbackFunctions, CallbackLogger, Fmi2Boolean, Fmi2Component, Fmi2ComponentEnvironment,
    Fmi2FmuState, Fmi2StatusRaw, Fmi2String, FMI2_CO_SIMULATION, FMI2_FALSE, FMI2_TRUE,
};
use quadfmu::fmi2::{
    fmi2DoStep, fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2FreeFMUstate,
    fmi2FreeInstance, fmi2GetBoolean, fmi2GetFMUstate, fmi2GetReal, fmi2SerializedFMUstateSize,
    fmi2SetBoolean, fmi2SetFMUstate, fmi2SetReal, fmi2SetupExperiment,
};
use quadfmu::model::{Model, VariableAccess, VariableInfo};
use std::ffi::{c_char, c_int, CStr, CString};
use std::path::Path;

/// The communication step size of every run of the bench (s).
pub const H: f64 = 0.002;
const STATUS: [&str; 6] = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"];

/// The signature of `fmi2Instantiate`.
type Instantiate = unsafe fn(
    Fmi2String,
    c_int,
    Fmi2String,
    Fmi2String,
    *const CallbackFunctions,
    Fmi2Boolean,
    Fmi2Boolean,
) -> Fmi2Component;

/// One of the three FMUs.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Which {
    Plant,
    Controller,
    Battery,
}

impl Which {
    pub const ALL: [Which; 3] = [Which::Plant, Which::Controller, Which::Battery];

    pub fn name(self) -> &'static str {
        match self {
            Which::Plant => "QuadPlant",
            Which::Controller => "QuadController",
            Which::Battery => "RintBattery",
        }
    }

    pub fn parse(s: &str) -> Option<Which> {
        Which::ALL.into_iter().find(|w| w.name() == s)
    }

    pub fn guid(self) -> &'static str {
        match self {
            Which::Plant => quadfmu::fmu::quad_plant::QuadPlant::GUID,
            Which::Controller => quadfmu::fmu::quad_controller::QuadController::GUID,
            Which::Battery => quadfmu::fmu::rint_battery::RintBattery::GUID,
        }
    }

    /// The model's `fmi2Instantiate` (what its FMU crate exports).
    fn instantiate(self) -> Instantiate {
        match self {
            Which::Plant => quadfmu::fmi2::instantiate::<quadfmu::fmu::quad_plant::QuadPlant>,
            Which::Controller => {
                quadfmu::fmi2::instantiate::<quadfmu::fmu::quad_controller::QuadController>
            }
            Which::Battery => quadfmu::fmi2::instantiate::<quadfmu::fmu::rint_battery::RintBattery>,
        }
    }

    pub fn variables(self) -> &'static [VariableInfo] {
        match self {
            Which::Plant => quadfmu::fmu::quad_plant::PlantVars::variables(),
            Which::Controller => quadfmu::fmu::quad_controller::ControllerVars::variables(),
            Which::Battery => quadfmu::fmu::rint_battery::BatteryVars::variables(),
        }
    }

    pub fn var(self, name: &str) -> &'static VariableInfo {
        self.variables()
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.name()))
    }
}

/// The logger every bench instance gets: prints what reaches it (errors, with logging off).
unsafe extern "C" fn print_log(
    _env: Fmi2ComponentEnvironment,
    instance: *const c_char,
    status: Fmi2StatusRaw,
    category: *const c_char,
    message: *const c_char,
) {
    let s = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: the library passes NUL-terminated strings valid for the call.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let st = STATUS.get(status as usize).copied().unwrap_or("?");
    eprintln!("[{}] {st} {}: {}", s(instance), s(category), s(message));
}

fn callbacks() -> Box<CallbackFunctions> {
    type Fixed = unsafe extern "C" fn(
        Fmi2ComponentEnvironment,
        *const c_char,
        Fmi2StatusRaw,
        *const c_char,
        *const c_char,
    );
    // SAFETY: on the x86-64 System V and AArch64 ABIs a call through the variadic
    // prototype passes the five fixed arguments exactly as a call to this non-variadic
    // function expects them (the library never passes variadic arguments: its messages
    // contain no conversions). This is what every master written without C varargs does.
    let logger: CallbackLogger = unsafe { std::mem::transmute::<Fixed, CallbackLogger>(print_log) };
    Box::new(CallbackFunctions {
        logger: Some(logger),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    })
}

/// One instance, created and initialized through the C API.
pub struct Inst {
    pub which: Which,
    c: Fmi2Component,
    _callbacks: Box<CallbackFunctions>,
}

/// `Ok` for fmi2OK, else an error naming the FMU, the call and the status.
pub fn check(which: Which, what: &str, s: Fmi2StatusRaw) -> Result<(), String> {
    if s == 0 {
        Ok(())
    } else {
        Err(format!(
            "{}: {what} returned fmi2{}",
            which.name(),
            STATUS.get(s as usize).copied().unwrap_or("?")
        ))
    }
}

impl Inst {
    pub fn new(which: Which, resources: &Path, name: &str) -> Result<Inst, String> {
        let cb = callbacks();
        let cname = CString::new(name).expect("no NUL");
        let guid = CString::new(which.guid()).expect("no NUL");
        let uri = CString::new(format!("file://{}", resources.display())).expect("no NUL");
        // SAFETY: valid NUL-terminated strings and callbacks that outlive the instance.
        let c = unsafe {
            (which.instantiate())(
                cname.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                uri.as_ptr(),
                &*cb,
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        if c.is_null() {
            return Err(format!("{}: fmi2Instantiate returned NULL", which.name()));
        }
        let i = Inst {
            which,
            c,
            _callbacks: cb,
        };
        // SAFETY: a live instance.
        unsafe {
            check(
                which,
                "fmi2SetupExperiment",
                fmi2SetupExperiment(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
            )?;
            check(
                which,
                "fmi2EnterInitializationMode",
                fmi2EnterInitializationMode(c),
            )?;
            check(
                which,
                "fmi2ExitInitializationMode",
                fmi2ExitInitializationMode(c),
            )?;
        }
        Ok(i)
    }

    pub fn set_reals(&self, vr: &[u32], x: &[f64]) -> Fmi2StatusRaw {
        // SAFETY: arrays of vr.len() elements.
        unsafe { fmi2SetReal(self.c, vr.as_ptr(), vr.len(), x.as_ptr()) }
    }

    pub fn set_bools(&self, vr: &[u32], x: &[c_int]) -> Fmi2StatusRaw {
        // SAFETY: arrays of vr.len() elements.
        unsafe { fmi2SetBoolean(self.c, vr.as_ptr(), vr.len(), x.as_ptr()) }
    }

    pub fn get_reals(&self, vr: &[u32], x: &mut [f64]) -> Fmi2StatusRaw {
        // SAFETY: arrays of vr.len() elements.
        unsafe { fmi2GetReal(self.c, vr.as_ptr(), vr.len(), x.as_mut_ptr()) }
    }

    pub fn get_bools(&self, vr: &[u32], x: &mut [c_int]) -> Fmi2StatusRaw {
        // SAFETY: arrays of vr.len() elements.
        unsafe { fmi2GetBoolean(self.c, vr.as_ptr(), vr.len(), x.as_mut_ptr()) }
    }

    pub fn step(&self, t: f64) -> Fmi2StatusRaw {
        // SAFETY: a live instance.
        unsafe { fmi2DoStep(self.c, t, H, FMI2_TRUE) }
    }

    pub fn get_state(&self) -> Result<Fmi2FmuState, String> {
        let mut s: Fmi2FmuState = std::ptr::null_mut();
        // SAFETY: a live instance and a valid slot.
        check(self.which, "fmi2GetFMUstate", unsafe {
            fmi2GetFMUstate(self.c, &mut s)
        })?;
        Ok(s)
    }

    pub fn set_state(&self, s: Fmi2FmuState) -> Result<(), String> {
        // SAFETY: a state of this library.
        check(self.which, "fmi2SetFMUstate", unsafe {
            fmi2SetFMUstate(self.c, s)
        })
    }

    pub fn free_state(&self, mut s: Fmi2FmuState) {
        // SAFETY: a state of this library, freed once.
        unsafe { fmi2FreeFMUstate(self.c, &mut s) };
    }

    pub fn serialized_size(&self) -> Result<usize, String> {
        let s = self.get_state()?;
        let mut n = 0usize;
        // SAFETY: a state of this library and a valid out pointer.
        let r = unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut n) };
        self.free_state(s);
        check(self.which, "fmi2SerializedFMUstateSize", r)?;
        Ok(n)
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: a live instance, freed once.
        unsafe { fmi2FreeInstance(self.c) };
    }
}

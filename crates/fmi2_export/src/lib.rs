//! A generic FMI 2.0 co-simulation export layer: every function of `fmi2Functions.h` for
//! CS, and the only `extern "C"` and `unsafe` code of the workspace. It names no model: a
//! model is plain Rust implementing [`model::Model`], and an FMU crate (a cdylib) exports it
//! with one line,
//!
//! ```ignore
//! fmi2_export::export_fmu!(quad_models::fmu::rint_battery::RintBattery);
//! ```
//!
//! Each exported function does three things and nothing else: turn the C arguments into
//! safe Rust values (refusing null pointers and invalid strings with a log line), run the
//! call on the instance inside `catch_unwind` so no panic crosses the boundary, and map the
//! result to an `fmi2Status`. A caught panic goes to the FMU's logger only: a panic hook,
//! silent inside FMU calls, keeps it (and its backtrace) off the master's stderr.
//!
//! - [`model`]: the contract with the models ([`model::Model`], the generated variable
//!   tables' [`model::VariableAccess`], the log they return).
//! - [`state_machine`]: the call-permission rules of the standard.
//! - [`instance`]: one instance: its state machine, its variables and the dispatch to the
//!   model; [`fmu_state`]: the serialized FMU states.
//! - [`logger`], [`status`], [`types`]: the logging callback, `fmi2Status`, the C types.
//!
//! Every function but `fmi2Instantiate` works on an instance whatever its model, so it is
//! defined here once; `fmi2Instantiate` is the one place that knows the model, and
//! [`export_fmu!`] defines it in the FMU crate as a call of [`instantiate`]. The GUID the
//! master passes must be the model's (generated from its description), so a binary can
//! never run with a description it was not built from.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod fmu_state;
pub mod instance;
pub mod logger;
pub mod model;
pub mod state_machine;
pub mod status;
pub mod types;

#[cfg(test)]
mod test_model;

use instance::{Component, FmuStateBox, Instance, STATE_MAGIC};
use logger::Logger;
use model::{Environment, Model};
use state_machine::Call;
use status::Status;
use std::cell::Cell;
use std::ffi::{c_char, c_int, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::Once;
use types::*;

/// What `fmi2Component` points to.
struct Handle {
    magic: u64,
    component: Box<dyn Component>,
}

const HANDLE_MAGIC: u64 = 0x5146_4d55_494e_5354;

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

thread_local! {
    /// How many [`guarded`] calls are running on this thread (nested: a logger callback
    /// that calls back into the FMU).
    static IN_FMU_CALL: Cell<u32> = const { Cell::new(0) };
}

static PANIC_HOOK: Once = Once::new();

/// Installs, once per process, the panic hook that keeps the panics of FMU calls off the
/// master's stderr: a panic inside [`guarded`] is silent (its message goes to the FMU's
/// logger, by the caller), any other panic goes to the hook that was installed
/// before (the default one prints it), so a host application's own panics still print.
/// The hook is process-global (per copy of the Rust runtime, so per loaded library).
fn install_panic_hook() {
    PANIC_HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let silent = IN_FMU_CALL.try_with(|n| n.get() > 0).unwrap_or(false);
            if !silent {
                previous(info);
            }
        }));
    });
}

/// `f` inside `catch_unwind`, with the panic hook silent for it: a panic becomes
/// `Err(its message)`, for the caller to log through the FMU's logger.
fn guarded<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    install_panic_hook();
    IN_FMU_CALL.with(|n| n.set(n.get() + 1));
    let r = catch_unwind(AssertUnwindSafe(f));
    IN_FMU_CALL.with(|n| n.set(n.get() - 1));
    r.map_err(|p| panic_message(&*p))
}

/// # Safety
/// `c` is null or a pointer returned by `fmi2Instantiate` and not yet freed.
unsafe fn handle<'a>(c: Fmi2Component) -> Option<&'a mut Handle> {
    // SAFETY: per the caller's contract the pointer is null or a live Handle.
    let h = unsafe { (c as *mut Handle).as_mut()? };
    (h.magic == HANDLE_MAGIC).then_some(h)
}

/// Runs `f` on the instance behind `c` after the state-machine check for `call`, with
/// panics caught and turned into fmi2Error.
///
/// # Safety
/// As [`handle`].
unsafe fn run(
    c: Fmi2Component,
    function: &'static str,
    call: Call,
    f: impl FnOnce(&mut dyn Component) -> Status,
) -> Fmi2StatusRaw {
    // SAFETY: forwarded contract.
    let Some(h) = (unsafe { handle(c) }) else {
        return Status::Error.raw();
    };
    let r = guarded(|| {
        if let Err(s) = h.component.check_call(call, function) {
            return s;
        }
        f(&mut *h.component)
    });
    match r {
        Ok(s) => s.raw(),
        Err(p) => {
            let msg = format!("{function}: internal error: {p}");
            let _ = guarded(|| h.component.fail(&msg));
            Status::Error.raw()
        }
    }
}

/// A slice from a C array, `None` for a null pointer with a non-zero length.
///
/// # Safety
/// A non-null `p` points to `n` valid elements.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: the caller promises n valid elements.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// # Safety
/// As [`slice`], for writing.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: the caller promises n valid, exclusively ours elements.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// # Safety
/// `s` is null or a NUL-terminated string.
unsafe fn string(s: *const c_char) -> Option<Result<String, String>> {
    if s.is_null() {
        return None;
    }
    // SAFETY: the caller promises a NUL-terminated string.
    let c = unsafe { CStr::from_ptr(s) };
    Some(
        c.to_str()
            .map(str::to_owned)
            .map_err(|e| format!("string is not UTF-8: {e}")),
    )
}

fn null_array(c: &mut dyn Component, function: &str, what: &str, n: usize) -> Status {
    c.fail(&format!(
        "{function}: {what} is a null pointer but nvr = {n}"
    ))
}

/// The directory a `fmuResourceLocation` URI names (`file:///a/b`, `file:/a/b`,
/// `file://localhost/a/b`, percent-encoded), or `None` for anything else. The scheme and
/// the host are case-insensitive (RFC 3986, sections 3.1 and 3.2.2): `FILE:///a/b` and
/// `file://LOCALHOST/a/b` are the same location.
pub fn resource_dir_from_uri(uri: &str) -> Option<PathBuf> {
    let scheme = uri.get(..5)?;
    if !scheme.eq_ignore_ascii_case("file:") {
        return None;
    }
    let rest = &uri[5..];
    let path = if let Some(r) = rest.strip_prefix("//") {
        let slash = r.find('/')?;
        let host = &r[..slash];
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return None;
        }
        &r[slash..]
    } else {
        rest
    };
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let path = String::from_utf8(out).ok()?;
    Some(PathBuf::from(native_path(&path, cfg!(windows))))
}

/// A URI's path as a path of the platform: on Windows, `/C:/dir` (how a `file:` URI writes
/// a drive letter, RFC 8089 appendix E.2) is `C:/dir`; elsewhere the path is unchanged.
fn native_path(path: &str, windows: bool) -> &str {
    let b = path.as_bytes();
    if windows && b.len() >= 3 && b[0] == b'/' && b[1].is_ascii_alphabetic() && b[2] == b':' {
        &path[1..]
    } else {
        path
    }
}

// ---------------------------------------------------------------------------------------
// Inquire version numbers and set debug logging
// ---------------------------------------------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n_categories: usize,
    categories: *const Fmi2String,
) -> Fmi2StatusRaw {
    // SAFETY: FMI calling contract for the arguments.
    unsafe {
        run(c, "fmi2SetDebugLogging", Call::SetDebugLogging, |comp| {
            let Some(cats) = slice(categories, n_categories) else {
                return null_array(comp, "fmi2SetDebugLogging", "categories", n_categories);
            };
            let mut names = Vec::with_capacity(cats.len());
            for p in cats {
                match string(*p) {
                    Some(Ok(s)) => names.push(s),
                    _ => {
                        comp.logger()
                            .error("fmi2SetDebugLogging: a category is null or not UTF-8");
                        return Status::Error;
                    }
                }
            }
            comp.set_debug_logging(logging_on != FMI2_FALSE, &names)
        })
    }
}

// ---------------------------------------------------------------------------------------
// Creation and destruction
// ---------------------------------------------------------------------------------------

/// `fmi2Instantiate` for the model `M`: the body of the function [`export_fmu!`] exports.
///
/// # Safety
/// FMI 2.0 calling contract: strings are null or NUL-terminated, `functions` is null or
/// valid for the instance's life.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: Model>(
    instance_name: Fmi2String,
    fmu_type: c_int,
    fmu_guid: Fmi2String,
    fmu_resource_location: Fmi2String,
    functions: *const CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let r = guarded(|| {
        // SAFETY: FMI contract: null or valid for the instance's life.
        let functions = unsafe { functions.as_ref() };
        let (callback, env) = functions
            .map(|f| (f.logger, f.component_environment))
            .unwrap_or((None, std::ptr::null_mut()));
        // SAFETY: FMI contract: null or NUL-terminated.
        let name = match unsafe { string(instance_name) } {
            Some(Ok(n)) => n,
            _ => String::from("?"),
        };
        let early = |msg: &str| {
            Logger::new(callback, env, &name, &[], false).error(&format!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        };
        if functions.is_none() {
            return early("functions is a null pointer");
        }
        if instance_name.is_null() {
            return early("instanceName is a null pointer");
        }
        if fmu_type != FMI2_CO_SIMULATION {
            return early(
                "this FMU implements co-simulation only (fmuType must be fmi2CoSimulation)",
            );
        }
        // SAFETY: FMI contract.
        let guid = match unsafe { string(fmu_guid) } {
            Some(Ok(g)) => g,
            _ => return early("fmuGUID is null or not UTF-8"),
        };
        if guid != M::GUID {
            return early(&format!(
                "GUID {guid} matches no model of this binary (it implements {} {}): the \
                 modelDescription.xml and the binary come from different builds",
                M::MODEL_IDENTIFIER,
                M::GUID
            ));
        }
        // SAFETY: FMI contract.
        let resource_dir = match unsafe { string(fmu_resource_location) } {
            Some(Ok(uri)) => resource_dir_from_uri(&uri),
            _ => None,
        };
        let logger = Logger::new(
            callback,
            env,
            &name,
            M::LOG_CATEGORIES,
            logging_on != FMI2_FALSE,
        );
        if resource_dir.is_none() {
            logger.log(
                Status::Warning,
                logger::CAT_WARNING,
                "fmi2Instantiate: no usable fmuResourceLocation (a file: URI); resource files \
                 must then be given by absolute path",
            );
        }
        let env_rust = Environment {
            resource_dir,
            instance_name: name.clone(),
        };
        let handle = Box::new(Handle {
            magic: HANDLE_MAGIC,
            component: Box::new(Instance::<M>::new(env_rust, logger)),
        });
        Box::into_raw(handle) as Fmi2Component
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// Exports the model `$model` (a type implementing [`model::Model`]) from the cdylib crate
/// it is written in: defines that library's `fmi2Instantiate` as [`instantiate`] for the
/// model. Write it once, in the crate root of an FMU crate (`fmus/<crate>/src/lib.rs`);
/// the other FMI functions come with this crate.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        /// `fmi2Instantiate` of this FMU: see `fmi2_export::instantiate`.
        ///
        /// # Safety
        /// FMI 2.0 calling contract.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Instantiate(
            instance_name: $crate::types::Fmi2String,
            fmu_type: ::std::ffi::c_int,
            fmu_guid: $crate::types::Fmi2String,
            fmu_resource_location: $crate::types::Fmi2String,
            functions: *const $crate::types::CallbackFunctions,
            visible: $crate::types::Fmi2Boolean,
            logging_on: $crate::types::Fmi2Boolean,
        ) -> $crate::types::Fmi2Component {
            // SAFETY: the master's FMI 2.0 calling contract is `instantiate`'s.
            unsafe {
                $crate::instantiate::<$model>(
                    instance_name,
                    fmu_type,
                    fmu_guid,
                    fmu_resource_location,
                    functions,
                    visible,
                    logging_on,
                )
            }
        }
    };
}

/// # Safety
/// `c` is null or a live instance; it is invalid afterwards.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    // SAFETY: FMI contract.
    let Some(h) = (unsafe { handle(c) }) else {
        return;
    };
    h.magic = 0;
    // SAFETY: the pointer came from Box::into_raw in fmi2Instantiate and is freed once.
    let b = unsafe { Box::from_raw(h as *mut Handle) };
    let _ = guarded(move || drop(b));
}

// ---------------------------------------------------------------------------------------
// Initialization, termination, reset
// ---------------------------------------------------------------------------------------

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: Fmi2Real,
    start_time: Fmi2Real,
    stop_time_defined: Fmi2Boolean,
    stop_time: Fmi2Real,
) -> Fmi2StatusRaw {
    let stop = (stop_time_defined != FMI2_FALSE).then_some(stop_time);
    // SAFETY: FMI contract.
    unsafe {
        run(c, "fmi2SetupExperiment", Call::SetupExperiment, |i| {
            i.setup_experiment(start_time, stop)
        })
    }
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(
            c,
            "fmi2EnterInitializationMode",
            Call::EnterInitializationMode,
            |i| i.enter_initialization_mode(),
        )
    }
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(
            c,
            "fmi2ExitInitializationMode",
            Call::ExitInitializationMode,
            |i| i.exit_initialization_mode(),
        )
    }
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe { run(c, "fmi2Terminate", Call::Terminate, |i| i.terminate()) }
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe { run(c, "fmi2Reset", Call::Reset, |i| i.reset()) }
}

// ---------------------------------------------------------------------------------------
// Getting and setting variable values
// ---------------------------------------------------------------------------------------

macro_rules! getter {
    ($name:ident, $fname:literal, $cty:ty, $method:ident) => {
        /// # Safety
        /// FMI 2.0 calling contract: arrays of `nvr` elements.
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            nvr: usize,
            value: *mut $cty,
        ) -> Fmi2StatusRaw {
            // SAFETY: FMI contract for the arrays.
            unsafe {
                run(c, $fname, Call::Get, |i| {
                    let Some(vr) = slice(vr, nvr) else {
                        return null_array(i, $fname, "vr", nvr);
                    };
                    let Some(out) = slice_mut(value, nvr) else {
                        return null_array(i, $fname, "value", nvr);
                    };
                    i.$method(vr, out)
                })
            }
        }
    };
}

macro_rules! setter {
    ($name:ident, $fname:literal, $cty:ty, $method:ident) => {
        /// # Safety
        /// FMI 2.0 calling contract: arrays of `nvr` elements.
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            nvr: usize,
            value: *const $cty,
        ) -> Fmi2StatusRaw {
            // SAFETY: FMI contract for the arrays.
            unsafe {
                run(c, $fname, Call::Set, |i| {
                    let Some(vr) = slice(vr, nvr) else {
                        return null_array(i, $fname, "vr", nvr);
                    };
                    let Some(v) = slice(value, nvr) else {
                        return null_array(i, $fname, "value", nvr);
                    };
                    i.$method(vr, v)
                })
            }
        }
    };
}

getter!(fmi2GetReal, "fmi2GetReal", Fmi2Real, get_real);
getter!(fmi2GetInteger, "fmi2GetInteger", Fmi2Integer, get_integer);
setter!(fmi2SetReal, "fmi2SetReal", Fmi2Real, set_real);
setter!(fmi2SetInteger, "fmi2SetInteger", Fmi2Integer, set_integer);

getter!(fmi2GetBoolean, "fmi2GetBoolean", Fmi2Boolean, get_boolean);
setter!(fmi2SetBoolean, "fmi2SetBoolean", Fmi2Boolean, set_boolean);
// The strings fmi2GetString hands out stay valid until the next call on the instance.
getter!(fmi2GetString, "fmi2GetString", Fmi2String, get_string);

/// # Safety
/// FMI 2.0 calling contract: arrays of `nvr` elements, NUL-terminated strings.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2String,
) -> Fmi2StatusRaw {
    // SAFETY: FMI contract for the arrays and strings.
    unsafe {
        run(c, "fmi2SetString", Call::Set, |i| {
            let Some(vr) = slice(vr, nvr) else {
                return null_array(i, "fmi2SetString", "vr", nvr);
            };
            let Some(v) = slice(value, nvr) else {
                return null_array(i, "fmi2SetString", "value", nvr);
            };
            let mut strings = Vec::with_capacity(nvr);
            for (r, p) in vr.iter().zip(v) {
                match string(*p) {
                    Some(Ok(s)) => strings.push(s),
                    Some(Err(e)) => {
                        return i.fail(&format!("fmi2SetString: value reference {r}: {e}"))
                    }
                    None => {
                        return i.fail(&format!("fmi2SetString: value reference {r}: null string"))
                    }
                }
            }
            i.set_string(vr, &strings)
        })
    }
}

// ---------------------------------------------------------------------------------------
// FMU state
// ---------------------------------------------------------------------------------------

/// # Safety
/// `s` is null or a pointer returned by this library's fmi2GetFMUstate or
/// fmi2DeSerializeFMUstate and not freed.
unsafe fn state_box<'a>(s: Fmi2FmuState) -> Option<&'a mut FmuStateBox> {
    // SAFETY: caller's contract.
    let b = unsafe { (s as *mut FmuStateBox).as_mut()? };
    (b.magic == STATE_MAGIC).then_some(b)
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: Fmi2Component,
    state: *mut Fmi2FmuState,
) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(c, "fmi2GetFMUstate", Call::FmuState, |i| {
            let Some(slot) = state.as_mut() else {
                return i.fail("fmi2GetFMUstate: FMUstate is a null pointer");
            };
            let reuse = if slot.is_null() {
                None
            } else {
                match state_box(*slot) {
                    Some(b) => Some(b),
                    None => {
                        return i.fail("fmi2GetFMUstate: *FMUstate is not a state of this library")
                    }
                }
            };
            match i.get_fmu_state(reuse) {
                Ok(Some(b)) => {
                    *slot = Box::into_raw(Box::new(b)) as Fmi2FmuState;
                    Status::Ok
                }
                Ok(None) => Status::Ok,
                Err(s) => s,
            }
        })
    }
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(c, "fmi2SetFMUstate", Call::FmuState, |i| {
            match state_box(state) {
                Some(b) => i.set_fmu_state(b),
                None => i.fail("fmi2SetFMUstate: FMUstate is null or not a state of this library"),
            }
        })
    }
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: Fmi2Component,
    state: *mut Fmi2FmuState,
) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(c, "fmi2FreeFMUstate", Call::FmuState, |i| {
            let Some(slot) = state.as_mut() else {
                return Status::Ok;
            };
            if slot.is_null() {
                return Status::Ok;
            }
            let Some(b) = state_box(*slot) else {
                return i.fail("fmi2FreeFMUstate: *FMUstate is not a state of this library");
            };
            b.magic = 0;
            drop(Box::from_raw(b as *mut FmuStateBox));
            *slot = std::ptr::null_mut();
            Status::Ok
        })
    }
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(c, "fmi2SerializedFMUstateSize", Call::FmuState, |i| {
            let Some(b) = state_box(state) else {
                return i.fail(
                    "fmi2SerializedFMUstateSize: FMUstate is null or not a state of this library",
                );
            };
            let Some(size) = size.as_mut() else {
                return i.fail("fmi2SerializedFMUstateSize: size is a null pointer");
            };
            match i.serialize_fmu_state("fmi2SerializedFMUstateSize", b) {
                Ok(bytes) => {
                    *size = bytes.len();
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

/// # Safety
/// FMI 2.0 calling contract: `serialized` has room for `size` bytes.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    state: Fmi2FmuState,
    serialized: *mut Fmi2Byte,
    size: usize,
) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(c, "fmi2SerializeFMUstate", Call::FmuState, |i| {
            let Some(b) = state_box(state) else {
                return i.fail(
                    "fmi2SerializeFMUstate: FMUstate is null or not a state of this library",
                );
            };
            let bytes = match i.serialize_fmu_state("fmi2SerializeFMUstate", b) {
                Ok(bytes) => bytes,
                Err(s) => return s,
            };
            if size < bytes.len() {
                return i.fail(&format!(
                    "fmi2SerializeFMUstate: the buffer has {size} bytes, the state needs {} \
                     (ask fmi2SerializedFMUstateSize)",
                    bytes.len()
                ));
            }
            let Some(out) = slice_mut(serialized as *mut u8, bytes.len()) else {
                return i.fail("fmi2SerializeFMUstate: serializedState is a null pointer");
            };
            out.copy_from_slice(&bytes);
            Status::Ok
        })
    }
}

/// # Safety
/// FMI 2.0 calling contract: `serialized` holds `size` bytes.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    serialized: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(c, "fmi2DeSerializeFMUstate", Call::FmuState, |i| {
            let Some(bytes) = slice(serialized as *const u8, size) else {
                return i.fail("fmi2DeSerializeFMUstate: serializedState is a null pointer");
            };
            let Some(slot) = state.as_mut() else {
                return i.fail("fmi2DeSerializeFMUstate: FMUstate is a null pointer");
            };
            let fresh = match i.deserialize_fmu_state(bytes) {
                Ok(b) => b,
                Err(s) => return s,
            };
            match state_box(*slot) {
                Some(old) => *old = fresh,
                None => *slot = Box::into_raw(Box::new(fresh)) as Fmi2FmuState,
            }
            Status::Ok
        })
    }
}

// ---------------------------------------------------------------------------------------
// Derivatives: declared unsupported in the description
// ---------------------------------------------------------------------------------------

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    _v_unknown: *const Fmi2ValueReference,
    _n_unknown: usize,
    _v_known: *const Fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const Fmi2Real,
    _dv_unknown: *mut Fmi2Real,
) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(
            c,
            "fmi2GetDirectionalDerivative",
            Call::GetDirectionalDerivative,
            |i| {
                i.logger().error(
                "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative is false)",
            );
                Status::Error
            },
        )
    }
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *const Fmi2Real,
) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(
            c,
            "fmi2SetRealInputDerivatives",
            Call::SetRealInputDerivatives,
            |i| {
                i.logger().error(
                    "fmi2SetRealInputDerivatives: inputs are held constant over a step \
                 (canInterpolateInputs is false)",
                );
                Status::Error
            },
        )
    }
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *mut Fmi2Real,
) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(
            c,
            "fmi2GetRealOutputDerivatives",
            Call::GetRealOutputDerivatives,
            |i| {
                i.logger().error(
                    "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder is 0)",
                );
                Status::Error
            },
        )
    }
}

// ---------------------------------------------------------------------------------------
// Stepping and status
// ---------------------------------------------------------------------------------------

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    current_communication_point: Fmi2Real,
    communication_step_size: Fmi2Real,
    _no_set_fmu_state_prior_to_current_point: Fmi2Boolean,
) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(c, "fmi2DoStep", Call::DoStep, |i| {
            i.do_step(current_communication_point, communication_step_size)
        })
    }
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2StatusRaw {
    // SAFETY: FMI contract. The state check refuses the call: no step is ever pending.
    unsafe { run(c, "fmi2CancelStep", Call::CancelStep, |_| Status::Error) }
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2StatusRaw,
) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(c, "fmi2GetStatus", Call::GetStatus, |i| {
            if value.is_null() {
                return i.fail("fmi2GetStatus: value is a null pointer");
            }
            i.get_status(kind)
        })
    }
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Real,
) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(c, "fmi2GetRealStatus", Call::GetStatus, |i| {
            match value.as_mut() {
                Some(v) => i.get_real_status(kind, v),
                None => i.fail("fmi2GetRealStatus: value is a null pointer"),
            }
        })
    }
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Integer,
) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(c, "fmi2GetIntegerStatus", Call::GetStatus, |i| {
            if value.is_null() {
                return i.fail("fmi2GetIntegerStatus: value is a null pointer");
            }
            i.get_status(kind)
        })
    }
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Boolean,
) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(c, "fmi2GetBooleanStatus", Call::GetStatus, |i| {
            let Some(v) = value.as_mut() else {
                return i.fail("fmi2GetBooleanStatus: value is a null pointer");
            };
            let mut b = false;
            let s = i.get_boolean_status(kind, &mut b);
            if s == Status::Ok {
                *v = if b { FMI2_TRUE } else { FMI2_FALSE };
            }
            s
        })
    }
}

/// # Safety
/// FMI 2.0 calling contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2String,
) -> Fmi2StatusRaw {
    // SAFETY: FMI contract.
    unsafe {
        run(c, "fmi2GetStringStatus", Call::GetStatus, |i| {
            if value.is_null() {
                return i.fail("fmi2GetStringStatus: value is a null pointer");
            }
            i.get_status(kind)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::resource_dir_from_uri;
    use std::path::PathBuf;

    /// The catch_unwind of every entry point: a component that panics (the models never
    /// should; this is the net under them) through the exported functions themselves.
    mod panics {
        use super::super::instance::{Component, FmuStateBox};
        use super::super::logger::Logger;
        use super::super::state_machine::{Call, MachineState};
        use super::super::status::Status;
        use super::super::types::*;
        use super::super::{fmi2DoStep, fmi2GetReal, Handle, HANDLE_MAGIC};
        use std::cell::RefCell;
        use std::ffi::{c_char, c_int};
        use std::rc::Rc;

        /// Panics in `do_step` (with a `&str` payload) and `get_real` (with a `String`);
        /// `fail` records its message, and panics too when `fail_panics`.
        struct Panicking {
            logger: Logger,
            failures: Rc<RefCell<Vec<String>>>,
            fail_panics: bool,
        }

        impl Component for Panicking {
            fn logger(&self) -> &Logger {
                &self.logger
            }
            fn state(&self) -> MachineState {
                MachineState::StepComplete
            }
            fn check_call(&mut self, _: Call, _: &str) -> Result<(), Status> {
                Ok(())
            }
            fn fail(&mut self, message: &str) -> Status {
                self.failures.borrow_mut().push(message.to_owned());
                if self.fail_panics {
                    panic!("and fail panics too");
                }
                Status::Error
            }
            fn do_step(&mut self, _: f64, _: f64) -> Status {
                panic!("boom in do_step")
            }
            fn get_real(&mut self, vr: &[u32], _: &mut [f64]) -> Status {
                panic!("boom in get_real for {} values", vr.len())
            }
            fn set_debug_logging(&mut self, _: bool, _: &[String]) -> Status {
                unreachable!()
            }
            fn setup_experiment(&mut self, _: f64, _: Option<f64>) -> Status {
                unreachable!()
            }
            fn enter_initialization_mode(&mut self) -> Status {
                unreachable!()
            }
            fn exit_initialization_mode(&mut self) -> Status {
                unreachable!()
            }
            fn terminate(&mut self) -> Status {
                unreachable!()
            }
            fn reset(&mut self) -> Status {
                unreachable!()
            }
            fn get_integer(&mut self, _: &[u32], _: &mut [i32]) -> Status {
                unreachable!()
            }
            fn get_boolean(&mut self, _: &[u32], _: &mut [Fmi2Boolean]) -> Status {
                unreachable!()
            }
            fn get_string(&mut self, _: &[u32], _: &mut [*const c_char]) -> Status {
                unreachable!()
            }
            fn set_real(&mut self, _: &[u32], _: &[f64]) -> Status {
                unreachable!()
            }
            fn set_integer(&mut self, _: &[u32], _: &[i32]) -> Status {
                unreachable!()
            }
            fn set_boolean(&mut self, _: &[u32], _: &[Fmi2Boolean]) -> Status {
                unreachable!()
            }
            fn set_string(&mut self, _: &[u32], _: &[String]) -> Status {
                unreachable!()
            }
            fn get_status(&mut self, _: c_int) -> Status {
                unreachable!()
            }
            fn get_real_status(&mut self, _: c_int, _: &mut f64) -> Status {
                unreachable!()
            }
            fn get_boolean_status(&mut self, _: c_int, _: &mut bool) -> Status {
                unreachable!()
            }
            fn get_fmu_state(
                &mut self,
                _: Option<&mut FmuStateBox>,
            ) -> Result<Option<FmuStateBox>, Status> {
                unreachable!()
            }
            fn set_fmu_state(&mut self, _: &FmuStateBox) -> Status {
                unreachable!()
            }
            fn serialize_fmu_state(&mut self, _: &str, _: &FmuStateBox) -> Result<Vec<u8>, Status> {
                unreachable!()
            }
            fn deserialize_fmu_state(&mut self, _: &[u8]) -> Result<FmuStateBox, Status> {
                unreachable!()
            }
            fn model_identifier(&self) -> &'static str {
                "Panicking"
            }
        }

        fn handle(fail_panics: bool) -> (Box<Handle>, Rc<RefCell<Vec<String>>>) {
            let failures = Rc::new(RefCell::new(Vec::new()));
            let component = Panicking {
                logger: Logger::new(None, std::ptr::null_mut(), "p", &[], false),
                failures: failures.clone(),
                fail_panics,
            };
            let h = Box::new(Handle {
                magic: HANDLE_MAGIC,
                component: Box::new(component),
            });
            (h, failures)
        }

        #[test]
        fn a_panic_becomes_fmi2error_with_the_message_logged() {
            let (mut h, failures) = handle(false);
            let c = &mut *h as *mut Handle as Fmi2Component;
            // SAFETY: `c` points to a live Handle for the whole test.
            let status = unsafe { fmi2DoStep(c, 0.0, 0.002, 0) };
            assert_eq!(status, Status::Error.raw());
            let vr = [1u32, 2];
            let mut out = [0.0; 2];
            // SAFETY: as above; the arrays hold 2 elements.
            let status = unsafe { fmi2GetReal(c, vr.as_ptr(), 2, out.as_mut_ptr()) };
            assert_eq!(status, Status::Error.raw());
            assert_eq!(
                *failures.borrow(),
                [
                    "fmi2DoStep: internal error: boom in do_step",
                    "fmi2GetReal: internal error: boom in get_real for 2 values",
                ]
            );
        }

        /// Run as a child process by the test below (the panic hook is process-global, and
        /// stderr is what is checked).
        fn panic_hook_child() {
            let (mut h, failures) = handle(false);
            let c = &mut *h as *mut Handle as Fmi2Component;
            // SAFETY: `c` points to a live Handle for the whole test.
            let status = unsafe { fmi2DoStep(c, 0.0, 0.002, 0) };
            assert_eq!(status, Status::Error.raw());
            assert_eq!(
                *failures.borrow(),
                ["fmi2DoStep: internal error: boom in do_step"]
            );
            // A panic of the host application, outside any FMU call: printed as usual.
            let r = std::panic::catch_unwind(|| panic!("a panic of the host application"));
            assert!(r.is_err());
        }

        #[test]
        fn the_panic_hook_keeps_fmu_panics_off_stderr_and_lets_the_hosts_through() {
            if std::env::var_os("QUADFMU_PANIC_HOOK_CHILD").is_some() {
                panic_hook_child();
                return;
            }
            let out = std::process::Command::new(std::env::current_exe().unwrap())
                .args([
                    "--exact",
                    "tests::panics::the_panic_hook_keeps_fmu_panics_off_stderr_and_lets_the_hosts_through",
                    "--nocapture",
                    "--test-threads=1",
                ])
                .env("QUADFMU_PANIC_HOOK_CHILD", "1")
                .env("RUST_BACKTRACE", "1")
                .output()
                .unwrap();
            let stderr = String::from_utf8_lossy(&out.stderr);
            let stdout = String::from_utf8_lossy(&out.stdout);
            assert!(out.status.success(), "child failed: {stdout}\n{stderr}");
            assert!(
                stdout.contains("1 passed"),
                "the child ran no test: {stdout}"
            );
            assert!(
                !stderr.contains("boom in do_step")
                    && stderr.matches("stack backtrace").count() <= 1,
                "an FMU panic reached stderr: {stderr}"
            );
            assert!(
                stderr.contains("a panic of the host application"),
                "the host's panic was silenced: {stderr}"
            );
        }

        #[test]
        fn a_panic_while_reporting_a_panic_is_caught_too() {
            let (mut h, failures) = handle(true);
            let c = &mut *h as *mut Handle as Fmi2Component;
            // SAFETY: `c` points to a live Handle for the whole test.
            let status = unsafe { fmi2DoStep(c, 0.0, 0.002, 0) };
            assert_eq!(status, Status::Error.raw());
            assert_eq!(failures.borrow().len(), 1);
        }
    }

    #[test]
    fn resource_uris() {
        assert_eq!(
            resource_dir_from_uri("file:///a/b%20c/"),
            Some(PathBuf::from("/a/b c/"))
        );
        assert_eq!(
            resource_dir_from_uri("file:/a/b"),
            Some(PathBuf::from("/a/b"))
        );
        assert_eq!(
            resource_dir_from_uri("file://localhost/x"),
            Some(PathBuf::from("/x"))
        );
        assert_eq!(resource_dir_from_uri("file://otherhost/x"), None);
        assert_eq!(resource_dir_from_uri("http://x/y"), None);
        assert_eq!(resource_dir_from_uri("file:///bad%zz"), None);
        assert_eq!(resource_dir_from_uri("file:///cut%2"), None);
    }

    #[test]
    fn the_file_scheme_and_localhost_are_case_insensitive() {
        for uri in [
            "FILE:///a/b",
            "File:///a/b",
            "fIlE:/a/b",
            "file://LocalHost/a/b",
        ] {
            assert_eq!(
                resource_dir_from_uri(uri),
                Some(PathBuf::from("/a/b")),
                "{uri}"
            );
        }
        assert_eq!(resource_dir_from_uri("FILEX:///a"), None);
        assert_eq!(resource_dir_from_uri("fil"), None);
        assert_eq!(resource_dir_from_uri("fi\u{e9}:///a"), None);
    }

    #[test]
    fn drive_letters_on_windows() {
        use super::native_path;
        assert_eq!(native_path("/C:/Users/a b/res", true), "C:/Users/a b/res");
        assert_eq!(native_path("/z:/tmp", true), "z:/tmp");
        assert_eq!(native_path("/tmp/C:", true), "/tmp/C:");
        assert_eq!(native_path("/C:/x", false), "/C:/x");
        assert_eq!(native_path("/1:/x", true), "/1:/x");
    }
}

//! Forwarding messages to the master's `fmi2CallbackLogger`, filtered by the categories
//! the master enabled with `fmi2SetDebugLogging`.
//!
//! Errors are always forwarded: a master that turned debug logging off still needs to
//! know why a call failed. So are the warnings a call returns fmi2Warning for
//! ([`Logger::warning_always`], a model's `Log::warning_to_master`: no calibration, no
//! plant): the status tells the master to look at the log, so the message must be there.
//! Everything else only when debug logging is on and its category is enabled.
//!
//! Which categories are on:
//! - `fmi2Instantiate` with `loggingOn = fmi2True`: every category except `logCalls`, the
//!   trace of every function call. Masters such as libcosim (FMI Library) instantiate with
//!   `loggingOn` whenever their own log level is verbose, and a message per call costs
//!   them more than the step itself; the trace is there for whoever asks for it.
//! - `fmi2SetDebugLogging(fmi2True, 0 categories)`: all of them, `logCalls` included (the
//!   standard: "all debug messages shall be output").
//! - `fmi2SetDebugLogging(fmi2True, names)`: exactly those ("only debug messages according
//!   to the categories argument").
//! - `fmi2SetDebugLogging(fmi2False, 0 categories)`: none; `(fmi2False, names)`: those off,
//!   the others as they were.
//!
//! An unknown name refuses the whole call and changes nothing.

use super::status::Status;
use super::types::{CallbackLogger, Fmi2ComponentEnvironment};
use crate::model::Level;
use std::ffi::{c_char, CString};

/// Category names every description declares (checked by a test of each model).
pub const CAT_EVENTS: &str = "logEvents";
pub const CAT_WARNING: &str = "logStatusWarning";
pub const CAT_ERROR: &str = "logStatusError";
pub const CAT_CALLS: &str = "logCalls";

pub struct Logger {
    callback: Option<CallbackLogger>,
    environment: Fmi2ComponentEnvironment,
    instance_name: CString,
    categories: &'static [&'static str],
    enabled: Vec<bool>,
    debug_logging: bool,
}

fn cstring_lossy(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{FFFD}")).expect("no NUL left")
}

impl Logger {
    pub fn new(
        callback: Option<CallbackLogger>,
        environment: Fmi2ComponentEnvironment,
        instance_name: &str,
        categories: &'static [&'static str],
        debug_logging: bool,
    ) -> Self {
        Logger {
            callback,
            environment,
            instance_name: cstring_lossy(instance_name),
            categories,
            enabled: categories
                .iter()
                .map(|c| debug_logging && *c != CAT_CALLS)
                .collect(),
            debug_logging,
        }
    }

    /// `fmi2SetDebugLogging` (see the module docs for what each form enables).
    pub fn set_debug_logging(&mut self, on: bool, names: &[String]) -> Result<(), String> {
        let mut chosen = vec![false; self.categories.len()];
        for n in names {
            let Some(i) = self.categories.iter().position(|c| c == n) else {
                return Err(format!(
                    "unknown log category '{n}'; this FMU declares {}",
                    self.categories.join(", ")
                ));
            };
            chosen[i] = true;
        }
        for (e, c) in self.enabled.iter_mut().zip(&chosen) {
            *e = match (on, names.is_empty()) {
                (true, true) => true,
                (true, false) => *c,
                (false, true) => false,
                (false, false) => *e && !*c,
            };
        }
        self.debug_logging = self.enabled.iter().any(|e| *e);
        Ok(())
    }

    /// Whether messages of `category` are forwarded (errors always are).
    pub fn enabled(&self, category: &str) -> bool {
        self.debug_logging
            && self
                .categories
                .iter()
                .zip(&self.enabled)
                .any(|(c, e)| *c == category && *e)
    }

    /// Forwards one message from a model.
    pub fn model_message(&self, level: Level, message: &str) {
        match level {
            Level::Event => self.log(Status::Ok, CAT_EVENTS, message),
            Level::Warning => self.log(Status::Warning, CAT_WARNING, message),
            Level::Error => self.log(Status::Error, CAT_ERROR, message),
        }
    }

    pub fn error(&self, message: &str) {
        self.log(Status::Error, CAT_ERROR, message);
    }

    /// A warning forwarded whatever the enabled categories: one the call's fmi2Warning
    /// status refers to.
    pub fn warning_always(&self, message: &str) {
        self.emit(Status::Warning, CAT_WARNING, message);
    }

    pub fn call(&self, message: impl FnOnce() -> String) {
        if self.enabled(CAT_CALLS) {
            self.log(Status::Ok, CAT_CALLS, &message());
        }
    }

    pub fn log(&self, status: Status, category: &str, message: &str) {
        if status < Status::Error && !self.enabled(category) {
            return;
        }
        self.emit(status, category, message);
    }

    /// Calls the master's logger, unfiltered.
    fn emit(&self, status: Status, category: &str, message: &str) {
        let Some(cb) = self.callback else { return };
        // The message is passed as the format string, so a printf-style logger must not
        // see a conversion in it.
        let msg = cstring_lossy(&message.replace('%', "%%"));
        let cat = cstring_lossy(category);
        // SAFETY: the master gave us this callback and environment in fmi2Instantiate
        // and guarantees both stay valid for the instance's life; every string passed is
        // a NUL-terminated CString alive for the duration of the call.
        unsafe {
            cb(
                self.environment,
                self.instance_name.as_ptr(),
                status.raw(),
                cat.as_ptr(),
                msg.as_ptr() as *const c_char,
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CATS: &[&str] = &[CAT_EVENTS, CAT_WARNING, CAT_ERROR, CAT_CALLS];

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn logging_on_at_instantiation_leaves_the_call_trace_off() {
        let l = Logger::new(None, std::ptr::null_mut(), "x", CATS, true);
        assert!(l.enabled(CAT_EVENTS) && l.enabled(CAT_WARNING));
        assert!(!l.enabled(CAT_CALLS));
        let off = Logger::new(None, std::ptr::null_mut(), "x", CATS, false);
        assert!(CATS.iter().all(|c| !off.enabled(c)));
    }

    #[test]
    fn set_debug_logging_forms() {
        let mut l = Logger::new(None, std::ptr::null_mut(), "x", CATS, false);
        l.set_debug_logging(true, &names(&[CAT_EVENTS])).unwrap();
        assert!(l.enabled(CAT_EVENTS) && !l.enabled(CAT_WARNING) && !l.enabled(CAT_CALLS));
        l.set_debug_logging(true, &[]).unwrap();
        assert!(CATS.iter().all(|c| l.enabled(c)));
        l.set_debug_logging(false, &names(&[CAT_CALLS])).unwrap();
        assert!(!l.enabled(CAT_CALLS) && l.enabled(CAT_EVENTS));
        let e = l
            .set_debug_logging(true, &names(&[CAT_CALLS, "nope"]))
            .unwrap_err();
        assert!(e.contains("'nope'"), "{e}");
        assert!(
            !l.enabled(CAT_CALLS) && l.enabled(CAT_EVENTS),
            "a refused call changed nothing"
        );
        l.set_debug_logging(false, &[]).unwrap();
        assert!(CATS.iter().all(|c| !l.enabled(c)));
    }
}

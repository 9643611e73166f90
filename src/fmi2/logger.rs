//! Forwarding messages to the master's `fmi2CallbackLogger`, filtered by the categories
//! the master enabled with `fmi2SetDebugLogging`.
//!
//! Errors are always forwarded: a master that turned debug logging off still needs to
//! know why a call failed. Everything else only when debug logging is on and its category
//! is enabled.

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
            enabled: vec![true; categories.len()],
            debug_logging,
        }
    }

    /// `fmi2SetDebugLogging`: `names` empty means every category.
    pub fn set_debug_logging(&mut self, on: bool, names: &[String]) -> Result<(), String> {
        if names.is_empty() {
            self.enabled.iter_mut().for_each(|e| *e = on);
            self.debug_logging = on;
            return Ok(());
        }
        for n in names {
            let Some(i) = self.categories.iter().position(|c| c == n) else {
                return Err(format!(
                    "unknown log category '{n}'; this FMU declares {}",
                    self.categories.join(", ")
                ));
            };
            self.enabled[i] = on;
        }
        self.debug_logging = self.enabled.iter().any(|e| *e);
        Ok(())
    }

    fn enabled(&self, category: &str) -> bool {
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

    pub fn call(&self, message: impl FnOnce() -> String) {
        if self.enabled(CAT_CALLS) {
            self.log(Status::Ok, CAT_CALLS, &message());
        }
    }

    pub fn log(&self, status: Status, category: &str, message: &str) {
        let Some(cb) = self.callback else { return };
        if status < Status::Error && !self.enabled(category) {
            return;
        }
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

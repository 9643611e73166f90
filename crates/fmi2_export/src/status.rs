//! `fmi2Status` as a Rust enum.

use super::types::Fmi2StatusRaw;

/// The status every FMI function returns. Ordered by severity, so the worst of several
/// is their maximum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

impl Status {
    pub fn raw(self) -> Fmi2StatusRaw {
        self as Fmi2StatusRaw
    }
}

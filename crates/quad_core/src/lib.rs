//! What the quadrotor FMUs' crates share: the numerical building blocks ([`math`]: splines,
//! the seeded random generator, parameter checks, the substep rule) and the one reader of
//! the files parameters name ([`files`]: regular files only, with a size limit), and the
//! declaration of integer code tables ([`codes`], [`code_table!`]).
//! Plain safe Rust; no FMI here.
#![forbid(unsafe_code)]

pub mod codes;
pub mod files;
pub mod math;

pub use math::ParamError;

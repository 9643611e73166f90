//! (docs below)

pub mod atmosphere;
pub mod charger;
pub mod ground;
pub mod params;
pub mod power;
pub mod quad;
pub mod rigid_body;

pub use ground::CrashCause;
pub use params::{BatterySource, PlantParams, ThrustModelKind};
pub use power::PowerParams;
pub use quad::{Algebraic, Plant, PlantError, PlantEvent, PlantInputs, PlantOutputs};

#[cfg(test)]
mod tests;

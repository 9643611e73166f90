//! The shared library of `RintBattery.fmu` (`binaries/<platform>/RintBattery.<so|dll|dylib>`):
//! the Rint battery alone (power in; voltage, current and SOE out). The model is `quad_models::fmu::rint_battery::RintBattery`; this crate only exports it.

fmi2_export::export_fmu!(quad_models::fmu::rint_battery::RintBattery);

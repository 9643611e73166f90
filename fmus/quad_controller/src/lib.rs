//! The shared library of `QuadController.fmu` (`binaries/<platform>/QuadController.<so|dll|dylib>`):
//! the position controller with its adaptive law, the attitude loop, the setpoint generator and the mission manager. The model is `quad_models::fmu::quad_controller::QuadController`; this crate only exports it.

fmi2_export::export_fmu!(quad_models::fmu::quad_controller::QuadController);

//! The shared library of `QuadPlant.fmu` (`binaries/<platform>/QuadPlant.<so|dll|dylib>`):
//! the quadrotor, its power model, the Rint battery or an external one, ground and charging pad. The model is `quad_models::fmu::quad_plant::QuadPlant`; this crate only exports it.

fmi2_export::export_fmu!(quad_models::fmu::quad_plant::QuadPlant);

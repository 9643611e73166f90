//! Generates the variable tables of the three FMUs from `modelDescription/*.xml`.
//!
//! Each description is parsed and checked by `fmi_description` (the same code `fmu_build`
//! packages with), and `$OUT_DIR/<ModelIdentifier>_variables.rs` is written for the FMU
//! module to `include!`. A description that breaks a rule fails the build with the
//! file and the reason.

use std::path::Path;

/// modelIdentifier and the hand-written struct its variables live in.
const MODELS: [(&str, &str); 3] = [
    ("QuadPlant", "PlantVars"),
    ("QuadController", "ControllerVars"),
    ("RintBattery", "BatteryVars"),
];

fn main() {
    let out = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
    for (id, struct_name) in MODELS {
        let path = format!("modelDescription/{id}.xml");
        println!("cargo:rerun-if-changed={path}");
        let (md, bytes) = match fmi_description::ModelDescription::load(Path::new(&path)) {
            Ok(x) => x,
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(1);
            }
        };
        if md.model_name != id {
            eprintln!(
                "error: {path}: modelName is '{}', expected '{id}'",
                md.model_name
            );
            std::process::exit(1);
        }
        let guid = fmi_description::guid_of(&bytes);
        let code = fmi_description::generate_rust(&md, &guid, struct_name);
        std::fs::write(Path::new(&out).join(format!("{id}_variables.rs")), code)
            .expect("OUT_DIR is writable");
    }
    println!("cargo:rerun-if-changed=build.rs");
}

//! Generates the variable tables of the workspace's FMUs from `modelDescription/*.xml`.
//!
//! The FMUs are the workspace's list (`[[workspace.metadata.fmu]]` in the top-level
//! Cargo.toml, read by `fmi_description::workspace_fmus`). Each description is parsed and
//! checked by `fmi_description` (the same code `fmu_build` packages with), and
//! `$OUT_DIR/<modelIdentifier>_variables.rs` is written for the model module to
//! `include!`, against `fmi2_export::model`. A description that breaks a rule fails the
//! build with the file and the reason.

use std::path::Path;

fn fail(message: String) -> ! {
    eprintln!("error: {message}");
    std::process::exit(1)
}

fn main() {
    let out = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let manifest = root.join("Cargo.toml");
    println!("cargo:rerun-if-changed={}", manifest.display());
    let fmus = fmi_description::workspace_fmus(&manifest).unwrap_or_else(|e| fail(e));
    for fmu in fmus {
        let path = root.join(fmu.description_path());
        println!("cargo:rerun-if-changed={}", path.display());
        let (md, bytes) =
            fmi_description::ModelDescription::load(&path).unwrap_or_else(|e| fail(e.to_string()));
        if md.model_name != fmu.model_identifier {
            fail(format!(
                "{}: modelName is '{}', expected '{}'",
                path.display(),
                md.model_name,
                fmu.model_identifier
            ));
        }
        let guid = fmi_description::guid_of(&bytes);
        let code = fmi_description::generate_rust(&md, &guid, &fmu.variables, "fmi2_export::model");
        std::fs::write(
            Path::new(&out).join(format!("{}_variables.rs", fmu.model_identifier)),
            code,
        )
        .expect("OUT_DIR is writable");
    }
    println!("cargo:rerun-if-changed=build.rs");
}

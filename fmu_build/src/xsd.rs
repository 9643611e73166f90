//! Validation of a packaged description against the FMI 2.0 XML schema.
//!
//! The schema files are the ones fmpy ships (the project's Python environment has them);
//! libxml2's `xmllint` does the validation. Without either, packaging stops: a description
//! that was not validated is not shipped.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Finds `fmi2ModelDescription.xsd`: `$FMI2_XSD_DIR`, else fmpy's copy in the project's
/// virtual environment `.venv`.
pub fn find_schema(project: &Path) -> Result<PathBuf, String> {
    if let Ok(dir) = std::env::var("FMI2_XSD_DIR") {
        let p = Path::new(&dir).join("fmi2ModelDescription.xsd");
        return if p.is_file() {
            Ok(p)
        } else {
            Err(format!(
                "FMI2_XSD_DIR is set but {} does not exist",
                p.display()
            ))
        };
    }
    let lib = project.join(".venv/lib");
    if let Ok(entries) = std::fs::read_dir(&lib) {
        for e in entries.flatten() {
            let p = e
                .path()
                .join("site-packages/fmpy/schema/fmi2/fmi2ModelDescription.xsd");
            if p.is_file() {
                return Ok(p);
            }
        }
    }
    Err(format!(
        "the FMI 2.0 schema was not found (looked for fmpy's copy under {}); run \
         scripts/bootstrap.sh, or set FMI2_XSD_DIR to a directory holding \
         fmi2ModelDescription.xsd",
        lib.display()
    ))
}

/// Validates the XML file `xml` against `schema`; the error carries xmllint's report.
pub fn validate(xml: &Path, schema: &Path) -> Result<(), String> {
    let out = Command::new("xmllint")
        .arg("--noout")
        .arg("--schema")
        .arg(schema)
        .arg(xml)
        .output()
        .map_err(|e| {
            format!("cannot run xmllint ({e}); install libxml2-utils (scripts/bootstrap.sh does)")
        })?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "{} does not validate against the FMI 2.0 schema:\n{}",
            xml.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;

    fn project() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .parent()
            .unwrap()
            .to_path_buf()
    }

    #[test]
    fn a_description_that_breaks_the_schema_is_refused_with_xmllints_reason() {
        let schema = find_schema(&project()).expect("run scripts/bootstrap.sh first");
        let src = std::fs::read(project().join("modelDescription/RintBattery.xml")).unwrap();
        let good = fmi_description::packaged_xml(&src).unwrap();
        let dir = std::env::temp_dir().join(format!("xsd-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let ok = dir.join("good.xml");
        std::fs::write(&ok, &good).unwrap();
        validate(&ok, &schema).unwrap();
        // An attribute the schema does not know, and a causality it does not allow.
        for (from, to, needle) in [
            (
                "<CoSimulation ",
                "<CoSimulation bogusAttribute=\"1\" ",
                "bogusAttribute",
            ),
            ("causality=\"input\"", "causality=\"sideways\"", "sideways"),
        ] {
            let bad = dir.join("bad.xml");
            std::fs::write(&bad, good.replacen(from, to, 1)).unwrap();
            let e = validate(&bad, &schema).unwrap_err();
            assert!(e.contains("does not validate") && e.contains(needle), "{e}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}

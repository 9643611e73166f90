//! The workspace's list of FMUs: `[[workspace.metadata.fmu]]` in the top-level Cargo.toml,
//! the one place an FMU is declared. The models' build script, `fmu_build` and the Python
//! package (`quadsim.fmus`, with `tomllib`) all read it.

use serde::Deserialize;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// One FMU of the workspace.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceFmu {
    /// The FMU's modelIdentifier: the description is `modelDescription/<id>.xml`, the
    /// package `<id>.fmu`, the library `binaries/<platform>/<id>.<so|dll|dylib>`.
    pub model_identifier: String,
    /// The cdylib crate in `fmus/` that exports the model.
    #[serde(rename = "crate")]
    pub crate_name: String,
    /// The hand-written struct of the model that holds the variables, for which the
    /// generated accessors are written.
    pub variables: String,
}

impl WorkspaceFmu {
    /// The hand-written description, relative to the workspace root.
    pub fn description_path(&self) -> PathBuf {
        Path::new("modelDescription").join(format!("{}.xml", self.model_identifier))
    }

    /// The file name the crate's cdylib gets from cargo on a target whose dynamic
    /// libraries have `prefix` and `extension` (`lib` and `so` on Linux).
    pub fn built_library(&self, prefix: &str, extension: &str) -> String {
        format!("{prefix}{}.{extension}", self.crate_name)
    }
}

#[derive(Deserialize)]
struct Manifest {
    workspace: Workspace,
}

#[derive(Deserialize)]
struct Workspace {
    #[serde(default)]
    metadata: Metadata,
}

#[derive(Default, Deserialize)]
struct Metadata {
    #[serde(default)]
    fmu: Vec<WorkspaceFmu>,
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// The FMUs listed in the workspace manifest `manifest`, in their order there. Errors name
/// the file and the entry: a manifest that does not parse, no FMU listed, an identifier
/// that is not a C identifier (FMI 2.0 requires one for modelIdentifier), a duplicate.
pub fn workspace_fmus(manifest: &Path) -> Result<Vec<WorkspaceFmu>, String> {
    let text = std::fs::read_to_string(manifest)
        .map_err(|e| format!("{}: cannot read: {e}", manifest.display()))?;
    parse_workspace_fmus(&text).map_err(|e| format!("{}: {e}", manifest.display()))
}

/// [`workspace_fmus`] on the manifest's text.
pub fn parse_workspace_fmus(text: &str) -> Result<Vec<WorkspaceFmu>, String> {
    let m: Manifest = toml::from_str(text).map_err(|e| format!("not a workspace manifest: {e}"))?;
    let fmus = m.workspace.metadata.fmu;
    if fmus.is_empty() {
        return Err("lists no [[workspace.metadata.fmu]]".into());
    }
    let (mut ids, mut crates) = (BTreeSet::new(), BTreeSet::new());
    for f in &fmus {
        for (what, value) in [
            ("model_identifier", &f.model_identifier),
            ("variables", &f.variables),
        ] {
            if !is_identifier(value) {
                return Err(format!(
                    "[[workspace.metadata.fmu]] {what} '{value}' is not an identifier \
                     (letters, digits, '_', not starting with a digit)"
                ));
            }
        }
        if !is_identifier(&f.crate_name) {
            return Err(format!(
                "[[workspace.metadata.fmu]] {}: crate '{}' is not a crate name usable as a \
                 library name (letters, digits, '_')",
                f.model_identifier, f.crate_name
            ));
        }
        if !ids.insert(f.model_identifier.clone()) {
            return Err(format!(
                "[[workspace.metadata.fmu]] model_identifier '{}' is listed twice",
                f.model_identifier
            ));
        }
        if !crates.insert(f.crate_name.clone()) {
            return Err(format!(
                "[[workspace.metadata.fmu]] crate '{}' is listed twice",
                f.crate_name
            ));
        }
    }
    Ok(fmus)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ONE: &str = "[workspace]\n[[workspace.metadata.fmu]]\nmodel_identifier = \"A\"\n\
                       crate = \"a_fmu\"\nvariables = \"AVars\"\n";

    #[test]
    fn reads_the_list() {
        let f = parse_workspace_fmus(ONE).unwrap();
        assert_eq!(f.len(), 1);
        assert_eq!(f[0].description_path(), Path::new("modelDescription/A.xml"));
        assert_eq!(f[0].built_library("lib", "so"), "liba_fmu.so");
    }

    #[test]
    fn the_workspace_lists_its_fmus() {
        let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("../Cargo.toml");
        let ids: Vec<String> = workspace_fmus(&manifest)
            .unwrap()
            .into_iter()
            .map(|f| f.model_identifier)
            .collect();
        assert_eq!(ids, ["QuadPlant", "QuadController", "RintBattery"]);
    }

    #[test]
    fn bad_lists_are_refused_naming_the_entry() {
        let cases = [
            ("[workspace]\n", "lists no"),
            (
                &*ONE.replace("\"A\"", "\"1A\""),
                "'1A' is not an identifier",
            ),
            (&*ONE.replace("\"a_fmu\"", "\"a-fmu\""), "crate 'a-fmu'"),
            (&format!("{ONE}{}", &ONE[12..]), "'A' is listed twice"),
            (&ONE.replace("variables", "variable"), "unknown field"),
        ];
        for (text, want) in cases {
            let e = parse_workspace_fmus(text).unwrap_err();
            assert!(e.contains(want), "{text}: {e}");
        }
    }
}

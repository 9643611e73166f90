//! The hand-written FMI 2.0 model descriptions in `modelDescription/*.xml` are the single
//! source of truth for every variable of the three FMUs. This crate reads them, checks the
//! rules of the FMI 2.0 standard that the XSD cannot express, derives each FMU's GUID from
//! the file's content, and writes the Rust variable table that the models compile against.
//!
//! It is used twice with the same code, so that the two can never disagree:
//! - by the build script of `quad_models`, which generates the variable tables;
//! - by `fmu_build`, which writes the packaged `modelDescription.xml` with the same GUID.

mod check;
mod codegen;
mod parse;
mod workspace;

pub use check::check;
pub use codegen::generate_rust;
pub use parse::parse;
pub use workspace::{parse_workspace_fmus, workspace_fmus, WorkspaceFmu};

use std::fmt;
use std::path::Path;

/// The placeholder the hand-written files carry in their `guid` attribute. The packaged
/// description has it replaced by [`guid_of`] of the hand-written file's bytes.
pub const GUID_PLACEHOLDER: &str = "@GUID@";

/// An error in a model description, with the file and the element it concerns.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DescriptionError {
    pub file: String,
    pub message: String,
}

impl fmt::Display for DescriptionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.file, self.message)
    }
}

impl std::error::Error for DescriptionError {}

/// FMI 2.0 base types of a ScalarVariable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

impl VarType {
    pub fn as_str(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

impl Causality {
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "parameter" => Self::Parameter,
            "calculatedParameter" => Self::CalculatedParameter,
            "input" => Self::Input,
            "output" => Self::Output,
            "local" => Self::Local,
            "independent" => Self::Independent,
            _ => return None,
        })
    }
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Parameter => "parameter",
            Self::CalculatedParameter => "calculatedParameter",
            Self::Input => "input",
            Self::Output => "output",
            Self::Local => "local",
            Self::Independent => "independent",
        }
    }
    /// Rust identifier of the matching `quadfmu::model::Causality` variant.
    pub fn rust_variant(self) -> &'static str {
        match self {
            Self::Parameter => "Parameter",
            Self::CalculatedParameter => "CalculatedParameter",
            Self::Input => "Input",
            Self::Output => "Output",
            Self::Local => "Local",
            Self::Independent => "Independent",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "constant" => Self::Constant,
            "fixed" => Self::Fixed,
            "tunable" => Self::Tunable,
            "discrete" => Self::Discrete,
            "continuous" => Self::Continuous,
            _ => return None,
        })
    }
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Constant => "constant",
            Self::Fixed => "fixed",
            Self::Tunable => "tunable",
            Self::Discrete => "discrete",
            Self::Continuous => "continuous",
        }
    }
    pub fn rust_variant(self) -> &'static str {
        match self {
            Self::Constant => "Constant",
            Self::Fixed => "Fixed",
            Self::Tunable => "Tunable",
            Self::Discrete => "Discrete",
            Self::Continuous => "Continuous",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

impl Initial {
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "exact" => Self::Exact,
            "approx" => Self::Approx,
            "calculated" => Self::Calculated,
            _ => return None,
        })
    }
    pub fn rust_variant(self) -> &'static str {
        match self {
            Self::Exact => "Exact",
            Self::Approx => "Approx",
            Self::Calculated => "Calculated",
        }
    }
}

/// One `<ScalarVariable>` as written in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub description: Option<String>,
    pub causality: Causality,
    pub variability: Variability,
    /// `initial` as written; [`ScalarVariable::effective_initial`] applies the default.
    pub initial: Option<Initial>,
    pub ty: VarType,
    pub start: Option<String>,
    pub unit: Option<String>,
    pub min: Option<String>,
    pub max: Option<String>,
    /// 1-based position in `<ModelVariables>`, the index `<ModelStructure>` refers to.
    pub index: usize,
}

impl ScalarVariable {
    /// The `initial` attribute with the default of the FMI 2.0 standard (section 2.2.7)
    /// applied; `None` where the attribute is not allowed (inputs, independent).
    pub fn effective_initial(&self) -> Option<Initial> {
        if let Some(i) = self.initial {
            return Some(i);
        }
        use Causality as C;
        use Variability as V;
        match (self.causality, self.variability) {
            (C::Input, _) | (C::Independent, _) => None,
            (C::Parameter, _) => Some(Initial::Exact),
            (C::CalculatedParameter, _) => Some(Initial::Calculated),
            (_, V::Constant) => Some(Initial::Exact),
            (C::Output, _) | (C::Local, _) => Some(Initial::Calculated),
        }
    }

    /// The Rust field that holds this variable: the structured name with dots
    /// replaced by underscores (`battery.r0_init` -> `battery_r0_init`).
    pub fn field_name(&self) -> String {
        self.name.replace('.', "_")
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Unknown {
    pub index: usize,
    /// `None`: the attribute is absent (depends on all knowns).
    pub dependencies: Option<Vec<usize>>,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct LogCategory {
    pub name: String,
    pub description: String,
}

/// The parts of a model description that the checks and the code generator need.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelDescription {
    pub file: String,
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub description: Option<String>,
    pub variable_naming_convention: Option<String>,
    pub model_identifier: Option<String>,
    pub cosimulation_attributes: Vec<(String, String)>,
    pub has_model_exchange: bool,
    pub units: Vec<String>,
    pub log_categories: Vec<LogCategory>,
    pub default_experiment: Option<DefaultExperiment>,
    pub variables: Vec<ScalarVariable>,
    pub outputs: Vec<Unknown>,
    pub derivatives: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
    pub has_model_structure: bool,
}

impl ModelDescription {
    /// Reads, parses and checks one hand-written description.
    pub fn load(path: &Path) -> Result<(ModelDescription, Vec<u8>), DescriptionError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| DescriptionError {
            file: file.clone(),
            message: format!("cannot read the file: {e}"),
        })?;
        let md = parse(&file, &bytes)?;
        check(&md)?;
        Ok((md, bytes))
    }

    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The capability flag `name` of `<CoSimulation>`, false when absent.
    pub fn cs_flag(&self, name: &str) -> bool {
        self.cosimulation_attributes
            .iter()
            .any(|(k, v)| k == name && v == "true")
    }
}

/// The GUID of a description: the first 128 bits of the SHA-256 of the hand-written file,
/// formatted as a UUID. Any change to the file changes it, so a master can never pair a
/// binary with a description it was not built from.
pub fn guid_of(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    let d = Sha256::digest(bytes);
    let h: String = d[..16].iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

/// The packaged description: the hand-written file with the GUID placeholder replaced.
pub fn packaged_xml(bytes: &[u8]) -> Result<String, String> {
    let text = std::str::from_utf8(bytes).map_err(|e| format!("not UTF-8: {e}"))?;
    let needle = format!("guid=\"{GUID_PLACEHOLDER}\"");
    if text.matches(&needle).count() != 1 {
        return Err(format!(
            "expected exactly one {needle} in the hand-written description"
        ));
    }
    Ok(text.replacen(&needle, &format!("guid=\"{}\"", guid_of(bytes)), 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guid_is_uuid_shaped_and_content_dependent() {
        let a = guid_of(b"a");
        let b = guid_of(b"b");
        assert_ne!(a, b);
        assert_eq!(a.len(), 38);
        assert!(a.starts_with('{') && a.ends_with('}'));
        assert_eq!(a.matches('-').count(), 4);
    }

    #[test]
    fn packaged_xml_replaces_exactly_the_placeholder() {
        let src = br#"<fmiModelDescription guid="@GUID@" x="@GUID@"/>"#;
        let out = packaged_xml(src).unwrap();
        assert!(out.contains(&guid_of(src)));
        assert!(out.contains("x=\"@GUID@\""));
        assert!(packaged_xml(b"<a guid=\"x\"/>").is_err());
    }
}

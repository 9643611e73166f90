//! Reading a model description with quick-xml into [`ModelDescription`].

use crate::{
    Causality, DefaultExperiment, DescriptionError, Initial, LogCategory, ModelDescription,
    ScalarVariable, Unknown, VarType, Variability,
};
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use std::collections::BTreeMap;

type Attrs = BTreeMap<String, String>;

fn attrs(file: &str, e: &BytesStart<'_>) -> Result<Attrs, DescriptionError> {
    let mut out = Attrs::new();
    for a in e.attributes() {
        let a = a.map_err(|err| DescriptionError {
            file: file.to_string(),
            message: format!("malformed attribute: {err}"),
        })?;
        let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
        let value = a
            .unescape_value()
            .map_err(|err| DescriptionError {
                file: file.to_string(),
                message: format!("attribute {key}: {err}"),
            })?
            .into_owned();
        out.insert(key, value);
    }
    Ok(out)
}

fn parse_indices(file: &str, s: &str) -> Result<Vec<usize>, DescriptionError> {
    s.split_whitespace()
        .map(|t| {
            t.parse::<usize>().map_err(|_| DescriptionError {
                file: file.to_string(),
                message: format!("ModelStructure: '{t}' is not an index"),
            })
        })
        .collect()
}

/// Parses the XML text of a description. Only the syntax and the element tree are read
/// here; the rules of the standard are checked by [`crate::check`].
pub fn parse(file: &str, bytes: &[u8]) -> Result<ModelDescription, DescriptionError> {
    let err = |message: String| DescriptionError {
        file: file.to_string(),
        message,
    };
    let mut reader = Reader::from_reader(bytes);
    reader.config_mut().trim_text(true);
    let mut md = ModelDescription {
        file: file.to_string(),
        ..Default::default()
    };
    let mut stack: Vec<String> = Vec::new();
    let mut current: Option<ScalarVariable> = None;
    let mut buf = Vec::new();
    let mut seen_root = false;
    loop {
        let pos = reader.buffer_position();
        let ev = reader
            .read_event_into(&mut buf)
            .map_err(|e| err(format!("XML error at byte {pos}: {e}")))?;
        let (e, empty) = match &ev {
            Event::Start(e) => (e.clone(), false),
            Event::Empty(e) => (e.clone(), true),
            Event::End(_) => {
                let name = stack.pop().unwrap_or_default();
                if name == "ScalarVariable" {
                    let v = current
                        .take()
                        .ok_or_else(|| err("unbalanced ScalarVariable".into()))?;
                    md.variables.push(v);
                }
                buf.clear();
                continue;
            }
            Event::Eof => break,
            _ => {
                buf.clear();
                continue;
            }
        };
        let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
        let a = attrs(file, &e)?;
        let parent = stack.last().map(String::as_str).unwrap_or("");
        match (parent, name.as_str()) {
            ("", "fmiModelDescription") => {
                seen_root = true;
                md.fmi_version = a.get("fmiVersion").cloned().unwrap_or_default();
                md.model_name = a.get("modelName").cloned().unwrap_or_default();
                md.guid = a.get("guid").cloned().unwrap_or_default();
                md.description = a.get("description").cloned();
                md.variable_naming_convention = a.get("variableNamingConvention").cloned();
            }
            ("", other) => return Err(err(format!("unexpected root element <{other}>"))),
            ("fmiModelDescription", "CoSimulation") => {
                md.model_identifier = a.get("modelIdentifier").cloned();
                md.cosimulation_attributes = a.into_iter().collect();
            }
            ("fmiModelDescription", "ModelExchange") => md.has_model_exchange = true,
            ("UnitDefinitions", "Unit") => {
                md.units.push(a.get("name").cloned().unwrap_or_default());
            }
            ("LogCategories", "Category") => md.log_categories.push(LogCategory {
                name: a.get("name").cloned().unwrap_or_default(),
                description: a.get("description").cloned().unwrap_or_default(),
            }),
            ("fmiModelDescription", "DefaultExperiment") => {
                let f = |k: &str| -> Result<Option<f64>, DescriptionError> {
                    a.get(k)
                        .map(|s| {
                            s.parse::<f64>().map_err(|_| {
                                err(format!("DefaultExperiment {k}='{s}' is not a number"))
                            })
                        })
                        .transpose()
                };
                md.default_experiment = Some(DefaultExperiment {
                    start_time: f("startTime")?,
                    stop_time: f("stopTime")?,
                    tolerance: f("tolerance")?,
                    step_size: f("stepSize")?,
                });
            }
            ("ModelVariables", "ScalarVariable") => {
                let vname = a.get("name").cloned().unwrap_or_default();
                let verr = |m: String| err(format!("variable '{vname}': {m}"));
                let vr = a
                    .get("valueReference")
                    .ok_or_else(|| verr("no valueReference".into()))?
                    .parse::<u32>()
                    .map_err(|_| verr("valueReference is not an unsigned integer".into()))?;
                let causality = match a.get("causality") {
                    None => Causality::Local,
                    Some(s) => Causality::parse(s)
                        .ok_or_else(|| verr(format!("unknown causality '{s}'")))?,
                };
                let variability = match a.get("variability") {
                    None => Variability::Continuous,
                    Some(s) => Variability::parse(s)
                        .ok_or_else(|| verr(format!("unknown variability '{s}'")))?,
                };
                let initial = a
                    .get("initial")
                    .map(|s| {
                        Initial::parse(s).ok_or_else(|| verr(format!("unknown initial '{s}'")))
                    })
                    .transpose()?;
                current = Some(ScalarVariable {
                    name: vname.clone(),
                    value_reference: vr,
                    description: a.get("description").cloned(),
                    causality,
                    variability,
                    initial,
                    ty: VarType::Real, // replaced by the type element
                    start: None,
                    unit: None,
                    min: None,
                    max: None,
                    index: md.variables.len() + 1,
                });
                if empty {
                    return Err(verr(
                        "has no type element (Real, Integer, Boolean, String)".into(),
                    ));
                }
            }
            ("ScalarVariable", t @ ("Real" | "Integer" | "Boolean" | "String" | "Enumeration")) => {
                let v = current
                    .as_mut()
                    .ok_or_else(|| err("type element outside a ScalarVariable".into()))?;
                v.ty = match t {
                    "Real" => VarType::Real,
                    "Integer" => VarType::Integer,
                    "Boolean" => VarType::Boolean,
                    "String" => VarType::String,
                    _ => {
                        return Err(err(format!(
                            "variable '{}': Enumeration is not used by this project (FMI Library \
                             masters ignore it); use an Integer with its codes in the description",
                            v.name
                        )))
                    }
                };
                v.start = a.get("start").cloned();
                v.unit = a.get("unit").cloned();
                v.min = a.get("min").cloned();
                v.max = a.get("max").cloned();
            }
            ("fmiModelDescription", "ModelStructure") => md.has_model_structure = true,
            (list @ ("Outputs" | "Derivatives" | "InitialUnknowns"), "Unknown") => {
                let index = a
                    .get("index")
                    .ok_or_else(|| err(format!("{list}: Unknown without index")))?
                    .parse::<usize>()
                    .map_err(|_| err(format!("{list}: index is not a number")))?;
                let dependencies = a
                    .get("dependencies")
                    .map(|s| parse_indices(file, s))
                    .transpose()?;
                let u = Unknown {
                    index,
                    dependencies,
                };
                match list {
                    "Outputs" => md.outputs.push(u),
                    "Derivatives" => md.derivatives.push(u),
                    _ => md.initial_unknowns.push(u),
                }
            }
            _ => {}
        }
        if !empty {
            stack.push(name);
        }
        buf.clear();
    }
    if !seen_root {
        return Err(err("no <fmiModelDescription> element".into()));
    }
    Ok(md)
}

//! The rules of FMI 2.0 that an XSD cannot check, plus this project's own rules for its
//! descriptions (every variable described, every Real with a declared unit, no aliases).

use crate::{
    Causality as C, DescriptionError, Initial, ModelDescription, ScalarVariable, VarType,
    Variability as V, GUID_PLACEHOLDER,
};
use std::collections::{BTreeSet, HashSet};

/// Checks a parsed description; the first problem found is returned, naming the variable
/// or element concerned.
pub fn check(md: &ModelDescription) -> Result<(), DescriptionError> {
    let err = |message: String| DescriptionError {
        file: md.file.clone(),
        message,
    };
    if md.fmi_version != "2.0" {
        return Err(err(format!(
            "fmiVersion is '{}', expected '2.0'",
            md.fmi_version
        )));
    }
    if md.model_name.is_empty() {
        return Err(err("modelName is missing".into()));
    }
    if md.guid != GUID_PLACEHOLDER {
        return Err(err(format!(
            "guid must be the placeholder \"{GUID_PLACEHOLDER}\": the build derives the GUID \
             from the file's content"
        )));
    }
    if md.variable_naming_convention.as_deref() != Some("structured") {
        return Err(err("variableNamingConvention must be \"structured\"".into()));
    }
    match &md.model_identifier {
        None => return Err(err("no <CoSimulation> element".into())),
        Some(id) if id != &md.model_name => {
            return Err(err(format!(
                "modelIdentifier '{id}' differs from modelName '{}'",
                md.model_name
            )))
        }
        _ => {}
    }
    if md.has_model_exchange {
        return Err(err(
            "the library implements co-simulation only; remove <ModelExchange>".into(),
        ));
    }
    if md.log_categories.is_empty() {
        return Err(err("no <LogCategories>".into()));
    }
    if md.default_experiment.is_none() {
        return Err(err("no <DefaultExperiment>".into()));
    }
    if !md.has_model_structure {
        return Err(err("no <ModelStructure>".into()));
    }

    let units: HashSet<&str> = md.units.iter().map(String::as_str).collect();
    let mut names = HashSet::new();
    let mut fields = HashSet::new();
    let mut refs = HashSet::new();
    for v in &md.variables {
        let verr = |m: &str| err(format!("variable '{}': {m}", v.name));
        if v.name.is_empty() {
            return Err(err(format!("variable #{} has no name", v.index)));
        }
        if !v.name.split('.').all(|p| {
            !p.is_empty()
                && p.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                && !p.starts_with(|c: char| c.is_ascii_digit())
        }) {
            return Err(verr(
                "name is not a structured name of identifiers joined by dots",
            ));
        }
        if !names.insert(v.name.as_str()) {
            return Err(verr("name used twice"));
        }
        if !fields.insert(v.field_name()) {
            return Err(verr("maps to the same Rust field as another variable"));
        }
        if !refs.insert((v.ty, v.value_reference)) {
            return Err(verr(&format!(
                "{} valueReference {} used twice (this project declares no aliases)",
                v.ty.as_str(),
                v.value_reference
            )));
        }
        if v.description.as_deref().is_none_or(str::is_empty) {
            return Err(verr("has no description"));
        }
        if v.ty == VarType::Real {
            match &v.unit {
                None => return Err(verr("Real without a unit (use \"1\" for dimensionless)")),
                Some(u) if !units.contains(u.as_str()) => {
                    return Err(verr(&format!("unit '{u}' is not in <UnitDefinitions>")))
                }
                _ => {}
            }
        } else if v.unit.is_some() {
            return Err(verr("only Real variables have a unit"));
        }
        check_combination(v).map_err(|m| verr(&m))?;
        check_start(v).map_err(|m| verr(&m))?;
    }

    // Outputs: exactly the outputs, in the order of ModelVariables (FMI 2.0 section 2.2.8).
    let outputs: Vec<usize> = md
        .variables
        .iter()
        .filter(|v| v.causality == C::Output)
        .map(|v| v.index)
        .collect();
    let listed: Vec<usize> = md.outputs.iter().map(|u| u.index).collect();
    if outputs != listed {
        return Err(err(format!(
            "ModelStructure/Outputs lists indices {listed:?}, but the outputs are {outputs:?}"
        )));
    }
    let inputs: BTreeSet<usize> = md
        .variables
        .iter()
        .filter(|v| v.causality == C::Input)
        .map(|v| v.index)
        .collect();
    for u in &md.outputs {
        for d in u.dependencies.iter().flatten() {
            if !inputs.contains(d) {
                return Err(err(format!(
                    "ModelStructure/Outputs: output #{} depends on #{d}, which is not an input",
                    u.index
                )));
            }
        }
    }
    if !md.derivatives.is_empty() {
        return Err(err(
            "a co-simulation FMU without states lists no Derivatives".into(),
        ));
    }
    // InitialUnknowns: outputs with initial approx/calculated and calculated parameters.
    let expected: Vec<usize> = md
        .variables
        .iter()
        .filter(|v| {
            (v.causality == C::Output
                && matches!(
                    v.effective_initial(),
                    Some(Initial::Approx | Initial::Calculated)
                ))
                || v.causality == C::CalculatedParameter
        })
        .map(|v| v.index)
        .collect();
    let listed: Vec<usize> = md.initial_unknowns.iter().map(|u| u.index).collect();
    if expected != listed {
        return Err(err(format!(
            "ModelStructure/InitialUnknowns lists {listed:?}, expected {expected:?}"
        )));
    }
    for u in &md.initial_unknowns {
        for d in u.dependencies.iter().flatten() {
            let Some(v) = md.variables.get(d.wrapping_sub(1)) else {
                return Err(err(format!("InitialUnknowns: index {d} out of range")));
            };
            let known = v.causality == C::Input
                || v.causality == C::Independent
                || (v.effective_initial() == Some(Initial::Exact) && v.variability != V::Constant);
            if !known {
                return Err(err(format!(
                    "InitialUnknowns: #{} depends on '{}', which is not known at initialization",
                    u.index, v.name
                )));
            }
        }
    }
    Ok(())
}

/// The causality / variability / initial combinations allowed by FMI 2.0 (section 2.2.7,
/// the table of combinations).
fn check_combination(v: &ScalarVariable) -> Result<(), String> {
    let bad = || {
        Err(format!(
            "causality '{}' with variability '{}' is not allowed by FMI 2.0",
            v.causality.as_str(),
            v.variability.as_str()
        ))
    };
    match (v.causality, v.variability) {
        (C::Parameter | C::CalculatedParameter, V::Fixed | V::Tunable) => {}
        (C::Parameter | C::CalculatedParameter, _) => return bad(),
        (C::Input, V::Discrete | V::Continuous) => {}
        (C::Input, _) => return bad(),
        (C::Output | C::Local, _) => {}
        (C::Independent, V::Continuous) => {}
        (C::Independent, _) => return bad(),
    }
    if v.variability == V::Continuous && v.ty != VarType::Real {
        return Err("only Real variables can be continuous".into());
    }
    let initial = v.initial;
    let ok = match v.causality {
        C::Input | C::Independent => initial.is_none(),
        C::Parameter => matches!(initial, None | Some(Initial::Exact)),
        C::CalculatedParameter => {
            matches!(initial, None | Some(Initial::Approx | Initial::Calculated))
        }
        C::Output | C::Local => {
            if v.variability == V::Constant {
                matches!(initial, None | Some(Initial::Exact))
            } else {
                true
            }
        }
    };
    if !ok {
        return Err(format!(
            "initial '{initial:?}' is not allowed with causality '{}'",
            v.causality.as_str()
        ));
    }
    Ok(())
}

/// Start values: required for exact/approx and inputs, forbidden for calculated
/// (FMI 2.0 section 2.2.7), and parseable as the variable's type.
fn check_start(v: &ScalarVariable) -> Result<(), String> {
    let needs = v.causality == C::Input
        || matches!(
            v.effective_initial(),
            Some(Initial::Exact | Initial::Approx)
        );
    match (&v.start, needs) {
        (None, true) => return Err("needs a start value".into()),
        (Some(_), false) => {
            return Err("must not have a start value (initial is calculated)".into())
        }
        _ => {}
    }
    let parse_num = |what: &str, s: &str| -> Result<(), String> {
        let ok = match v.ty {
            VarType::Real => s.parse::<f64>().map(|x| x.is_finite()).unwrap_or(false),
            VarType::Integer => s.parse::<i32>().is_ok(),
            VarType::Boolean => matches!(s, "true" | "false"),
            VarType::String => true,
        };
        if ok {
            Ok(())
        } else {
            Err(format!("{what} '{s}' is not a valid {}", v.ty.as_str()))
        }
    };
    if let Some(s) = &v.start {
        parse_num("start", s)?;
    }
    for (what, bound) in [("min", &v.min), ("max", &v.max)] {
        if let Some(b) = bound {
            if !matches!(v.ty, VarType::Real | VarType::Integer) {
                return Err(format!("{what} on a {} variable", v.ty.as_str()));
            }
            parse_num(what, b)?;
        }
    }
    if let (Some(s), Some(lo)) = (&v.start, &v.min) {
        if s.parse::<f64>().unwrap_or(0.0) < lo.parse::<f64>().unwrap_or(f64::MIN) {
            return Err(format!("start {s} is below min {lo}"));
        }
    }
    if let (Some(s), Some(hi)) = (&v.start, &v.max) {
        if s.parse::<f64>().unwrap_or(0.0) > hi.parse::<f64>().unwrap_or(f64::MAX) {
            return Err(format!("start {s} is above max {hi}"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::parse;

    fn doc(vars: &str, structure: &str) -> String {
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="@GUID@" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="M"/>
  <UnitDefinitions><Unit name="m"/><Unit name="1"/></UnitDefinitions>
  <LogCategories><Category name="logEvents" description="events"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>{vars}</ModelVariables>
  <ModelStructure>{structure}</ModelStructure>
</fmiModelDescription>"#
        )
    }

    const GOOD_VARS: &str = r#"
    <ScalarVariable name="u" valueReference="1" causality="input" variability="continuous" description="in"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="y.x" valueReference="2" causality="output" variability="continuous" description="out"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="3" causality="parameter" variability="fixed" description="gain"><Integer start="1" min="0" max="4"/></ScalarVariable>"#;
    const GOOD_STRUCT: &str = r#"<Outputs><Unknown index="2" dependencies=""/></Outputs>
      <InitialUnknowns><Unknown index="2"/></InitialUnknowns>"#;

    fn check_str(s: &str) -> Result<(), String> {
        let md = parse("t.xml", s.as_bytes()).map_err(|e| e.message)?;
        super::check(&md).map_err(|e| e.message)
    }

    #[test]
    fn a_good_description_passes() {
        check_str(&doc(GOOD_VARS, GOOD_STRUCT)).unwrap();
    }

    #[test]
    fn each_broken_rule_is_named() {
        let cases: &[(&str, &str, &str)] = &[
            (
                r#"causality="input" variability="continuous" description="in"><Real unit="m" start="0"/>"#,
                r#"causality="input" variability="continuous" description="in"><Real unit="m"/>"#,
                "needs a start value",
            ),
            (
                r#"description="gain"><Integer start="1""#,
                r#"description="gain"><Integer start="9""#,
                "above max",
            ),
            (
                r#"<Real unit="m"/></ScalarVariable>"#,
                r#"<Real unit="km"/></ScalarVariable>"#,
                "not in <UnitDefinitions>",
            ),
            (
                r#"description="out""#,
                r#"description="""#,
                "has no description",
            ),
            (
                r#"causality="parameter" variability="fixed""#,
                r#"causality="parameter" variability="continuous""#,
                "not allowed by FMI 2.0",
            ),
            (
                r#"<Real unit="m"/></ScalarVariable>"#,
                r#"<Real unit="m" start="1"/></ScalarVariable>"#,
                "must not have a start",
            ),
        ];
        for (from, to, needle) in cases {
            let vars = GOOD_VARS.replacen(from, to, 1);
            assert_ne!(vars, GOOD_VARS, "case {to} did not apply");
            let e = check_str(&doc(&vars, GOOD_STRUCT)).unwrap_err();
            assert!(e.contains(needle), "{e} should mention {needle}");
        }
        // valueReference 1 is reused only across types, which is allowed
        // (Real 1 and Integer 1); a real duplicate within one type is refused:
        let dup = GOOD_VARS.replacen(r#"valueReference="2""#, r#"valueReference="1""#, 1);
        assert!(check_str(&doc(&dup, GOOD_STRUCT))
            .unwrap_err()
            .contains("used twice"));
    }

    #[test]
    fn model_structure_must_list_the_outputs_and_only_inputs_as_dependencies() {
        let e = check_str(&doc(
            GOOD_VARS,
            "<Outputs/><InitialUnknowns><Unknown index=\"2\"/></InitialUnknowns>",
        ))
        .unwrap_err();
        assert!(e.contains("Outputs lists"), "{e}");
        let s = GOOD_STRUCT.replace(r#"dependencies="""#, r#"dependencies="3""#);
        let e = check_str(&doc(GOOD_VARS, &s)).unwrap_err();
        assert!(e.contains("not an input"), "{e}");
        let s = GOOD_STRUCT.replace(
            "<InitialUnknowns><Unknown index=\"2\"/></InitialUnknowns>",
            "",
        );
        let e = check_str(&doc(GOOD_VARS, &s)).unwrap_err();
        assert!(e.contains("InitialUnknowns"), "{e}");
    }

    #[test]
    fn guid_must_be_the_placeholder() {
        let s = doc(GOOD_VARS, GOOD_STRUCT).replace("@GUID@", "{1234}");
        assert!(check_str(&s).unwrap_err().contains("placeholder"));
    }
}

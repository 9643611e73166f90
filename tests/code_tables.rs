//! Every enumeration-like Integer variable is declared once, as a code table
//! (`quad_core::code_table!`); the description each FMU's XML gives the variable lists the
//! same codes with the same names, in the same order, and a parameter's min/max span them.

use fmi_description::ModelDescription;
use quad_core_codes::{check_description, CodeEntry};
use quadfmu::control::ControllerKind;
use quadfmu::mission::trajectory::TrajectoryKind;
use quadfmu::mission::{MissionStatus, Mode, ReturnPolicy};
use quadfmu::plant::params::{BatteryModelKind, BatterySource, ThrustModelKind};
use std::path::Path;

mod quad_core_codes {
    pub use quadfmu::codes::*;
}

fn description(model: &str) -> ModelDescription {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("modelDescription")
        .join(format!("{model}.xml"));
    ModelDescription::load(&path).unwrap().0
}

fn check(md: &ModelDescription, variable: &str, table: &[CodeEntry]) {
    let v = md
        .variables
        .iter()
        .find(|v| v.name == variable)
        .unwrap_or_else(|| panic!("{}: no variable {variable}", md.model_name));
    let text = v.description.as_deref().unwrap_or("");
    check_description(variable, text, table).unwrap_or_else(|e| panic!("{}: {e}", md.model_name));
    let codes: Vec<i32> = table.iter().map(|e| e.code).collect();
    let (lo, hi) = (codes.iter().min().unwrap(), codes.iter().max().unwrap());
    // A parameter must declare the range (the FMI layer refuses a set outside it); an
    // output may, and then it must be the table's.
    let parameter = v.causality == fmi_description::Causality::Parameter;
    for (what, bound, code) in [("min", &v.min, lo), ("max", &v.max, hi)] {
        if parameter || bound.is_some() {
            assert_eq!(
                bound.as_deref(),
                Some(&*code.to_string()),
                "{variable} {what}"
            );
        }
    }
    assert_eq!(
        codes.len() as i32,
        hi - lo + 1,
        "{variable}: the codes have gaps"
    );
}

#[test]
fn the_controller_descriptions_follow_the_code_tables() {
    let md = description("QuadController");
    check(&md, ControllerKind::VARIABLE, ControllerKind::TABLE);
    check(&md, TrajectoryKind::VARIABLE, TrajectoryKind::TABLE);
    check(&md, ReturnPolicy::VARIABLE, ReturnPolicy::TABLE);
    check(&md, Mode::VARIABLE, Mode::TABLE);
    check(&md, MissionStatus::VARIABLE, MissionStatus::TABLE);
}

#[test]
fn the_plant_descriptions_follow_the_code_tables() {
    let md = description("QuadPlant");
    check(&md, BatterySource::VARIABLE, BatterySource::TABLE);
    check(&md, ThrustModelKind::VARIABLE, ThrustModelKind::TABLE);
    check(&md, BatteryModelKind::VARIABLE, BatteryModelKind::TABLE);
}

#[test]
fn a_changed_description_is_caught() {
    let mut md = description("QuadController");
    let v = md
        .variables
        .iter_mut()
        .find(|v| v.name == "controller")
        .unwrap();
    v.description = Some("Position controller: 0 pd, 1 pid, 2 mrac, 3 pmrac, 4 cmrac".into());
    let r =
        std::panic::catch_unwind(|| check(&md, ControllerKind::VARIABLE, ControllerKind::TABLE));
    assert!(r.is_err());
}

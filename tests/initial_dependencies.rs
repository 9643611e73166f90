//! The `dependencies` each model description declares on its InitialUnknowns are the ones
//! the model code has: every known of initialization mode (each input and each parameter)
//! is perturbed, at several operating points, and the InitialUnknowns that change (through
//! [`Model::evaluate_initial`], what a master reads in initialization mode) are its
//! dependents. The union over the operating points must be exactly what the XML declares,
//! so the description cannot lie in either direction; a mismatch prints the ModelStructure
//! block to paste.
//!
//! The operating points are chosen so that every branch that can carry a dependency is
//! taken: disarmed and armed with thrust, internal and external battery, on the ground and
//! in the air, with and without a calibration, each trajectory kind.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use fmi_description::ModelDescription;
use quadfmu::fmu::quad_controller::QuadController;
use quadfmu::fmu::quad_plant::QuadPlant;
use quadfmu::fmu::rint_battery::RintBattery;
use quadfmu::mission::threshold::calibrate;
use quadfmu::model::{
    Causality, Environment, Log, Model, VarType, Variability, VariableAccess, VariableInfo,
};

/// A value set at an operating point or as a perturbation.
#[derive(Debug, Clone, PartialEq)]
enum Val {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

fn get<M: Model>(m: &M, v: &VariableInfo) -> Val {
    let vars = m.vars();
    let r = v.value_reference;
    match v.ty {
        VarType::Real => Val::Real(vars.get_real(r).unwrap()),
        VarType::Integer => Val::Integer(vars.get_integer(r).unwrap()),
        VarType::Boolean => Val::Boolean(vars.get_boolean(r).unwrap()),
        VarType::String => Val::String(vars.get_string(r).unwrap().to_string()),
    }
}

fn set<M: Model>(m: &mut M, name: &str, x: &Val) {
    let v = M::Vars::info(name).unwrap_or_else(|| panic!("no variable {name}"));
    let r = v.value_reference;
    let vars = m.vars_mut();
    let done = match x {
        Val::Real(x) => vars.set_real(r, *x),
        Val::Integer(x) => vars.set_integer(r, *x),
        Val::Boolean(x) => vars.set_boolean(r, *x),
        Val::String(x) => vars.set_string(r, x),
    };
    assert!(done, "{name} = {x:?} not set");
}

/// The values a known is perturbed to from `x`: Reals by 1 % (at least 0.01) each way,
/// Integers one each way (every value for a small enumeration), Booleans toggled, Strings
/// to the alternatives given; values outside the declared range are left out.
fn perturbations(v: &VariableInfo, x: &Val, strings: &BTreeMap<&str, Vec<String>>) -> Vec<Val> {
    let within = |y: f64| !v.min.is_some_and(|lo| y < lo) && !v.max.is_some_and(|hi| y > hi);
    match x {
        Val::Real(x) => {
            let d = (x.abs() * 0.01).max(0.01);
            [x + d, x - d]
                .into_iter()
                .filter(|y| within(*y))
                .map(Val::Real)
                .collect()
        }
        Val::Integer(x) => {
            let small = match (v.min, v.max) {
                (Some(lo), Some(hi)) if hi - lo <= 6.0 => Some((lo as i32)..=(hi as i32)),
                _ => None,
            };
            let ys: Vec<i32> = match small {
                Some(r) => r.filter(|y| y != x).collect(),
                None => vec![x + 1, x - 1],
            };
            ys.into_iter()
                .filter(|y| within(f64::from(*y)))
                .map(Val::Integer)
                .collect()
        }
        Val::Boolean(b) => vec![Val::Boolean(!b)],
        Val::String(_) => strings
            .get(v.name)
            .unwrap_or_else(|| {
                panic!(
                    "String parameter '{}' has no alternative value in this test: add one",
                    v.name
                )
            })
            .iter()
            .cloned()
            .map(Val::String)
            .collect(),
    }
}

/// The knowns of initialization mode: inputs and parameters (all `initial="exact"`).
fn is_known(v: &VariableInfo) -> bool {
    matches!(v.causality, Causality::Input | Causality::Parameter)
        && v.variability != Variability::Constant
}

/// For each InitialUnknown (by index in the description), the knowns (by index) whose
/// perturbation changes it at one of `points`.
fn measured<M: Model>(
    md: &ModelDescription,
    env: &Environment,
    points: &[Vec<(&str, Val)>],
    strings: &BTreeMap<&str, Vec<String>>,
) -> BTreeMap<usize, BTreeSet<usize>> {
    let index = |name: &str| md.variable(name).unwrap().index;
    let unknowns: Vec<&VariableInfo> = md
        .initial_unknowns
        .iter()
        .map(|u| M::Vars::info(&md.variables[u.index - 1].name).unwrap())
        .collect();
    let mut deps: BTreeMap<usize, BTreeSet<usize>> = unknowns
        .iter()
        .map(|u| (index(u.name), BTreeSet::new()))
        .collect();
    for point in points {
        let mut at = M::new(env);
        for (name, x) in point {
            set(&mut at, name, x);
        }
        let mut base = at.clone();
        base.evaluate_initial(0.0, &mut Log::default())
            .unwrap_or_else(|e| panic!("operating point {point:?}: {e}"));
        let base_values: Vec<Val> = unknowns.iter().map(|u| get(&base, u)).collect();
        // Idempotent: evaluating again changes nothing.
        let mut again = base.clone();
        again.evaluate_initial(0.0, &mut Log::default()).unwrap();
        for (u, b) in unknowns.iter().zip(&base_values) {
            assert_eq!(
                &get(&again, u),
                b,
                "{} changed when evaluated twice",
                u.name
            );
        }
        for k in M::Vars::variables().iter().filter(|v| is_known(v)) {
            let x = get(&at, k);
            let mut evaluated = 0;
            for y in perturbations(k, &x, strings) {
                let mut m = at.clone();
                set(&mut m, k.name, &y);
                if m.evaluate_initial(0.0, &mut Log::default()).is_err() {
                    continue; // a value the model refuses tells nothing
                }
                evaluated += 1;
                for (u, b) in unknowns.iter().zip(&base_values) {
                    if &get(&m, u) != b {
                        deps.get_mut(&index(u.name)).unwrap().insert(index(k.name));
                    }
                }
            }
            assert!(
                evaluated > 0 || matches!(x, Val::String(_)),
                "{} at {point:?}: no perturbation the model accepts",
                k.name
            );
        }
    }
    deps
}

/// Compares with the description; on a mismatch, panics with the block to paste.
fn check_description<M: Model>(
    file: &str,
    env: &Environment,
    points: &[Vec<(&str, Val)>],
    strings: &BTreeMap<&str, Vec<String>>,
) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("modelDescription")
        .join(file);
    let (md, _) = ModelDescription::load(&path).unwrap();
    let deps = measured::<M>(&md, env, points, strings);
    let declared: BTreeMap<usize, Option<BTreeSet<usize>>> = md
        .initial_unknowns
        .iter()
        .map(|u| {
            (
                u.index,
                u.dependencies.as_ref().map(|d| d.iter().copied().collect()),
            )
        })
        .collect();
    let mut wrong = Vec::new();
    for (u, d) in &deps {
        if declared[u].as_ref() != Some(d) {
            let names = |s: &BTreeSet<usize>| -> Vec<String> {
                s.iter().map(|i| md.variables[i - 1].name.clone()).collect()
            };
            wrong.push(format!(
                "{}: declared {:?}, measured {:?}",
                md.variables[u - 1].name,
                declared[u].as_ref().map(names),
                names(d)
            ));
        }
    }
    if !wrong.is_empty() {
        let mut block = String::from("    <InitialUnknowns>\n");
        for (u, d) in &deps {
            let list: Vec<String> = d.iter().map(|i| i.to_string()).collect();
            block.push_str(&format!(
                "      <Unknown index=\"{u}\" dependencies=\"{}\"/>\n",
                list.join(" ")
            ));
        }
        block.push_str("    </InitialUnknowns>\n");
        panic!(
            "{file}: the InitialUnknowns' dependencies are not the model's:\n{}\n\nThe model's:\n{block}",
            wrong.join("\n")
        );
    }
}

fn scratch_dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("quadfmu-initial-deps-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn plant_initial_unknowns_declare_the_dependencies_of_the_model() {
    let dir = scratch_dir();
    let table = write(
        &dir,
        "loss.csv",
        "soe,loss\n0.0,0.5\n0.2,0.3\n0.5,0.1\n0.8,0.03\n1.0,0.0\n",
    );
    let ocv_table = write(&dir, "ocv.csv", "soc,ocv\n0.0,11.0\n0.5,15.0\n1.0,16.6\n");
    let strings = BTreeMap::from([
        ("thrust.loss_table", vec![table]),
        ("battery.thevenin.ocv_table", vec![ocv_table]),
    ]);
    let armed = |soe: f64| {
        vec![
            ("armed", Val::Boolean(true)),
            ("thrust_cmd", Val::Real(12.0)),
            ("battery.soe_init", Val::Real(soe)),
        ]
    };
    let mut external = armed(1.0);
    external.extend([
        ("battery_source", Val::Integer(1)),
        ("ext_battery.voltage", Val::Real(15.2)),
        ("ext_battery.soe", Val::Real(0.4)),
    ]);
    let mut airborne = armed(0.4);
    airborne.extend([
        ("init.pos.z", Val::Real(-2.0)),
        ("thrust_cmd", Val::Real(16.0)),
        ("thrust_model", Val::Integer(1)),
    ]);
    let thevenin = |mut point: Vec<(&'static str, Val)>| {
        point.push(("battery.model", Val::Integer(1)));
        point
    };
    let points = vec![
        vec![],
        armed(0.5),
        external,
        airborne.clone(),
        thevenin(armed(0.5)),
        thevenin(airborne),
    ];
    check_description::<QuadPlant>("QuadPlant.xml", &Environment::default(), &points, &strings);
}

#[test]
fn battery_initial_unknowns_declare_the_dependencies_of_the_model() {
    // Just below the most the pack delivers (U_oc^2 / 4 R0), at two states of energy, so
    // that `power_limited` shows what it depends on.
    let near_limit = |soe: f64| {
        let mut b = RintBattery::new(&Environment::default());
        b.vars_mut().battery_soe_init = soe;
        b.evaluate_initial(0.0, &mut Log::default()).unwrap();
        let (ocv, r0) = (b.vars().ocv, b.vars().r0);
        vec![
            ("power", Val::Real((1.0 - 1e-7) * ocv * ocv / (4.0 * r0))),
            ("battery.soe_init", Val::Real(soe)),
        ]
    };
    let points = vec![
        vec![],
        vec![
            ("power", Val::Real(150.0)),
            ("battery.soe_init", Val::Real(0.4)),
        ],
        near_limit(1.0),
        near_limit(0.4),
        vec![("power", Val::Real(5000.0))],
    ];
    check_description::<RintBattery>(
        "RintBattery.xml",
        &Environment::default(),
        &points,
        &BTreeMap::new(),
    );
}

#[test]
fn controller_initial_unknowns_declare_the_dependencies_of_the_model() {
    let dir = scratch_dir();
    let times: Vec<f64> = (0..=60).map(|k| f64::from(k) * 10.0).collect();
    let cal = |scale: f64| {
        let losses: Vec<f64> = times
            .iter()
            .map(|t| scale * 0.35 * (t / 600.0).powi(2))
            .collect();
        calibrate(&times, &losses).unwrap().to_json_string()
    };
    let cal_a = write(&dir, "cal_a.json", &cal(1.0));
    let cal_b = write(&dir, "cal_b.json", &cal(1.3));
    let waypoints = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("resources/QuadController/waypoints.json")
        .to_string_lossy()
        .into_owned();
    let other_waypoints = write(
        &dir,
        "waypoints.json",
        r#"{"waypoints": [[0.0, -1.0, -1.0], [3.0, -1.0, -1.0], [3.0, 1.0, -1.0]], "corner_radius": 0.3, "loop": false}"#,
    );
    let strings = BTreeMap::from([
        ("calibration_file", vec![cal_b, String::new()]),
        ("mission_file", vec![other_waypoints]),
    ]);
    let away = [
        ("pos.x", Val::Real(2.0)),
        ("pos.y", Val::Real(-1.0)),
        ("pos.z", Val::Real(-0.5)),
        ("vel.x", Val::Real(0.3)),
        ("att.w", Val::Real(1.0)),
        ("battery.voltage", Val::Real(15.5)),
    ];
    let with = |extra: &[(&'static str, Val)]| {
        let mut p: Vec<(&str, Val)> = away.to_vec();
        p.extend(extra.iter().cloned());
        p
    };
    let points = vec![
        vec![],
        with(&[("calibration_file", Val::String(cal_a.clone()))]),
        with(&[
            ("trajectory", Val::Integer(1)),
            ("calibration_file", Val::String(cal_a.clone())),
            ("T_batt", Val::Real(400.0)),
        ]),
        with(&[
            ("trajectory", Val::Integer(2)),
            ("mission_file", Val::String(waypoints)),
        ]),
        with(&[
            ("trajectory", Val::Integer(3)),
            ("return_policy", Val::Integer(1)),
        ]),
        with(&[("mission_enabled", Val::Boolean(false))]),
    ];
    check_description::<QuadController>(
        "QuadController.xml",
        &Environment::default(),
        &points,
        &strings,
    );
}

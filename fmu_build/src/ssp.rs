//! SSP 1.0 system files: the closed loop as a System Structure Package, written next to the
//! FMUs so that any master that reads SSP (fmpy, libcosim) runs the mission without glue
//! code.
//!
//! - `QuadMission.ssp`: `controller` (QuadController) and `plant` (QuadPlant).
//! - `QuadMissionExtBattery.ssp`: the same with the plant in external-battery mode
//!   (`battery_source = 1`) and `pack` (RintBattery). The battery component is not named
//!   `battery`: OMSimulator resolves its parameter `battery.seed` (hierarchical name
//!   `battery.battery.seed`) as the variable `seed` of the component `battery`.
//!
//! Each archive holds `SystemStructure.ssd`, the FMUs under `resources/` (components refer
//! to them by the relative URI `resources/<Model>.fmu`, as the standard requires for FMUs
//! packaged in the SSP) and `resources/<System>.ssv`.
//!
//! Connections follow docs/interface.md: every output of one component whose name is an input of
//! another is connected to it ("connect equal names": the closed loop, plant `power` to
//! battery `power`, plant `charge_complete` to the controller and to the battery), plus the
//! explicit ones of the external battery (`voltage` and `soe` to the plant's
//! `ext_battery.*`). Everything is resolved against the model descriptions, the single
//! source of every variable: a name that does not exist, a wrong causality or a type
//! mismatch fails the build with the reason.
//!
//! What the masters need, and how the files provide it:
//! - **Parameters.** Each component carries an inline `ssv:ParameterSet` with plain variable
//!   names (the standard's component-level binding; libcosim applies it). fmpy's
//!   `simulate_ssp` applies no binding of the file, only its `parameter_set` argument with
//!   hierarchical names `component.variable`: the system-level binding
//!   `resources/<System>.ssv` holds exactly that set (same values, written from the same
//!   table), to be read with `fmpy.ssp.ssd.read_ssv`. Only Real and Integer parameters are
//!   allowed: fmpy applies a Boolean parameter as true whatever its value and cannot set a
//!   String one, so the build refuses them here.
//! - **Step size.** SSP 1.0 has no step-size attribute; libcosim reads the base step of its
//!   fixed-step algorithm from the `com.opensimulationplatform` annotation of the
//!   `DefaultExperiment` (without it, `from_ssp_file` needs an explicit step). fmpy takes the
//!   step as an argument of `simulate_ssp`. The annotation also sets `numWorkerThreads="0"`:
//!   libcosim then steps the FMUs one after the other in the calling thread. Its worker
//!   threads wait by spinning, and a step of these FMUs takes microseconds: with the
//!   default pool a 2 ms step costs 60 to 80 us instead of about 10 us, and every worker
//!   thread burns a core even between steps.
//! - **Connectors.** Only connected inputs get a connector: fmpy writes every input connector
//!   into its FMU before every step (0.0 when unconnected) and pairs an unconnected input
//!   with a stale connection. Outputs that are not connected but worth recording (mode,
//!   return count, thrust loss, ...) get a connector too: fmpy records exactly the
//!   connectors.
//!
//! Both files are validated against the SSP 1.0 schemas that fmpy ships (or
//! `$SSP_XSD_DIR`) with xmllint before they are written; an invalid file is not shipped.

use fmi_description::{Causality, ModelDescription, ScalarVariable, VarType, WorkspaceFmu};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use zip::write::SimpleFileOptions;

/// The communication step the FMUs are designed for (docs/interface.md, "Coupling").
pub const STEP_SIZE: f64 = 0.002;

/// The vehicle's physical parameters, bound to one value in every component that declares
/// them: the controller must believe the plant's mass, gravity and actuator limit. The
/// value is the start value of the descriptions, which must agree.
pub const VEHICLE_PARAMETERS: &[&str] = &["mass", "g", "thrust_max"];

/// One FMU instance of a system.
pub struct ComponentDef {
    /// Instance name: the prefix of hierarchical names (`plant.battery_source`), and the
    /// unit name the Python runner uses for the same coupling.
    pub name: &'static str,
    /// modelIdentifier: `modelDescription/<model>.xml`, `<model>.fmu`.
    pub model: &'static str,
    /// Parameters written into the parameter sets: (name, value); `None` takes the start
    /// value of the model description, so the file shows the current default.
    pub parameters: &'static [(&'static str, Option<&'static str>)],
    /// Outputs that are not connected but get a connector, for recording.
    pub observe: &'static [&'static str],
}

/// One system file.
pub struct SystemDef {
    pub name: &'static str,
    pub description: &'static str,
    pub components: Vec<ComponentDef>,
    /// Connections beyond equal names: (start component, output, end component, input).
    pub connections: &'static [(&'static str, &'static str, &'static str, &'static str)],
    pub stop_time: f64,
}

const CONTROLLER: ComponentDef = ComponentDef {
    name: "controller",
    model: "QuadController",
    parameters: &[
        ("controller", None),
        ("trajectory", Some("1")),
        ("return_policy", None),
        ("t_gen_end", None),
    ],
    observe: &[
        "mode",
        "emergency",
        "t_gen",
        "thrust_loss_est",
        "dT_M",
        "mission_status",
        "return_count",
    ],
};

const PLANT_OBSERVE: &[&str] = &["thrust_loss", "battery.soe", "crashed", "charge_count"];

/// The two systems the build writes.
pub fn systems() -> Vec<SystemDef> {
    vec![
        SystemDef {
            name: "QuadMission",
            description: "QuadController and QuadPlant in closed loop: the default mission \
                          (lawnmower surveillance, return to the pad, recharge, resume)",
            components: vec![
                CONTROLLER,
                ComponentDef {
                    name: "plant",
                    model: "QuadPlant",
                    parameters: &[
                        ("battery_source", Some("0")),
                        ("thrust_model", None),
                        ("battery.soe_init", None),
                        ("battery.discharge_factor", None),
                        ("battery.seed", None),
                    ],
                    observe: PLANT_OBSERVE,
                },
            ],
            connections: &[],
            stop_time: 2400.0,
        },
        SystemDef {
            name: "QuadMissionExtBattery",
            description: "The default mission with the plant in external-battery mode and \
                          RintBattery as its battery (power in, voltage and SOE out, recharged \
                          on the pad through charge_complete)",
            components: vec![
                CONTROLLER,
                ComponentDef {
                    name: "plant",
                    model: "QuadPlant",
                    parameters: &[("battery_source", Some("1")), ("thrust_model", None)],
                    observe: PLANT_OBSERVE,
                },
                ComponentDef {
                    name: "pack",
                    model: "RintBattery",
                    parameters: &[
                        ("battery.soe_init", None),
                        ("battery.discharge_factor", None),
                        ("battery.seed", None),
                    ],
                    observe: &[],
                },
            ],
            connections: &[
                ("pack", "voltage", "plant", "ext_battery.voltage"),
                ("pack", "soe", "plant", "ext_battery.soe"),
            ],
            stop_time: 2400.0,
        },
    ]
}

/// A connection resolved against the descriptions.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Connection {
    pub start: (String, String),
    pub end: (String, String),
    pub ty: VarType,
}

/// A parameter value resolved against a description.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    pub name: String,
    pub ty: VarType,
    pub value: String,
}

/// One component with its description, connectors and parameters.
pub struct Resolved {
    pub name: String,
    pub model: String,
    /// (variable, kind) in description order.
    pub connectors: Vec<(ScalarVariable, &'static str)>,
    pub parameters: Vec<Parameter>,
}

/// A system resolved against the descriptions.
pub struct ResolvedSystem {
    pub name: String,
    pub description: String,
    pub stop_time: f64,
    pub components: Vec<Resolved>,
    pub connections: Vec<Connection>,
}

fn var<'a>(md: &'a ModelDescription, comp: &str, name: &str) -> Result<&'a ScalarVariable, String> {
    md.variable(name).ok_or_else(|| {
        format!(
            "{comp} ({}) has no variable '{name}' in its model description",
            md.model_name
        )
    })
}

fn parameter(
    md: &ModelDescription,
    comp: &str,
    name: &str,
    value: Option<&str>,
) -> Result<Parameter, String> {
    let v = var(md, comp, name)?;
    if v.causality != Causality::Parameter {
        return Err(format!(
            "{comp}.{name} is a {} variable, not a parameter",
            v.causality.as_str()
        ));
    }
    let value = match value.or(v.start.as_deref()) {
        Some(x) => x.to_owned(),
        None => {
            return Err(format!(
                "{comp}.{name} has no start value and none is given"
            ))
        }
    };
    let ok = match v.ty {
        VarType::Real => value.parse::<f64>().map(|x| x.is_finite()).unwrap_or(false),
        VarType::Integer => value.parse::<i32>().is_ok(),
        VarType::Boolean | VarType::String => {
            return Err(format!(
                "{comp}.{name} is a {} parameter: fmpy's simulate_ssp applies Boolean \
                 parameters as true whatever their value and cannot set String ones, so the \
                 SSP parameter sets hold Real and Integer parameters only",
                v.ty.as_str()
            ))
        }
    };
    if !ok {
        return Err(format!(
            "{comp}.{name}: '{value}' is not a valid {} value",
            v.ty.as_str()
        ));
    }
    Ok(Parameter {
        name: name.to_owned(),
        ty: v.ty,
        value,
    })
}

/// Resolves `def` against the descriptions in `md_dir` (`<model>.xml` each).
pub fn resolve(def: &SystemDef, md_dir: &Path) -> Result<ResolvedSystem, String> {
    let mut mds = BTreeMap::new();
    for c in &def.components {
        let path = md_dir.join(format!("{}.xml", c.model));
        let (md, _) = ModelDescription::load(&path).map_err(|e| e.to_string())?;
        if mds.insert(c.name, md).is_some() {
            return Err(format!("{}: two components named '{}'", def.name, c.name));
        }
    }
    // Connections: equal names between every ordered pair, then the explicit ones.
    let mut conns: Vec<Connection> = Vec::new();
    for a in &def.components {
        for b in &def.components {
            if a.name == b.name {
                continue;
            }
            let (ma, mb) = (&mds[a.name], &mds[b.name]);
            for out in ma
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Output)
            {
                if let Some(inp) = mb.variable(&out.name) {
                    if inp.causality == Causality::Input {
                        conns.push(Connection {
                            start: (a.name.into(), out.name.clone()),
                            end: (b.name.into(), inp.name.clone()),
                            ty: out.ty,
                        });
                    }
                }
            }
        }
    }
    for &(sc, sv, ec, ev) in def.connections {
        let md_s = mds
            .get(sc)
            .ok_or_else(|| format!("{}: connection from unknown component '{sc}'", def.name))?;
        let md_e = mds
            .get(ec)
            .ok_or_else(|| format!("{}: connection to unknown component '{ec}'", def.name))?;
        let (s, e) = (var(md_s, sc, sv)?, var(md_e, ec, ev)?);
        if s.causality != Causality::Output || e.causality != Causality::Input {
            return Err(format!(
                "{}: {sc}.{sv} -> {ec}.{ev} must go from an output to an input \
                 (they are {} and {})",
                def.name,
                s.causality.as_str(),
                e.causality.as_str()
            ));
        }
        conns.push(Connection {
            start: (sc.into(), sv.into()),
            end: (ec.into(), ev.into()),
            ty: s.ty,
        });
    }
    let mut ends: BTreeMap<(String, String), (String, String)> = BTreeMap::new();
    for c in &conns {
        let e = &mds[c.end.0.as_str()];
        let ty = var(e, &c.end.0, &c.end.1)?.ty;
        if ty != c.ty {
            return Err(format!(
                "{}: {}.{} ({}) cannot feed {}.{} ({})",
                def.name,
                c.start.0,
                c.start.1,
                c.ty.as_str(),
                c.end.0,
                c.end.1,
                ty.as_str()
            ));
        }
        if let Some(prev) = ends.insert(c.end.clone(), c.start.clone()) {
            return Err(format!(
                "{}: {}.{} is connected twice, from {}.{} and {}.{}",
                def.name, c.end.0, c.end.1, prev.0, prev.1, c.start.0, c.start.1
            ));
        }
    }
    let vehicle = vehicle_values(def, &mds)?;
    let mut components = Vec::new();
    for c in &def.components {
        let md = mds.remove(c.name).expect("loaded above");
        let used = |kind_in: bool, v: &ScalarVariable| {
            conns.iter().any(|k| {
                let (comp, name) = if kind_in { &k.end } else { &k.start };
                comp == c.name && name == &v.name
            })
        };
        for o in c.observe {
            let v = var(&md, c.name, o)?;
            if v.causality != Causality::Output {
                return Err(format!(
                    "{}: {}.{o} is observed but is not an output",
                    def.name, c.name
                ));
            }
        }
        let connectors = md
            .variables
            .iter()
            .filter_map(|v| match v.causality {
                Causality::Input if used(true, v) => Some((v.clone(), "input")),
                Causality::Output if used(false, v) || c.observe.contains(&v.name.as_str()) => {
                    Some((v.clone(), "output"))
                }
                _ => None,
            })
            .collect();
        let mut parameters = c
            .parameters
            .iter()
            .map(|&(n, value)| parameter(&md, c.name, n, value))
            .collect::<Result<Vec<_>, _>>()?;
        for (name, value) in &vehicle {
            if md.variable(name).is_some() && !parameters.iter().any(|p| &p.name == name) {
                parameters.push(parameter(&md, c.name, name, Some(value))?);
            }
        }
        components.push(Resolved {
            name: c.name.into(),
            model: c.model.into(),
            connectors,
            parameters,
        });
    }
    Ok(ResolvedSystem {
        name: def.name.into(),
        description: def.description.into(),
        stop_time: def.stop_time,
        components,
        connections: conns,
    })
}

/// The one value of each [`VEHICLE_PARAMETERS`] entry: the start value every component's
/// description gives it (an error if two disagree).
fn vehicle_values(
    def: &SystemDef,
    mds: &BTreeMap<&str, ModelDescription>,
) -> Result<Vec<(String, String)>, String> {
    let mut out = Vec::new();
    for name in VEHICLE_PARAMETERS {
        let mut value: Option<(&str, String)> = None;
        for c in &def.components {
            let Some(v) = mds[c.name].variable(name) else {
                continue;
            };
            let start = v.start.clone().ok_or_else(|| {
                format!("{}: {}.{name} has no start value to bind", def.name, c.name)
            })?;
            match &value {
                Some((first, x)) if x.parse::<f64>().ok() != start.parse::<f64>().ok() => {
                    return Err(format!(
                        "{}: {first}.{name} = {x} but {}.{name} = {start}: the vehicle \
                         parameters must have one value in every component",
                        def.name, c.name
                    ))
                }
                Some(_) => {}
                None => value = Some((c.name, start)),
            }
        }
        if let Some((_, x)) = value {
            out.push((name.to_string(), x));
        }
    }
    Ok(out)
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn type_element(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "Real",
        VarType::Integer => "Integer",
        VarType::Boolean => "Boolean",
        VarType::String => "String",
    }
}

const NAMESPACES: &str = "xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\"
  xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\"
  xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\"";

/// `<ssv:Parameters>`.
fn parameters_xml(o: &mut String, indent: &str, params: &[Parameter]) {
    o.push_str(&format!("{indent}<ssv:Parameters>\n"));
    for p in params {
        o.push_str(&format!(
            "{indent}  <ssv:Parameter name=\"{}\"><ssv:{} value=\"{}\"/></ssv:Parameter>\n",
            esc(&p.name),
            type_element(p.ty),
            esc(&p.value)
        ));
    }
    o.push_str(&format!("{indent}</ssv:Parameters>\n"));
}

/// Name of the system-level parameter file inside the archive.
pub fn ssv_resource(sys: &ResolvedSystem) -> String {
    format!("resources/{}.ssv", sys.name)
}

/// `SystemStructure.ssd`.
pub fn ssd_xml(sys: &ResolvedSystem) -> String {
    let mut o = String::new();
    o.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    o.push_str(&format!(
        "<ssd:SystemStructureDescription {NAMESPACES}\n  \
         xmlns:osp=\"http://opensimulationplatform.com/SSP/OSPAnnotations\"\n  \
         xmlns:oms=\"https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd\"\n  \
         version=\"1.0\" name=\"{}\" generationTool=\"fmu_build (quadfmu)\">\n",
        esc(&sys.name)
    ));
    o.push_str(&format!(
        "  <ssd:System name=\"{}\" description=\"{}\">\n",
        esc(&sys.name),
        esc(&sys.description)
    ));
    o.push_str(&format!(
        "    <!-- fmpy: simulate_ssp(ssp, parameter_set=fmpy.ssp.ssd.read_ssv(ssp, \
         resource=\"{0}\"), step_size={STEP_SIZE}, stop_time=...) -->\n    \
         <ssd:ParameterBindings>\n      <ssd:ParameterBinding source=\"{0}\"/>\n    \
         </ssd:ParameterBindings>\n",
        esc(&ssv_resource(sys))
    ));
    o.push_str("    <ssd:Elements>\n");
    for c in &sys.components {
        o.push_str(&format!(
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" \
             source=\"resources/{}.fmu\">\n",
            esc(&c.name),
            esc(&c.model)
        ));
        o.push_str("        <ssd:Connectors>\n");
        for (v, kind) in &c.connectors {
            o.push_str(&format!(
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:{}/></ssd:Connector>\n",
                esc(&v.name),
                type_element(v.ty)
            ));
        }
        o.push_str("        </ssd:Connectors>\n");
        if !c.parameters.is_empty() {
            o.push_str(
                "        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            \
                 <ssd:ParameterValues>\n",
            );
            o.push_str(&format!(
                "              <ssv:ParameterSet version=\"1.0\" name=\"{}\">\n",
                esc(&sys.name)
            ));
            parameters_xml(&mut o, "                ", &c.parameters);
            o.push_str(
                "              </ssv:ParameterSet>\n            </ssd:ParameterValues>\n          \
                 </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n",
            );
        }
        o.push_str("      </ssd:Component>\n");
    }
    o.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for k in &sys.connections {
        o.push_str(&format!(
            "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" \
             endConnector=\"{}\"/>\n",
            esc(&k.start.0),
            esc(&k.start.1),
            esc(&k.end.0),
            esc(&k.end.1)
        ));
    }
    o.push_str("    </ssd:Connections>\n");
    // OMSimulator: without its SimulationInformation it cannot pick a master for the
    // system ("[NewSystem] internal error").
    o.push_str(&format!(
        "    <ssd:Annotations>\n      <ssc:Annotation type=\"org.openmodelica\">\n        \
         <oms:Annotations><oms:SimulationInformation>\
         <oms:FixedStepMaster description=\"oms-ma\" stepSize=\"{STEP_SIZE}\"/>\
         </oms:SimulationInformation></oms:Annotations>\n      </ssc:Annotation>\n    \
         </ssd:Annotations>\n  </ssd:System>\n"
    ));
    o.push_str(&format!(
        "  <ssd:DefaultExperiment startTime=\"0\" stopTime=\"{}\">\n    <ssd:Annotations>\n      \
         <ssc:Annotation type=\"com.opensimulationplatform\">\n        <osp:Algorithm>\
         <osp:FixedStepAlgorithm baseStepSize=\"{STEP_SIZE}\" \
         numWorkerThreads=\"0\"/></osp:Algorithm>\n      \
         </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>\n",
        sys.stop_time
    ));
    o.push_str("</ssd:SystemStructureDescription>\n");
    o
}

/// `resources/<System>.ssv`: every component's parameters with hierarchical names.
pub fn ssv_xml(sys: &ResolvedSystem) -> String {
    let mut o = String::new();
    o.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    o.push_str(&format!(
        "<ssv:ParameterSet {NAMESPACES}\n  version=\"1.0\" name=\"{}\" \
         generationTool=\"fmu_build (quadfmu)\">\n",
        esc(&sys.name)
    ));
    let all: Vec<Parameter> = sys
        .components
        .iter()
        .flat_map(|c| {
            c.parameters.iter().map(move |p| Parameter {
                name: format!("{}.{}", c.name, p.name),
                ..p.clone()
            })
        })
        .collect();
    parameters_xml(&mut o, "  ", &all);
    o.push_str("</ssv:ParameterSet>\n");
    o
}

/// Finds the SSP 1.0 schema directory: `$SSP_XSD_DIR`, else fmpy's copy in `.venv`.
pub fn find_schema_dir(project: &Path) -> Result<PathBuf, String> {
    const SSD: &str = "SystemStructureDescription.xsd";
    if let Ok(dir) = std::env::var("SSP_XSD_DIR") {
        let p = PathBuf::from(dir);
        return if p.join(SSD).is_file() {
            Ok(p)
        } else {
            Err(format!(
                "SSP_XSD_DIR is set but {} does not exist",
                p.join(SSD).display()
            ))
        };
    }
    let lib = project.join(".venv/lib");
    if let Ok(entries) = std::fs::read_dir(&lib) {
        for e in entries.flatten() {
            let p = e.path().join("site-packages/fmpy/ssp/schema");
            if p.join(SSD).is_file() {
                return Ok(p);
            }
        }
    }
    Err(format!(
        "the SSP 1.0 schemas were not found (looked for fmpy's copy under {}); run \
         scripts/bootstrap.sh, or set SSP_XSD_DIR to a directory holding {SSD}",
        lib.display()
    ))
}

fn validate(what: &str, xml: &str, schema: &Path, staging: &Path) -> Result<(), String> {
    std::fs::write(staging, xml).map_err(|e| format!("{}: {e}", staging.display()))?;
    let out = Command::new("xmllint")
        .arg("--noout")
        .arg("--schema")
        .arg(schema)
        .arg(staging)
        .output()
        .map_err(|e| {
            format!("cannot run xmllint ({e}); install libxml2-utils (scripts/bootstrap.sh does)")
        });
    std::fs::remove_file(staging).ok();
    let out = out?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "{what} does not validate against {}:\n{}",
            schema.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

fn zip_err(e: zip::result::ZipError) -> String {
    format!("writing the archive: {e}")
}

/// Every component of `def` is one of the workspace's FMUs (Cargo.toml's list), or an
/// error naming the component and the FMUs there are.
fn check_models_are_workspace_fmus(def: &SystemDef, fmus: &[WorkspaceFmu]) -> Result<(), String> {
    for c in &def.components {
        if !fmus.iter().any(|f| f.model_identifier == c.model) {
            let known: Vec<&str> = fmus.iter().map(|f| f.model_identifier.as_str()).collect();
            return Err(format!(
                "system {}: component {} is model {}, which is not one of the workspace's \
                 FMUs ({}; Cargo.toml's [[workspace.metadata.fmu]])",
                def.name,
                c.name,
                c.model,
                known.join(", ")
            ));
        }
    }
    Ok(())
}

/// Resolves, validates and writes every system of [`systems`] into `out_dir`, which must
/// already hold the FMUs. Returns the paths written.
pub fn write_all(project: &Path, out_dir: &Path) -> Result<Vec<PathBuf>, String> {
    let schemas = find_schema_dir(project)?;
    let md_dir = project.join("modelDescription");
    let fmus = fmi_description::workspace_fmus(&project.join("Cargo.toml"))?;
    let mut written = Vec::new();
    for def in systems() {
        check_models_are_workspace_fmus(&def, &fmus)?;
        let sys = resolve(&def, &md_dir)?;
        let ssd = ssd_xml(&sys);
        let ssv = ssv_xml(&sys);
        validate(
            &format!("{}: SystemStructure.ssd", sys.name),
            &ssd,
            &schemas.join("SystemStructureDescription.xsd"),
            &out_dir.join(format!("{}.ssd.part", sys.name)),
        )?;
        validate(
            &format!("{}: {}", sys.name, ssv_resource(&sys)),
            &ssv,
            &schemas.join("SystemStructureParameterValues.xsd"),
            &out_dir.join(format!("{}.ssv.part", sys.name)),
        )?;
        let path = out_dir.join(format!("{}.ssp", sys.name));
        let part = out_dir.join(format!("{}.ssp.part", sys.name));
        let file = File::create(&part).map_err(|e| format!("{}: {e}", part.display()))?;
        let mut zip = zip::ZipWriter::new(file);
        let deflated = SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .last_modified_time(zip::DateTime::default());
        // FMUs are archives already.
        let stored = deflated.compression_method(zip::CompressionMethod::Stored);
        let mut add = |name: &str, data: &[u8], opts| -> Result<(), String> {
            zip.start_file(name, opts).map_err(zip_err)?;
            zip.write_all(data)
                .map_err(|e| format!("writing {name}: {e}"))
        };
        add("SystemStructure.ssd", ssd.as_bytes(), deflated)?;
        add(&ssv_resource(&sys), ssv.as_bytes(), deflated)?;
        let mut models: Vec<&str> = sys.components.iter().map(|c| c.model.as_str()).collect();
        models.sort();
        models.dedup();
        for m in models {
            let fmu = out_dir.join(format!("{m}.fmu"));
            let data = std::fs::read(&fmu).map_err(|e| {
                format!(
                    "{}: {e} (the FMUs are packaged before the SSP files)",
                    fmu.display()
                )
            })?;
            add(&format!("resources/{m}.fmu"), &data, stored)?;
        }
        zip.finish().map_err(zip_err)?;
        std::fs::rename(&part, &path).map_err(|e| format!("{}: {e}", path.display()))?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn md_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .parent()
            .unwrap()
            .join("modelDescription")
    }

    fn conn(s: &str, sv: &str, e: &str, ev: &str) -> (String, String, String, String) {
        (s.into(), sv.into(), e.into(), ev.into())
    }

    fn pairs(sys: &ResolvedSystem) -> Vec<(String, String, String, String)> {
        sys.connections
            .iter()
            .map(|c| {
                (
                    c.start.0.clone(),
                    c.start.1.clone(),
                    c.end.0.clone(),
                    c.end.1.clone(),
                )
            })
            .collect()
    }

    #[test]
    fn closed_loop_connects_equal_names_both_ways() {
        let defs = systems();
        let sys = resolve(&defs[0], &md_dir()).unwrap();
        let p = pairs(&sys);
        for v in [
            "pos.x",
            "vel.z",
            "att.w",
            "battery.voltage",
            "on_ground",
            "charge_complete",
        ] {
            assert!(p.contains(&conn("plant", v, "controller", v)), "{v}");
        }
        for v in [
            "thrust_cmd",
            "omega_cmd.x",
            "omega_cmd.y",
            "omega_cmd.z",
            "armed",
        ] {
            assert!(p.contains(&conn("controller", v, "plant", v)), "{v}");
        }
        // 3 + 3 + 4 + voltage + on_ground + charge_complete; 5 back.
        assert_eq!(p.len(), 13 + 5);
        // No connector for the inputs left open (wind, external battery).
        let plant = &sys.components[1];
        assert!(!plant
            .connectors
            .iter()
            .any(|(v, _)| v.name.starts_with("wind_force") || v.name.starts_with("ext_battery")));
    }

    #[test]
    fn external_battery_system_has_the_interface_connections() {
        let defs = systems();
        let sys = resolve(&defs[1], &md_dir()).unwrap();
        let p = pairs(&sys);
        for c in [
            conn("plant", "power", "pack", "power"),
            conn("plant", "charge_complete", "pack", "charge_complete"),
            conn("pack", "voltage", "plant", "ext_battery.voltage"),
            conn("pack", "soe", "plant", "ext_battery.soe"),
        ] {
            assert!(p.contains(&c), "{c:?}");
        }
        assert_eq!(p.len(), 18 + 4);
        let plant = sys.components.iter().find(|c| c.name == "plant").unwrap();
        assert!(plant
            .parameters
            .iter()
            .any(|q| q.name == "battery_source" && q.value == "1"));
        let ssv = ssv_xml(&sys);
        assert!(ssv.contains("name=\"plant.battery_source\"><ssv:Integer value=\"1\"/>"));
        assert!(ssv.contains("name=\"pack.battery.soe_init\"><ssv:Real value=\"1.0\"/>"));
        let ssd = ssd_xml(&sys);
        assert!(
            ssd.contains("<osp:FixedStepAlgorithm baseStepSize=\"0.002\" numWorkerThreads=\"0\"/>")
        );
        assert!(ssd.contains("source=\"resources/RintBattery.fmu\""));
    }

    #[test]
    fn every_component_is_a_workspace_fmu_or_the_system_is_refused() {
        let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("../Cargo.toml");
        let fmus = fmi_description::workspace_fmus(&manifest).unwrap();
        for def in systems() {
            check_models_are_workspace_fmus(&def, &fmus).unwrap();
        }
        let mut def = systems().remove(0);
        def.components[0].model = "QuadControler";
        let e = check_models_are_workspace_fmus(&def, &fmus).unwrap_err();
        assert!(
            e.contains("model QuadControler, which is not one of"),
            "{e}"
        );
    }

    #[test]
    fn vehicle_parameters_have_one_value_in_plant_and_controller() {
        for def in systems() {
            let sys = resolve(&def, &md_dir()).unwrap();
            let value = |comp: &str, name: &str| {
                sys.components
                    .iter()
                    .find(|c| c.name == comp)
                    .and_then(|c| c.parameters.iter().find(|p| p.name == name))
                    .map(|p| p.value.parse::<f64>().unwrap())
                    .unwrap_or_else(|| panic!("{}: {comp}.{name} is not bound", def.name))
            };
            for name in VEHICLE_PARAMETERS {
                assert_eq!(value("plant", name), value("controller", name), "{name}");
            }
            assert_eq!(value("controller", "thrust_max"), 16.0);
        }
    }

    #[test]
    fn wrong_definitions_are_refused_with_the_reason() {
        let bad_param = SystemDef {
            name: "Bad",
            description: "",
            components: vec![ComponentDef {
                name: "controller",
                model: "QuadController",
                parameters: &[("mission_enabled", None)],
                observe: &[],
            }],
            connections: &[],
            stop_time: 1.0,
        };
        let e = resolve(&bad_param, &md_dir()).err().unwrap();
        assert!(e.contains("Boolean parameter"), "{e}");
        let bad_conn = SystemDef {
            name: "Bad",
            description: "",
            components: vec![CONTROLLER],
            connections: &[("controller", "mode", "controller", "pos.x")],
            stop_time: 1.0,
        };
        let e = resolve(&bad_conn, &md_dir()).err().unwrap();
        assert!(e.contains("cannot feed"), "{e}");
        let bad_name = SystemDef {
            name: "Bad",
            description: "",
            components: vec![ComponentDef {
                name: "plant",
                model: "QuadPlant",
                parameters: &[("battery.no_such", None)],
                observe: &[],
            }],
            connections: &[],
            stop_time: 1.0,
        };
        let e = resolve(&bad_name, &md_dir()).err().unwrap();
        assert!(e.contains("no variable 'battery.no_such'"), "{e}");
    }
}

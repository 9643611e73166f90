//! `fmu_build`: builds the shared library and packages the FMUs.
//!
//! ```text
//! cargo run --release -p fmu_build            # build and package into target/fmu
//! cargo run --release -p fmu_build -- --out DIR
//! cargo run --release -p fmu_build -- --calibration FILE
//! cargo run --release -p fmu_build -- calibrate [--out FILE] [--plant NAME=VALUE]... [--controller NAME=VALUE]...
//! cargo run --release -p fmu_build -- calibrate --record FILE [--out FILE]
//! cargo run -p fmu_build -- merge A.fmu B.fmu -o C.fmu
//! ```
//!
//! Every FMU ships a binary for each of [`platforms::for_host`] (linux64 and win64, or
//! darwin64 on a Mac); `merge` adds the binaries of the same FMU built elsewhere.
//!
//! Packaging runs the endurance-test calibration of the mission manager (section 4 of the
//! paper, [`quadfmu::calibration`]) against the default plant and ships it as the
//! controller's `resources/calibration.json`. `calibrate` does the same for other plant
//! (or controller) parameters, or fits a record `time,thrust_loss_est` (CSV) made
//! elsewhere, for example by the Python runner against another plant FMU.
//!
//! Every description is checked by the rules of FMI 2.0 (`fmi_description`) and validated
//! against the FMI 2.0 schema before it is packaged; a description that fails either is
//! not shipped, and the reason is printed.

mod docs;
mod merge;
mod package;
mod platforms;
mod ssp;
mod xsd;

use fmi_description::WorkspaceFmu;
use package::{FmuContent, Layout};
use quadfmu::calibration::{calibrate_by_flight, EnduranceSetup};
use quadfmu::cosim::Value;
use quadfmu::fmu::quad_controller::CALIBRATION_RESOURCE;

/// The FMU that ships the calibration of its return threshold as a resource.
const CALIBRATION_FMU: &str = quadfmu::fmu::quad_controller::MODEL_IDENTIFIER;
use quadfmu::mission::threshold::Calibration;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

fn project_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("fmu_build lives inside the workspace")
        .to_path_buf()
}

fn target_dir(project: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| project.join("target"))
}

/// The workspace's FMUs (`[[workspace.metadata.fmu]]` in the top-level Cargo.toml).
fn workspace_fmus(project: &Path) -> Result<Vec<WorkspaceFmu>, String> {
    fmi_description::workspace_fmus(&project.join("Cargo.toml"))
}

/// Builds the FMU crates' libraries natively in release mode (`target/release/lib<crate>.so`,
/// the builds the benchmarks compare) and returns the directory they are in.
fn build_native(project: &Path, fmus: &[WorkspaceFmu]) -> Result<PathBuf, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .arg("build")
        .args(platforms::cargo_build_args(fmus))
        .current_dir(project)
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err("building the libraries failed".into());
    }
    let dir = target_dir(project).join("release");
    for f in fmus {
        let lib = dir.join(f.built_library(
            std::env::consts::DLL_PREFIX,
            std::env::consts::DLL_EXTENSION,
        ));
        if !lib.is_file() {
            return Err(format!("the build did not produce {}", lib.display()));
        }
    }
    Ok(dir)
}

const USAGE: &str = "usage:
  fmu_build [--out DIR] [--calibration FILE]
      build the FMU crates and write one FMU per [[workspace.metadata.fmu]] of Cargo.toml
      to DIR (default target/fmu), with the default calibration in the controller (or
      FILE's bytes, checked; e.g. another machine's, for merge), and the SSP system files
      QuadMission.ssp and QuadMissionExtBattery.ssp next to them
  fmu_build calibrate [--out FILE] [--plant NAME=VALUE]... [--controller NAME=VALUE]...
      fly the endurance test natively and write the calibration JSON (default
      calibration.json); values are numbers, true/false, or text
  fmu_build calibrate --record FILE [--out FILE]
      fit a record 'time,thrust_loss_est' (CSV, header allowed) instead of flying
  fmu_build merge A.fmu B.fmu -o C.fmu
      one FMU with the binaries of both (the same FMU built on different machines):
      refused unless the descriptions and all files outside binaries/ are identical
      and a platform both carry has the same bytes in both";

struct Args {
    out: PathBuf,
    /// A calibration to ship instead of flying the endurance test (its bytes unchanged).
    calibration: Option<PathBuf>,
}

fn parse_args(project: &Path, args: &[String]) -> Result<Args, String> {
    let mut out = target_dir(project).join("fmu");
    let mut calibration = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = PathBuf::from(it.next().ok_or("--out needs a directory")?),
            "--calibration" => {
                calibration = Some(PathBuf::from(
                    it.next().ok_or("--calibration needs a file")?,
                ))
            }
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            other => return Err(format!("unknown argument '{other}' (try --help)")),
        }
    }
    Ok(Args { out, calibration })
}

/// A NAME=VALUE argument as a parameter value: integer, real, boolean or string.
fn parse_assignment(s: &str) -> Result<(String, Value), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("'{s}' is not NAME=VALUE"))?;
    let value = if let Ok(i) = v.parse::<i32>() {
        Value::Integer(i)
    } else if let Ok(x) = v.parse::<f64>() {
        Value::Real(x)
    } else if v == "true" || v == "false" {
        Value::Boolean(v == "true")
    } else {
        Value::String(v.to_owned())
    };
    Ok((k.to_owned(), value))
}

/// Reads a `time,loss` CSV record.
fn read_record(path: &Path) -> Result<(Vec<f64>, Vec<f64>), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let (mut t, mut l) = (Vec::new(), Vec::new());
    for (n, line) in text.lines().enumerate() {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        match (
            cells.first().and_then(|c| c.parse::<f64>().ok()),
            cells.get(1).and_then(|c| c.parse::<f64>().ok()),
        ) {
            (Some(a), Some(b)) => {
                t.push(a);
                l.push(b);
            }
            _ if n == 0 => {}
            _ => {
                return Err(format!(
                    "{} line {}: expected 'time,thrust_loss_est', got '{line}'",
                    path.display(),
                    n + 1
                ))
            }
        }
    }
    Ok((t, l))
}

fn write_calibration(cal: &Calibration, out: &Path) -> Result<(), String> {
    std::fs::write(out, cal.to_json_string()).map_err(|e| format!("{}: {e}", out.display()))
}

fn calibrate_command(args: &[String]) -> Result<(), String> {
    let mut out = PathBuf::from("calibration.json");
    let mut setup = EnduranceSetup::default();
    let mut record = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut next = || it.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--out" => out = PathBuf::from(next()?),
            "--record" => record = Some(PathBuf::from(next()?)),
            "--plant" => setup.plant.push(parse_assignment(next()?)?),
            "--controller" => setup.controller.push(parse_assignment(next()?)?),
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(());
            }
            other => return Err(format!("unknown argument '{other}' (try --help)")),
        }
    }
    let cal = match record {
        Some(path) => {
            let (t, l) = read_record(&path)?;
            quadfmu::mission::threshold::calibrate(&t, &l)
                .map_err(|e| format!("fitting {}: {e}", path.display()))?
        }
        None => {
            let (cal, rec) = calibrate_by_flight(&setup)?;
            println!("endurance flight: {}", rec.end);
            cal
        }
    };
    write_calibration(&cal, &out)?;
    println!("T_batt = {:.1} s; wrote {}", cal.t_batt, out.display());
    Ok(())
}

fn run() -> Result<(), String> {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    match argv.first().map(String::as_str) {
        Some("calibrate") => return calibrate_command(&argv[1..]),
        Some("merge") => return merge::command(&argv[1..]),
        _ => {}
    }
    let project = project_dir();
    let args = parse_args(&project, &argv)?;
    let schema = xsd::find_schema(&project)?;
    // A given calibration is checked before the builds, so that a bad file fails at once.
    let given_calibration = match &args.calibration {
        Some(path) => {
            let text =
                std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
            let cal = Calibration::from_json_str(&text, &path.display().to_string())
                .map_err(|e| e.to_string())?;
            println!(
                "calibration: {}; T_batt = {:.1} s",
                path.display(),
                cal.t_batt
            );
            Some(text)
        }
        None => None,
    };
    let fmus = workspace_fmus(&project)?;
    let native = build_native(&project, &fmus)?;
    println!("native libraries: {}", native.display());
    let binaries = platforms::build_all(
        &project,
        &target_dir(&project),
        &platforms::for_host(),
        &fmus,
    )?;
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let layout = Layout {
        project: project.clone(),
        binaries,
        out_dir: args.out.clone(),
    };
    let calibration_json = match given_calibration {
        Some(text) => text,
        None => {
            let (cal, rec) = calibrate_by_flight(&EnduranceSetup::default())?;
            println!(
                "calibration: endurance flight until {}; T_batt = {:.1} s",
                rec.end, cal.t_batt
            );
            cal.to_json_string()
        }
    };
    let calibration = Some((
        CALIBRATION_RESOURCE.to_owned(),
        calibration_json.into_bytes(),
    ));
    let contents: Vec<FmuContent> = fmus
        .into_iter()
        .map(|fmu| FmuContent {
            resources: if fmu.model_identifier == CALIBRATION_FMU {
                calibration.clone().into_iter().collect()
            } else {
                vec![]
            },
            fmu,
        })
        .collect();
    for f in &contents {
        let path = package::package(&layout, f, &schema)?;
        println!("wrote {}", path.display());
    }
    for path in ssp::write_all(&project, &args.out)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fmu_build: error: {e}");
            ExitCode::FAILURE
        }
    }
}

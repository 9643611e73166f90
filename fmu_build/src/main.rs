//! `fmu_build`: builds the shared library and packages the FMUs.
//!
//! ```text
//! cargo run --release -p fmu_build            # build and package into target/fmu
//! cargo run --release -p fmu_build -- --out DIR
//! ```
//!
//! Every description is checked by the rules of FMI 2.0 (`fmi_description`) and validated
//! against the FMI 2.0 schema before it is packaged; a description that fails either is
//! not shipped, and the reason is printed.

mod docs;
mod package;
mod xsd;

use package::{FmuContent, Layout};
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

/// Builds the cdylib in release mode and returns its path.
fn build_library(project: &Path) -> Result<PathBuf, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .args(["build", "--release", "--lib", "-p", "quadfmu"])
        .current_dir(project)
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err("building the library failed".into());
    }
    let lib = target_dir(project).join("release/libquadfmu.so");
    if lib.is_file() {
        Ok(lib)
    } else {
        Err(format!("the build did not produce {}", lib.display()))
    }
}

struct Args {
    out: PathBuf,
}

fn parse_args(project: &Path) -> Result<Args, String> {
    let mut out = target_dir(project).join("fmu");
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = PathBuf::from(it.next().ok_or("--out needs a directory")?),
            "-h" | "--help" => {
                println!("usage: fmu_build [--out DIR]\nBuilds the library and writes QuadPlant.fmu, QuadController.fmu and RintBattery.fmu to DIR (default target/fmu).");
                std::process::exit(0);
            }
            other => return Err(format!("unknown argument '{other}' (try --help)")),
        }
    }
    Ok(Args { out })
}

fn run() -> Result<(), String> {
    let project = project_dir();
    let args = parse_args(&project)?;
    let schema = xsd::find_schema(&project)?;
    let library = build_library(&project)?;
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let layout = Layout {
        project: project.clone(),
        library,
        out_dir: args.out.clone(),
    };
    let fmus = [
        FmuContent {
            model_identifier: "QuadPlant",
            resources: vec![],
        },
        FmuContent {
            model_identifier: "QuadController",
            resources: vec![],
        },
        FmuContent {
            model_identifier: "RintBattery",
            resources: vec![],
        },
    ];
    for f in &fmus {
        let path = package::package(&layout, f, &schema)?;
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

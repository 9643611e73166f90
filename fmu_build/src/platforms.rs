//! The platforms every FMU ships a binary for, how each is built, and how the shipped copy
//! loses its debug info (kept next to the FMUs, in `<out>/debug/`, for profiling).
//!
//! - `linux64`: `cargo zigbuild --target x86_64-unknown-linux-gnu.2.17`: zig links against
//!   glibc 2.17's symbol versions, so the library loads on glibc 2.17 and later (RHEL 7,
//!   Ubuntu 14.04 on), whatever glibc the build machine has. `ziglang` and `cargo-zigbuild`
//!   come from the venv (`scripts/bootstrap.sh`); cargo-zigbuild runs zig as
//!   `python3 -m ziglang` when `zig` is not on `PATH`, so the venv's `bin` goes first on it.
//! - `win64`: `cargo build --target x86_64-pc-windows-gnu`, linked by Debian's mingw-w64.
//!   Rust links libgcc's unwinder statically for this target: the DLL imports system DLLs
//!   only (KERNEL32, ntdll, msvcrt, bcryptprimitives, ...).
//!
//! - `darwin64` (on a Mac only, where it is the one platform built): `cargo build` for the
//!   host's `aarch64-apple-darwin` or `x86_64-apple-darwin`; the debug info goes to a
//!   `dsymutil` bundle and the shipped copy is `strip -S -x`. Its FMUs are merged with the
//!   Linux ones by `fmu_build merge` (docs/platforms.md).
//!
//! The builds use the workspace's release profile (the one the benchmarks profile, with
//! `debug = 1`), each in its own target directory under `target/platforms/` so that they
//! run at the same time (cargo locks a target directory for the whole build; the last,
//! single-threaded LTO step of each takes most of its time).

use fmi_description::WorkspaceFmu;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};

/// The tools that split the debug info off a library.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Strip {
    /// `objcopy --only-keep-debug`, then `--strip-all --add-gnu-debuglink` (ELF, PE), with
    /// the `objcopy` that understands the object format.
    Objcopy(&'static str),
    /// `dsymutil` (a `.dSYM` bundle), then `strip -S -x` (Mach-O).
    Apple,
}

/// One platform of the FMI 2.0 `binaries/` folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Platform {
    /// The folder name under `binaries/`.
    pub name: &'static str,
    /// The shared library's extension on that platform.
    pub extension: &'static str,
    /// The Rust target triple (with cargo-zigbuild's glibc suffix where it applies).
    triple: &'static str,
    /// The triple's directory under the target directory (without the glibc suffix).
    triple_dir: &'static str,
    /// The prefix of the file name cargo gives a cdylib (`lib<crate>.so`, `<crate>.dll`).
    library_prefix: &'static str,
    /// How the shipped copy loses its debug info.
    strip: Strip,
    /// Built with `cargo zigbuild` rather than `cargo build`.
    zig: bool,
}

pub const LINUX64: Platform = Platform {
    name: "linux64",
    extension: "so",
    triple: "x86_64-unknown-linux-gnu.2.17",
    triple_dir: "x86_64-unknown-linux-gnu",
    library_prefix: "lib",
    strip: Strip::Objcopy("objcopy"),
    zig: true,
};

pub const WIN64: Platform = Platform {
    name: "win64",
    extension: "dll",
    triple: "x86_64-pc-windows-gnu",
    triple_dir: "x86_64-pc-windows-gnu",
    library_prefix: "",
    strip: Strip::Objcopy("x86_64-w64-mingw32-objcopy"),
    zig: false,
};

pub const DARWIN64: Platform = Platform {
    name: "darwin64",
    extension: "dylib",
    triple: if cfg!(target_arch = "aarch64") {
        "aarch64-apple-darwin"
    } else {
        "x86_64-apple-darwin"
    },
    triple_dir: if cfg!(target_arch = "aarch64") {
        "aarch64-apple-darwin"
    } else {
        "x86_64-apple-darwin"
    },
    library_prefix: "lib",
    strip: Strip::Apple,
    zig: false,
};

/// The platforms this machine builds, in the order they are packaged: linux64 and win64,
/// or darwin64 on a Mac.
pub fn for_host() -> Vec<Platform> {
    if cfg!(target_os = "macos") {
        vec![DARWIN64]
    } else {
        vec![LINUX64, WIN64]
    }
}

/// The libraries of the FMUs built for one platform.
pub struct Built {
    pub platform: Platform,
    /// The directory cargo wrote them to.
    dir: PathBuf,
}

impl Built {
    /// The library of `fmu` as built (with its debug info).
    pub fn library(&self, fmu: &WorkspaceFmu) -> PathBuf {
        self.dir
            .join(fmu.built_library(self.platform.library_prefix, self.platform.extension))
    }
}

fn target_dir_of(target: &Path, p: &Platform) -> PathBuf {
    target.join("platforms").join(p.name)
}

/// The arguments `cargo build` needs to build every FMU crate's library in release mode.
pub fn cargo_build_args(fmus: &[WorkspaceFmu]) -> Vec<String> {
    let mut args = vec!["--release".to_owned(), "--lib".to_owned()];
    for f in fmus {
        args.push("-p".to_owned());
        args.push(f.crate_name.clone());
    }
    args
}

fn spawn(
    project: &Path,
    target: &Path,
    p: &Platform,
    fmus: &[WorkspaceFmu],
) -> Result<Child, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(&cargo);
    cmd.arg(if p.zig { "zigbuild" } else { "build" })
        .args(cargo_build_args(fmus))
        .args(["--target", p.triple])
        .env("CARGO_TARGET_DIR", target_dir_of(target, p))
        .current_dir(project);
    if p.zig {
        let venv_bin = project.join(".venv/bin");
        let path = std::env::var_os("PATH").unwrap_or_default();
        let mut dirs = vec![venv_bin];
        dirs.extend(std::env::split_paths(&path));
        let joined = std::env::join_paths(dirs).map_err(|e| format!("PATH: {e}"))?;
        cmd.env("PATH", joined);
    }
    cmd.spawn().map_err(|e| format!("cannot run {cargo}: {e}"))
}

fn hint(p: &Platform) -> &'static str {
    match (p.zig, p.strip) {
        (true, _) => {
            "needs cargo-zigbuild and ziglang in .venv (scripts/bootstrap.sh installs them)"
        }
        (false, Strip::Apple) => "needs the Xcode command line tools (dsymutil, strip)",
        (false, _) => {
            "needs `rustup target add x86_64-pc-windows-gnu` and mingw-w64 \
             (scripts/bootstrap.sh installs both)"
        }
    }
}

/// Builds the libraries of `fmus` for every platform of `platforms`, all platforms at once;
/// returns where they are, in the order of `platforms`.
pub fn build_all(
    project: &Path,
    target: &Path,
    platforms: &[Platform],
    fmus: &[WorkspaceFmu],
) -> Result<Vec<Built>, String> {
    let mut children = Vec::new();
    for p in platforms {
        children.push((p, spawn(project, target, p, fmus)));
    }
    let mut built = Vec::new();
    let mut errors = Vec::new();
    for (p, child) in children {
        let status = child.and_then(|mut c| c.wait().map_err(|e| e.to_string()));
        match status {
            Ok(s) if s.success() => {
                let b = Built {
                    platform: *p,
                    dir: target_dir_of(target, p).join(p.triple_dir).join("release"),
                };
                let missing: Vec<String> = fmus
                    .iter()
                    .map(|f| b.library(f))
                    .filter(|l| !l.is_file())
                    .map(|l| l.display().to_string())
                    .collect();
                if missing.is_empty() {
                    built.push(b);
                } else {
                    errors.push(format!(
                        "{}: the build did not produce {}",
                        p.name,
                        missing.join(", ")
                    ));
                }
            }
            Ok(s) => errors.push(format!(
                "{}: building the library failed ({s}); {}",
                p.name,
                hint(p)
            )),
            Err(e) => errors.push(format!("{}: {e}; {}", p.name, hint(p))),
        }
    }
    if errors.is_empty() {
        Ok(built)
    } else {
        Err(errors.join("\n"))
    }
}

fn run_tool(p: &Platform, tool: &str, args: &[&std::ffi::OsStr]) -> Result<(), String> {
    // objcopy writes the time into a PE header unless SOURCE_DATE_EPOCH says otherwise:
    // the same build packaged twice gives the same bytes.
    let epoch = std::env::var("SOURCE_DATE_EPOCH").unwrap_or_else(|_| "0".into());
    let out = Command::new(tool)
        .args(args)
        .env("SOURCE_DATE_EPOCH", epoch)
        .output()
        .map_err(|e| format!("cannot run {tool}: {e}; {}", hint(p)))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "{tool} {args:?} failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

/// The library of `fmu` as shipped: without debug info or symbol table, with a
/// `.gnu_debuglink` to `debug_dir/<id>.<ext>.debug`, which holds both (written here; on a
/// Mac a `dsymutil` bundle of that name).
pub fn shipped_bytes(
    built: &Built,
    fmu: &WorkspaceFmu,
    debug_dir: &Path,
) -> Result<Vec<u8>, String> {
    let p = &built.platform;
    let id = &fmu.model_identifier;
    let library = built.library(fmu);
    std::fs::create_dir_all(debug_dir).map_err(|e| format!("{}: {e}", debug_dir.display()))?;
    let debug = debug_dir.join(format!("{id}.{}.debug", p.extension));
    let stripped = debug_dir.join(format!("{id}.{}.stripped", p.extension));
    let (built, debug, stripped) = (library.as_os_str(), debug.as_os_str(), stripped.as_os_str());
    match p.strip {
        Strip::Objcopy(objcopy) => {
            run_tool(p, objcopy, &["--only-keep-debug".as_ref(), built, debug])?;
            let mut link = std::ffi::OsString::from("--add-gnu-debuglink=");
            link.push(debug);
            run_tool(
                p,
                objcopy,
                &["--strip-all".as_ref(), &link, built, stripped],
            )?;
        }
        Strip::Apple => {
            run_tool(p, "dsymutil", &[built, "-o".as_ref(), debug])?;
            run_tool(
                p,
                "strip",
                &["-S".as_ref(), "-x".as_ref(), "-o".as_ref(), stripped, built],
            )?;
        }
    }
    let bytes = std::fs::read(stripped).map_err(|e| format!("{}: {e}", stripped.display()))?;
    std::fs::remove_file(stripped).ok();
    Ok(bytes)
}

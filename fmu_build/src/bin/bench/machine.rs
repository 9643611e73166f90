//! The machine the bench ran on, for the report: CPU, cores, OS, toolchain, load, commit.

use crate::resources::project_dir;
use std::process::Command;

/// The rows of the machine table: name, value.
pub fn machine() -> Vec<(String, String)> {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let cpu = cpuinfo
        .lines()
        .find_map(|l| l.strip_prefix("model name"))
        .map(|s| s.trim_start_matches([' ', '\t', ':']).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    let mhz = cpuinfo
        .lines()
        .find_map(|l| l.strip_prefix("cpu MHz"))
        .map(|s| s.trim_start_matches([' ', '\t', ':']).trim().to_string());
    let cores = std::thread::available_parallelism()
        .map(|n| n.get().to_string())
        .unwrap_or_else(|_| "?".into());
    let os = std::fs::read_to_string("/etc/os-release")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("PRETTY_NAME="))
                .map(|v| v.trim_matches('"').to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    let kernel = std::fs::read_to_string("/proc/sys/kernel/osrelease")
        .map(|s| s.trim().to_string())
        .unwrap_or_default();
    let rustc = Command::new(std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into()))
        .arg("--version")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|_| "unknown".into());
    let valgrind = Command::new("valgrind")
        .arg("--version")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|_| "not installed".into());
    let mut m = vec![
        (
            "CPU".into(),
            match mhz {
                Some(f) => format!("{cpu} ({f} MHz)"),
                None => cpu,
            },
        ),
        ("Cores available".into(), cores),
        ("OS".into(), format!("{os}, Linux {kernel}")),
        ("rustc".into(), rustc),
        ("valgrind".into(), valgrind),
        (
            "Load average (1, 5, 15 min) at the start".into(),
            std::fs::read_to_string("/proc/loadavg")
                .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(", "))
                .unwrap_or_default(),
        ),
    ];
    if let Ok(o) = Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .current_dir(project_dir())
        .output()
    {
        let rev = String::from_utf8_lossy(&o.stdout).trim().to_string();
        if !rev.is_empty() {
            m.push(("Commit".into(), rev));
        }
    }
    m
}

//! Instructions per step: a replay under `valgrind --tool=callgrind`, collecting only inside
//! fmi2DoStep, and the top functions from `callgrind_annotate`.

use crate::fmi::{Inst, Which};
use crate::recording::{replay, Recording};
use crate::resources::Resources;
use std::path::Path;
use std::process::Command;

/// One FMU's instruction counts inside fmi2DoStep.
pub struct Instructions {
    /// Instructions per step (the profile's total over the steps replayed).
    pub per_step: f64,
    /// Functions under fmi2DoStep by inclusive cost, per step.
    pub top: Vec<(f64, String)>,
    /// Functions by their own (exclusive) cost, per step.
    pub own: Vec<(f64, String)>,
}

/// The functions of a callgrind profile with their cost per step: inclusive (the callees
/// of fmi2DoStep, its callers skipped) or exclusive.
fn annotate(out: &Path, inclusive: bool, steps: usize) -> Vec<(f64, String)> {
    let Ok(o) = Command::new("callgrind_annotate")
        .arg(format!(
            "--inclusive={}",
            if inclusive { "yes" } else { "no" }
        ))
        .arg("--threshold=100")
        .arg("--auto=no")
        .arg(out)
        .output()
    else {
        return vec![];
    };
    let text = String::from_utf8_lossy(&o.stdout);
    let mut list: Vec<(f64, String)> = vec![];
    let mut below = !inclusive;
    for l in text.lines() {
        // "9,368,271 (100.0%)  file:function [object]"
        let l = l.trim();
        let Some((num, rest)) = l.split_once(' ') else {
            continue;
        };
        let Ok(ir) = num.replace(',', "").parse::<f64>() else {
            continue;
        };
        let Some((_, func)) = rest.split_once(')') else {
            continue;
        };
        let func = func.trim();
        if func.starts_with("PROGRAM TOTALS") {
            continue;
        }
        let func = func.split(" [").next().unwrap_or(func);
        // "file:function": the file part has no ':', the function part has "::".
        let b = func.as_bytes();
        let sep = (0..b.len())
            .find(|&i| b[i] == b':' && b.get(i + 1) != Some(&b':') && (i == 0 || b[i - 1] != b':'));
        let func = sep.map_or(func, |i| &func[i + 1..]).trim().to_string();
        if !below {
            below = func == "fmi2DoStep";
            continue;
        }
        let caller = func == "main"
            || func == "(below main)"
            || func == "fmi2DoStep"
            || func.starts_with("bench::")
            || func.starts_with("std::")
            || func.starts_with("__libc");
        if func.is_empty() || func.starts_with("0x") || func.contains("???") || caller {
            continue;
        }
        if let Some(e) = list.iter_mut().find(|(_, f)| *f == func) {
            // The same function from several source files (inlined code): one entry.
            if !inclusive {
                e.0 += ir / steps as f64;
            }
            continue;
        }
        list.push((ir / steps as f64, func));
    }
    list.sort_by(|a, b| b.0.total_cmp(&a.0));
    list.truncate(12);
    list
}

/// The child under callgrind (`bench --callgrind-child FMU RESOURCES INPUTS`): replays a
/// recording once.
pub fn callgrind_child(which: Which, res_dir: &Path, rec_file: &Path) -> Result<(), String> {
    let rec = Recording::read(rec_file)?;
    let inst = Inst::new(which, res_dir, "callgrind")?;
    replay(&inst, &rec, true)
}

/// Writes `rec` under `work`, replays it in a child of this binary under callgrind, and
/// reads the counts: the total and the top functions (empty if callgrind_annotate is
/// missing).
pub fn callgrind(
    which: Which,
    res: &Resources,
    rec: &Recording,
    work: &Path,
) -> Result<Instructions, String> {
    let rec_file = work.join(format!("{}.inputs", which.name()));
    rec.write(&rec_file)?;
    let out = work.join(format!("callgrind.{}.out", which.name()));
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let status = Command::new("valgrind")
        .arg("--tool=callgrind")
        .arg("--collect-atstart=no")
        .arg("--toggle-collect=fmi2DoStep")
        .arg(format!("--callgrind-out-file={}", out.display()))
        .arg(&exe)
        .arg("--callgrind-child")
        .arg(which.name())
        .arg(res.dir(which))
        .arg(&rec_file)
        .stderr(std::process::Stdio::null())
        .status()
        .map_err(|e| format!("cannot run valgrind (apt-get install valgrind): {e}"))?;
    if !status.success() {
        return Err(format!("valgrind --tool=callgrind failed: {status}"));
    }
    let text = std::fs::read_to_string(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let total: f64 = text
        .lines()
        .find_map(|l| {
            l.strip_prefix("summary:")
                .or_else(|| l.strip_prefix("totals:"))
        })
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| format!("{}: no summary line", out.display()))?;
    let per_step = total / rec.steps as f64;
    let top = annotate(&out, true, rec.steps);
    let own = annotate(&out, false, rec.steps);
    Ok(Instructions { per_step, top, own })
}

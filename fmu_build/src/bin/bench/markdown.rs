//! The bench's report: one summary line per FMU for the terminal, and the Markdown of the
//! `bench:rust` section of BENCHMARKS.md.

use crate::callgrind::Instructions;
use crate::fmi::{Which, H};
use crate::memory::Memory;
use crate::timing::Timing;
use crate::Plan;
use std::path::Path;

/// What the bench measured for one FMU.
pub struct FmuResult {
    pub which: Which,
    pub timing: Timing,
    /// The callgrind counts, or why there are none (valgrind missing, a failed run).
    pub instructions: Result<Instructions, String>,
    pub memory: Memory,
}

/// The table cell for the instructions per step.
fn instructions_cell(ins: &Result<Instructions, String>) -> String {
    match ins {
        Ok(i) => format!("{:.0}", i.per_step),
        Err(e) => format!("n/a ({e})"),
    }
}

/// One line per FMU, printed on the terminal.
pub fn summary(results: &[FmuResult]) -> String {
    let mut out = String::new();
    for r in results {
        let (w, t, m) = (r.which, &r.timing, &r.memory);
        out.push_str(&format!(
            "{:<15} doStep {:>7.0} ns/step (spread {:.0}-{:.0}, {} x {} steps), set inputs {:>4.0} ns, {} instructions/step, {:.0} heap bytes/instance ({:.1} KiB RSS), state {} bytes\n",
            w.name(), t.do_step_ns, t.spread_ns.0, t.spread_ns.1, t.repeats, t.steps, t.set_ns, instructions_cell(&r.instructions), m.heap_bytes, m.per_instance_kib, m.state_bytes
        ));
    }
    out
}

/// The `bench:rust` section: the machine, the method, the results table, the memory
/// note and each FMU's callgrind profile.
pub fn section(machine: &[(String, String)], plan: &Plan, results: &[FmuResult]) -> String {
    let Plan {
        steps,
        repeats,
        cg_steps,
        mem_n,
    } = *plan;
    let mut md = String::new();
    md.push_str(
        "## In-process, through the C ABI (`cargo run --release -p fmu_build --bin bench`)\n\n",
    );
    md.push_str("| | |\n|---|---|\n");
    for (k, v) in machine {
        md.push_str(&format!("| {k} | {v} |\n"));
    }
    md.push_str(&format!(
        "\nEach FMU replays the inputs it received in {:.0} s of the default closed-loop \
         mission (take-off, approach, circle tracking; h = {} ms), from its state after \
         initialization. **doStep** is (SetReal/SetBoolean of the inputs + fmi2DoStep) minus \
         (the same loop without fmi2DoStep), the median of {repeats} repeats, with the \
         spread (min-max) of the repeats; **instructions** are counted by callgrind inside \
         fmi2DoStep over {cg_steps} steps of the same replay.\n\n",
        steps as f64 * H,
        H * 1e3
    ));
    md.push_str(
        "| FMU | doStep (ns/step) | spread | set inputs (ns/step) | instructions/step | \
         target < 1000 ns | heap per instance (bytes) | RSS per instance (KiB) | \
         serialized state (bytes) |\n\
         |---|---:|---:|---:|---:|---|---:|---:|---:|\n",
    );
    for r in results {
        md.push_str(&result_row(r));
    }
    md.push_str(&format!(
        "\nMemory per instance: {mem_n} instances, each instantiated and initialized; the heap \
         bytes they hold (counted by this binary's allocator, which the library shares) and \
         the RSS growth, divided by {mem_n}. Serialized state: fmi2SerializedFMUstateSize \
         after initialization.\n"
    ));
    for r in results {
        if let Ok(ins) = &r.instructions {
            md.push_str(&profile(r.which, ins));
        }
    }
    md.push('\n');
    md
}

/// One FMU's row of the results table.
fn result_row(r: &FmuResult) -> String {
    let (t, m) = (&r.timing, &r.memory);
    let verdict = if t.do_step_ns < 1000.0 {
        "met"
    } else {
        "missed"
    };
    format!(
        "| {} | {:.0} | {:.0}-{:.0} | {:.0} | {} | {verdict} | {:.0} | {:.1} | {} |\n",
        r.which.name(),
        t.do_step_ns,
        t.spread_ns.0,
        t.spread_ns.1,
        t.set_ns,
        instructions_cell(&r.instructions),
        m.heap_bytes,
        m.per_instance_kib,
        m.state_bytes
    )
}

/// One FMU's top functions, inclusive and own cost side by side (empty without any).
fn profile(which: Which, ins: &Instructions) -> String {
    let (top, own) = (&ins.top, &ins.own);
    if top.is_empty() {
        return String::new();
    }
    let mut s = format!(
        "\n**{}**: instructions per step under fmi2DoStep, inclusive \
         (`callgrind_annotate --inclusive=yes`) and own (exclusive)\n\n\
         | inclusive | function | | own | function |\n|---:|---|---|---:|---|\n",
        which.name()
    );
    for k in 0..top.len().max(own.len()).min(10) {
        let cell = |v: &[(f64, String)]| {
            v.get(k).map_or((String::new(), String::new()), |(ir, f)| {
                (format!("{ir:.0}"), format!("`{}`", f.replace('|', "\\|")))
            })
        };
        let ((a, b), (c, d)) = (cell(top), cell(own));
        s.push_str(&format!("| {a} | {b} | | {c} | {d} |\n"));
    }
    s
}

/// Replaces the text between `<!-- {tag} begin -->` and `<!-- {tag} end -->` in
/// BENCHMARKS.md (appending the block if it is not there).
pub fn write_section(path: &Path, tag: &str, body: &str) -> Result<(), String> {
    let begin = format!("<!-- {tag} begin -->");
    let end = format!("<!-- {tag} end -->");
    let old = std::fs::read_to_string(path).unwrap_or_else(|_| "# Benchmarks\n".into());
    let block = format!("{begin}\n{body}{end}");
    let new = match (old.find(&begin), old.find(&end)) {
        (Some(a), Some(b)) if b > a => {
            format!("{}{block}{}", &old[..a], &old[b + end.len()..])
        }
        _ => format!("{}\n{block}\n", old.trim_end()),
    };
    std::fs::write(path, new).map_err(|e| format!("{}: {e}", path.display()))
}

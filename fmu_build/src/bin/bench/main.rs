//! `bench`: what the FMUs cost, measured through their C ABI.
//!
//! ```text
//! cargo run --release -p fmu_build --bin bench                # measure, print, update BENCHMARKS.md
//! cargo run --release -p fmu_build --bin bench -- --no-write  # measure and print only
//! cargo run --release -p fmu_build --bin bench -- --quick     # fewer repeats (a smoke run)
//! ```
//!
//! The FMUs must have been packaged (`cargo run --release -p fmu_build`): the bench reads
//! `target/fmu/*.fmu` for the resources (the controller's calibration) and calls the very
//! `extern "C"` functions the packaged library exports, linked into this binary.
//!
//! 1. **Recording** (`recording.rs`). The closed loop (QuadController and QuadPlant coupled
//!    by equal names, Gauss-Seidel, h = 2 ms, default parameters: take-off, approach and
//!    circle tracking) runs through the C ABI; every input each FMU received is recorded,
//!    and RintBattery gets the plant's `power` output.
//! 2. **Timing** (`timing.rs`). Each FMU replays its recorded inputs from the FMU state
//!    saved after initialization: `fmi2SetReal`/`fmi2SetBoolean` of the inputs and
//!    `fmi2DoStep`, then the same loop without `fmi2DoStep`. The difference is the doStep
//!    cost; the figure is the median over repeats.
//! 3. **Instructions** (`callgrind.rs`). The same replay under `valgrind --tool=callgrind`,
//!    collecting only inside `fmi2DoStep`: instructions per step, repeatable on a noisy
//!    machine. The top functions by inclusive cost come from `callgrind_annotate`.
//! 4. **Memory** (`memory.rs`). The heap bytes (counted by this binary's allocator,
//!    `count_alloc.rs`) and the RSS growth of a few hundred initialized instances, and the
//!    serialized FMU state size.
//!
//! Results are printed and written to the `bench:rust` section of `BENCHMARKS.md`
//! (`markdown.rs`; `python -m quadsim.bench` writes the masters' section). `fmi.rs` calls
//! the C ABI, `resources.rs` extracts the packaged FMUs, `machine.rs` describes the machine.

mod callgrind;
mod count_alloc;
mod fmi;
mod machine;
mod markdown;
mod memory;
mod recording;
mod resources;
mod timing;

use fmi::Which;
use markdown::FmuResult;
use resources::{project_dir, target_dir, Resources};
use std::path::Path;
use std::process::ExitCode;

/// How much each part of the bench measures.
#[derive(Clone, Copy)]
pub struct Plan {
    /// Closed-loop steps recorded and replayed for the timing.
    pub steps: usize,
    /// Timed replays per FMU (the median is reported).
    pub repeats: usize,
    /// Steps replayed under callgrind.
    pub cg_steps: usize,
    /// Instances created for the memory figures.
    pub mem_n: usize,
}

struct Options {
    write: bool,
    quick: bool,
}

fn run(opts: &Options) -> Result<(), String> {
    let work = target_dir().join("bench");
    std::fs::create_dir_all(&work).map_err(|e| format!("{}: {e}", work.display()))?;
    let res = Resources::extract(&work)?;
    let plan = if opts.quick {
        Plan {
            steps: 5_000,
            repeats: 5,
            cg_steps: 1_000,
            mem_n: 50,
        }
    } else {
        Plan {
            steps: 30_000,
            repeats: 21,
            cg_steps: 5_000,
            mem_n: 300,
        }
    };
    eprintln!("recording {} closed-loop steps ...", plan.steps);
    let recs = recording::record(&res, plan.steps)?;
    let machine = machine::machine();
    let mut results = vec![];
    for (w, rec) in Which::ALL.into_iter().zip(&recs) {
        eprintln!("timing {} ...", w.name());
        let timing = timing::time_fmu(w, &res, rec, plan.repeats)?;
        eprintln!("callgrind {} ...", w.name());
        let instructions = callgrind::callgrind(w, &res, &rec.prefix(plan.cg_steps), &work);
        let memory = memory::memory(w, &res, plan.mem_n)?;
        results.push(FmuResult {
            which: w,
            timing,
            instructions,
            memory,
        });
    }
    let md = markdown::section(&machine, &plan, &results);
    print!("{}", markdown::summary(&results));
    if opts.write {
        let path = project_dir().join("BENCHMARKS.md");
        markdown::write_section(&path, "bench:rust", &md)?;
        eprintln!("updated {}", path.display());
    } else {
        print!("\n{md}");
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--callgrind-child") {
        let r = match args.as_slice() {
            [_, w, res, rec] => match Which::parse(w) {
                Some(w) => callgrind::callgrind_child(w, Path::new(res), Path::new(rec)),
                None => Err(format!("unknown FMU {w}")),
            },
            _ => Err("usage: bench --callgrind-child FMU RESOURCES INPUTS".into()),
        };
        return match r {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("bench: {e}");
                ExitCode::FAILURE
            }
        };
    }
    let mut opts = Options {
        write: true,
        quick: false,
    };
    for a in &args {
        match a.as_str() {
            "--no-write" => opts.write = false,
            "--quick" => opts.quick = true,
            "-h" | "--help" => {
                println!("usage: bench [--no-write] [--quick]");
                return ExitCode::SUCCESS;
            }
            other => {
                eprintln!("bench: unknown argument '{other}' (try --help)");
                return ExitCode::FAILURE;
            }
        }
    }
    match run(&opts) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bench: error: {e}");
            ExitCode::FAILURE
        }
    }
}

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
//! 1. **Recording.** The closed loop (QuadController and QuadPlant coupled by equal names,
//!    Gauss-Seidel, h = 2 ms, default parameters: take-off, approach and circle tracking)
//!    runs through the C ABI; every input each FMU received is recorded, and RintBattery
//!    gets the plant's `power` output.
//! 2. **Timing.** Each FMU replays its recorded inputs from the FMU state saved after
//!    initialization: `fmi2SetReal`/`fmi2SetBoolean` of the inputs and `fmi2DoStep`, then
//!    the same loop without `fmi2DoStep`. The difference is the doStep cost; the figure is
//!    the median over repeats.
//! 3. **Instructions.** The same replay under `valgrind --tool=callgrind`, collecting only
//!    inside `fmi2DoStep`: instructions per step, repeatable on a noisy machine. The top
//!    functions by inclusive cost come from `callgrind_annotate`.
//! 4. **Memory.** The heap bytes (counted by this binary's allocator) and the RSS growth
//!    of a few hundred initialized instances, and the serialized FMU state size.
//!
//! Results are printed and written to the `bench:rust` section of `BENCHMARKS.md`
//! (`python -m quadsim.bench` writes the masters' section).

use quadfmu::fmi2::types::{
    CallbackFunctions, CallbackLogger, Fmi2Boolean, Fmi2Component, Fmi2ComponentEnvironment,
    Fmi2FmuState, Fmi2StatusRaw, Fmi2String, FMI2_CO_SIMULATION, FMI2_FALSE, FMI2_TRUE,
};
use quadfmu::fmi2::{
    fmi2DoStep, fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2FreeFMUstate,
    fmi2FreeInstance, fmi2GetBoolean, fmi2GetFMUstate, fmi2GetReal, fmi2SerializedFMUstateSize,
    fmi2SetBoolean, fmi2SetFMUstate, fmi2SetReal, fmi2SetupExperiment,
};
use quadfmu::model::{Causality, Model, VarType, VariableAccess, VariableInfo};
use std::alloc::{GlobalAlloc, Layout, System};
use std::ffi::{c_char, c_int, CStr, CString};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// The system allocator, counting the bytes live: the library is linked into this binary,
/// so every allocation an instance makes is counted (memory per instance, exactly).
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator and only adds bookkeeping.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        LIVE.fetch_add(l.size(), Ordering::Relaxed);
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        LIVE.fetch_add(new, Ordering::Relaxed);
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.realloc(p, l, new) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

const H: f64 = 0.002;
const STATUS: [&str; 6] = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"];

// ---------------------------------------------------------------------------------------
// The FMUs and one instance through the C ABI
// ---------------------------------------------------------------------------------------

/// The signature of `fmi2Instantiate`.
type Instantiate = unsafe fn(
    Fmi2String,
    std::ffi::c_int,
    Fmi2String,
    Fmi2String,
    *const CallbackFunctions,
    Fmi2Boolean,
    Fmi2Boolean,
) -> Fmi2Component;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Which {
    Plant,
    Controller,
    Battery,
}

impl Which {
    const ALL: [Which; 3] = [Which::Plant, Which::Controller, Which::Battery];

    fn name(self) -> &'static str {
        match self {
            Which::Plant => "QuadPlant",
            Which::Controller => "QuadController",
            Which::Battery => "RintBattery",
        }
    }

    fn parse(s: &str) -> Option<Which> {
        Which::ALL.into_iter().find(|w| w.name() == s)
    }

    fn guid(self) -> &'static str {
        match self {
            Which::Plant => quadfmu::fmu::quad_plant::QuadPlant::GUID,
            Which::Controller => quadfmu::fmu::quad_controller::QuadController::GUID,
            Which::Battery => quadfmu::fmu::rint_battery::RintBattery::GUID,
        }
    }

    /// The model's `fmi2Instantiate` (what its FMU crate exports).
    fn instantiate(self) -> Instantiate {
        match self {
            Which::Plant => quadfmu::fmi2::instantiate::<quadfmu::fmu::quad_plant::QuadPlant>,
            Which::Controller => {
                quadfmu::fmi2::instantiate::<quadfmu::fmu::quad_controller::QuadController>
            }
            Which::Battery => quadfmu::fmi2::instantiate::<quadfmu::fmu::rint_battery::RintBattery>,
        }
    }

    fn variables(self) -> &'static [VariableInfo] {
        match self {
            Which::Plant => quadfmu::fmu::quad_plant::PlantVars::variables(),
            Which::Controller => quadfmu::fmu::quad_controller::ControllerVars::variables(),
            Which::Battery => quadfmu::fmu::rint_battery::BatteryVars::variables(),
        }
    }

    fn var(self, name: &str) -> &'static VariableInfo {
        self.variables()
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.name()))
    }
}

/// The logger every bench instance gets: prints what reaches it (errors, with logging off).
unsafe extern "C" fn print_log(
    _env: Fmi2ComponentEnvironment,
    instance: *const c_char,
    status: Fmi2StatusRaw,
    category: *const c_char,
    message: *const c_char,
) {
    let s = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: the library passes NUL-terminated strings valid for the call.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let st = STATUS.get(status as usize).copied().unwrap_or("?");
    eprintln!("[{}] {st} {}: {}", s(instance), s(category), s(message));
}

fn callbacks() -> Box<CallbackFunctions> {
    type Fixed = unsafe extern "C" fn(
        Fmi2ComponentEnvironment,
        *const c_char,
        Fmi2StatusRaw,
        *const c_char,
        *const c_char,
    );
    // SAFETY: on the x86-64 System V and AArch64 ABIs a call through the variadic
    // prototype passes the five fixed arguments exactly as a call to this non-variadic
    // function expects them (the library never passes variadic arguments: its messages
    // contain no conversions). This is what every master written without C varargs does.
    let logger: CallbackLogger = unsafe { std::mem::transmute::<Fixed, CallbackLogger>(print_log) };
    Box::new(CallbackFunctions {
        logger: Some(logger),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    })
}

/// One instance, created and initialized through the C API.
struct Inst {
    which: Which,
    c: Fmi2Component,
    _callbacks: Box<CallbackFunctions>,
}

fn check(which: Which, what: &str, s: Fmi2StatusRaw) -> Result<(), String> {
    if s == 0 {
        Ok(())
    } else {
        Err(format!(
            "{}: {what} returned fmi2{}",
            which.name(),
            STATUS.get(s as usize).copied().unwrap_or("?")
        ))
    }
}

impl Inst {
    fn new(which: Which, resources: &Path, name: &str) -> Result<Inst, String> {
        let cb = callbacks();
        let cname = CString::new(name).expect("no NUL");
        let guid = CString::new(which.guid()).expect("no NUL");
        let uri = CString::new(format!("file://{}", resources.display())).expect("no NUL");
        // SAFETY: valid NUL-terminated strings and callbacks that outlive the instance.
        let c = unsafe {
            (which.instantiate())(
                cname.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                uri.as_ptr(),
                &*cb,
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        if c.is_null() {
            return Err(format!("{}: fmi2Instantiate returned NULL", which.name()));
        }
        let i = Inst {
            which,
            c,
            _callbacks: cb,
        };
        // SAFETY: a live instance.
        unsafe {
            check(
                which,
                "fmi2SetupExperiment",
                fmi2SetupExperiment(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
            )?;
            check(
                which,
                "fmi2EnterInitializationMode",
                fmi2EnterInitializationMode(c),
            )?;
            check(
                which,
                "fmi2ExitInitializationMode",
                fmi2ExitInitializationMode(c),
            )?;
        }
        Ok(i)
    }

    fn set_reals(&self, vr: &[u32], x: &[f64]) -> Fmi2StatusRaw {
        // SAFETY: arrays of vr.len() elements.
        unsafe { fmi2SetReal(self.c, vr.as_ptr(), vr.len(), x.as_ptr()) }
    }

    fn set_bools(&self, vr: &[u32], x: &[c_int]) -> Fmi2StatusRaw {
        // SAFETY: arrays of vr.len() elements.
        unsafe { fmi2SetBoolean(self.c, vr.as_ptr(), vr.len(), x.as_ptr()) }
    }

    fn get_reals(&self, vr: &[u32], x: &mut [f64]) -> Fmi2StatusRaw {
        // SAFETY: arrays of vr.len() elements.
        unsafe { fmi2GetReal(self.c, vr.as_ptr(), vr.len(), x.as_mut_ptr()) }
    }

    fn get_bools(&self, vr: &[u32], x: &mut [c_int]) -> Fmi2StatusRaw {
        // SAFETY: arrays of vr.len() elements.
        unsafe { fmi2GetBoolean(self.c, vr.as_ptr(), vr.len(), x.as_mut_ptr()) }
    }

    fn step(&self, t: f64) -> Fmi2StatusRaw {
        // SAFETY: a live instance.
        unsafe { fmi2DoStep(self.c, t, H, FMI2_TRUE) }
    }

    fn get_state(&self) -> Result<Fmi2FmuState, String> {
        let mut s: Fmi2FmuState = std::ptr::null_mut();
        // SAFETY: a live instance and a valid slot.
        check(self.which, "fmi2GetFMUstate", unsafe {
            fmi2GetFMUstate(self.c, &mut s)
        })?;
        Ok(s)
    }

    fn set_state(&self, s: Fmi2FmuState) -> Result<(), String> {
        // SAFETY: a state of this library.
        check(self.which, "fmi2SetFMUstate", unsafe {
            fmi2SetFMUstate(self.c, s)
        })
    }

    fn free_state(&self, mut s: Fmi2FmuState) {
        // SAFETY: a state of this library, freed once.
        unsafe { fmi2FreeFMUstate(self.c, &mut s) };
    }

    fn serialized_size(&self) -> Result<usize, String> {
        let s = self.get_state()?;
        let mut n = 0usize;
        // SAFETY: a state of this library and a valid out pointer.
        let r = unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut n) };
        self.free_state(s);
        check(self.which, "fmi2SerializedFMUstateSize", r)?;
        Ok(n)
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: a live instance, freed once.
        unsafe { fmi2FreeInstance(self.c) };
    }
}

// ---------------------------------------------------------------------------------------
// Recording the closed loop, replaying one FMU
// ---------------------------------------------------------------------------------------

/// The inputs one FMU received at every step.
#[derive(Default)]
struct Recording {
    real_vr: Vec<u32>,
    bool_vr: Vec<u32>,
    /// `steps x real_vr.len()`, row major.
    reals: Vec<f64>,
    /// `steps x bool_vr.len()`.
    bools: Vec<c_int>,
    steps: usize,
}

impl Recording {
    fn new(real_vr: Vec<u32>, bool_vr: Vec<u32>) -> Self {
        Recording {
            real_vr,
            bool_vr,
            ..Default::default()
        }
    }

    fn row(&self, i: usize) -> (&[f64], &[c_int]) {
        let (nr, nb) = (self.real_vr.len(), self.bool_vr.len());
        (
            &self.reals[i * nr..(i + 1) * nr],
            &self.bools[i * nb..(i + 1) * nb],
        )
    }

    fn write(&self, path: &Path) -> Result<(), String> {
        let mut b = Vec::new();
        for n in [self.real_vr.len(), self.bool_vr.len(), self.steps] {
            b.extend_from_slice(&(n as u64).to_le_bytes());
        }
        for v in self.real_vr.iter().chain(&self.bool_vr) {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for x in &self.reals {
            b.extend_from_slice(&x.to_le_bytes());
        }
        for x in &self.bools {
            b.extend_from_slice(&x.to_le_bytes());
        }
        std::fs::write(path, b).map_err(|e| format!("{}: {e}", path.display()))
    }

    fn read(path: &Path) -> Result<Recording, String> {
        let b = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut pos = 0;
        let mut take = |n: usize| -> Result<&[u8], String> {
            let s = b
                .get(pos..pos + n)
                .ok_or_else(|| format!("{}: truncated", path.display()))?;
            pos += n;
            Ok(s)
        };
        let mut u64s = [0usize; 3];
        for u in &mut u64s {
            *u = u64::from_le_bytes(take(8)?.try_into().expect("8")) as usize;
        }
        let [nr, nb, steps] = u64s;
        let mut r = Recording {
            steps,
            ..Default::default()
        };
        for i in 0..nr + nb {
            let v = u32::from_le_bytes(take(4)?.try_into().expect("4"));
            if i < nr {
                r.real_vr.push(v)
            } else {
                r.bool_vr.push(v)
            }
        }
        for _ in 0..nr * steps {
            r.reals
                .push(f64::from_le_bytes(take(8)?.try_into().expect("8")));
        }
        for _ in 0..nb * steps {
            r.bools
                .push(c_int::from_le_bytes(take(4)?.try_into().expect("4")));
        }
        Ok(r)
    }
}

/// Values moved from one FMU's outputs to another's inputs of the same name.
struct Link {
    src_real: Vec<u32>,
    dst_real: Vec<u32>,
    src_bool: Vec<u32>,
    dst_bool: Vec<u32>,
}

fn link(src: Which, dst: Which) -> Link {
    let mut l = Link {
        src_real: vec![],
        dst_real: vec![],
        src_bool: vec![],
        dst_bool: vec![],
    };
    for o in src.variables() {
        if o.causality != Causality::Output {
            continue;
        }
        if let Some(i) = dst
            .variables()
            .iter()
            .find(|i| i.causality == Causality::Input && i.name == o.name && i.ty == o.ty)
        {
            match o.ty {
                VarType::Real => {
                    l.src_real.push(o.value_reference);
                    l.dst_real.push(i.value_reference);
                }
                VarType::Boolean => {
                    l.src_bool.push(o.value_reference);
                    l.dst_bool.push(i.value_reference);
                }
                _ => {}
            }
        }
    }
    l
}

/// Gets the linked outputs of `src`, sets them on `dst`, and appends them to `rec`.
fn transfer(l: &Link, src: &Inst, dst: &Inst, rec: &mut Recording) -> Result<(), String> {
    let mut r = vec![0.0; l.src_real.len()];
    let mut b = vec![0; l.src_bool.len()];
    check(src.which, "fmi2GetReal", src.get_reals(&l.src_real, &mut r))?;
    check(
        src.which,
        "fmi2GetBoolean",
        src.get_bools(&l.src_bool, &mut b),
    )?;
    check(dst.which, "fmi2SetReal", dst.set_reals(&l.dst_real, &r))?;
    check(dst.which, "fmi2SetBoolean", dst.set_bools(&l.dst_bool, &b))?;
    rec.reals.extend_from_slice(&r);
    rec.bools.extend_from_slice(&b);
    rec.steps += 1;
    Ok(())
}

/// Runs the closed loop for `steps` steps and returns what each FMU received.
fn record(res: &Resources, steps: usize) -> Result<[Recording; 3], String> {
    let plant = Inst::new(Which::Plant, &res.dir(Which::Plant), "plant")?;
    let ctrl = Inst::new(Which::Controller, &res.dir(Which::Controller), "controller")?;
    let p2c = link(Which::Plant, Which::Controller);
    let c2p = link(Which::Controller, Which::Plant);
    let power_out = Which::Plant.var("power").value_reference;
    let power_in = Which::Battery.var("power").value_reference;
    let mut rc = Recording::new(p2c.dst_real.clone(), p2c.dst_bool.clone());
    let mut rp = Recording::new(c2p.dst_real.clone(), c2p.dst_bool.clone());
    let mut rb = Recording::new(vec![power_in], vec![]);
    let mut t = 0.0;
    for _ in 0..steps {
        transfer(&p2c, &plant, &ctrl, &mut rc)?;
        check(Which::Controller, "fmi2DoStep", ctrl.step(t))?;
        transfer(&c2p, &ctrl, &plant, &mut rp)?;
        let mut p = [0.0];
        check(
            Which::Plant,
            "fmi2GetReal",
            plant.get_reals(&[power_out], &mut p),
        )?;
        rb.reals.push(p[0]);
        rb.steps += 1;
        check(Which::Plant, "fmi2DoStep", plant.step(t))?;
        t += H;
    }
    let mut alt = [0.0; 1];
    let z = Which::Plant.var("pos.z").value_reference;
    plant.get_reals(&[z], &mut alt);
    if alt[0] > -0.5 {
        return Err(format!(
            "the recorded closed loop did not fly (altitude {:.2} m at the end)",
            -alt[0]
        ));
    }
    Ok([rp, rc, rb])
}

/// Replays `rec` from the instance's current state; `with_step` false skips fmi2DoStep.
fn replay(inst: &Inst, rec: &Recording, with_step: bool) -> Result<(), String> {
    let mut t = 0.0;
    for i in 0..rec.steps {
        let (r, b) = rec.row(i);
        let s1 = inst.set_reals(&rec.real_vr, r);
        let s2 = if b.is_empty() {
            0
        } else {
            inst.set_bools(&rec.bool_vr, b)
        };
        let s3 = if with_step { inst.step(t) } else { 0 };
        if s1 | s2 | s3 != 0 {
            return Err(format!(
                "{}: replay step {i} failed (set {s1}/{s2}, doStep {s3})",
                inst.which.name()
            ));
        }
        t += H;
    }
    Ok(())
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

struct Timing {
    do_step_ns: f64,
    set_ns: f64,
    spread_ns: (f64, f64),
    repeats: usize,
    steps: usize,
}

fn time_fmu(
    which: Which,
    res: &Resources,
    rec: &Recording,
    repeats: usize,
) -> Result<Timing, String> {
    let inst = Inst::new(which, &res.dir(which), "bench")?;
    let s0 = inst.get_state()?;
    // Warm-up (caches, lazy page faults).
    inst.set_state(s0)?;
    replay(&inst, rec, true)?;
    let (mut full, mut sets, mut diffs) = (vec![], vec![], vec![]);
    for _ in 0..repeats {
        inst.set_state(s0)?;
        let t0 = Instant::now();
        replay(&inst, rec, true)?;
        let a = t0.elapsed().as_secs_f64() * 1e9 / rec.steps as f64;
        inst.set_state(s0)?;
        let t0 = Instant::now();
        replay(&inst, rec, false)?;
        let b = t0.elapsed().as_secs_f64() * 1e9 / rec.steps as f64;
        full.push(a);
        sets.push(b);
        diffs.push(a - b);
    }
    inst.free_state(s0);
    let set_ns = median(&mut sets);
    let full_ns = median(&mut full);
    let d = diffs.clone();
    let lo = d.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = d.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok(Timing {
        do_step_ns: full_ns - set_ns,
        set_ns,
        spread_ns: (lo, hi),
        repeats,
        steps: rec.steps,
    })
}

// ---------------------------------------------------------------------------------------
// Callgrind
// ---------------------------------------------------------------------------------------

struct Instructions {
    per_step: f64,
    /// Functions under fmi2DoStep by inclusive cost, per step.
    top: Vec<(f64, String)>,
    /// Functions by their own (exclusive) cost, per step.
    own: Vec<(f64, String)>,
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

/// The child under callgrind: replays a recording once.
fn callgrind_child(which: Which, res_dir: &Path, rec_file: &Path) -> Result<(), String> {
    let rec = Recording::read(rec_file)?;
    let inst = Inst::new(which, res_dir, "callgrind")?;
    replay(&inst, &rec, true)
}

fn callgrind(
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

// ---------------------------------------------------------------------------------------
// Memory
// ---------------------------------------------------------------------------------------

fn rss_kib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmRSS:"))
                .and_then(|v| v.split_whitespace().next())
                .and_then(|v| v.parse().ok())
        })
        .unwrap_or(f64::NAN)
}

struct Memory {
    heap_bytes: f64,
    per_instance_kib: f64,
    state_bytes: usize,
}

fn memory(which: Which, res: &Resources, n: usize) -> Result<Memory, String> {
    // One instance first, so one-time costs (file caches, allocator arenas) are paid.
    let first = Inst::new(which, &res.dir(which), "m0")?;
    let state_bytes = first.serialized_size()?;
    let mut all = Vec::with_capacity(n);
    let (before, live0) = (rss_kib(), LIVE.load(Ordering::Relaxed));
    for k in 0..n {
        all.push(Inst::new(which, &res.dir(which), &format!("m{k:04}"))?);
    }
    let (after, live1) = (rss_kib(), LIVE.load(Ordering::Relaxed));
    drop(all);
    Ok(Memory {
        heap_bytes: (live1 - live0) as f64 / n as f64,
        per_instance_kib: (after - before) / n as f64,
        state_bytes,
    })
}

// ---------------------------------------------------------------------------------------
// Machine, resources, report
// ---------------------------------------------------------------------------------------

fn project_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("fmu_build lives inside the workspace")
        .to_path_buf()
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| project_dir().join("target"))
}

/// The resources directories of the packaged FMUs, extracted under target/bench.
struct Resources {
    root: PathBuf,
}

impl Resources {
    fn extract(work: &Path) -> Result<Resources, String> {
        let root = work.join("fmu");
        for w in Which::ALL {
            let fmu = target_dir().join("fmu").join(format!("{}.fmu", w.name()));
            let file = std::fs::File::open(&fmu).map_err(|e| {
                format!(
                    "{}: {e}; package the FMUs first (cargo run --release -p fmu_build)",
                    fmu.display()
                )
            })?;
            let mut z =
                zip::ZipArchive::new(file).map_err(|e| format!("{}: {e}", fmu.display()))?;
            let dir = root.join(w.name()).join("resources");
            std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            for i in 0..z.len() {
                let mut f = z.by_index(i).map_err(|e| e.to_string())?;
                let Some(name) = f.enclosed_name() else {
                    continue;
                };
                let Ok(rel) = name.strip_prefix("resources") else {
                    continue;
                };
                if f.is_dir() || rel.as_os_str().is_empty() {
                    continue;
                }
                let mut bytes = vec![];
                f.read_to_end(&mut bytes).map_err(|e| e.to_string())?;
                let dst = dir.join(rel);
                std::fs::write(&dst, bytes).map_err(|e| format!("{}: {e}", dst.display()))?;
            }
        }
        Ok(Resources { root })
    }

    fn dir(&self, w: Which) -> PathBuf {
        self.root.join(w.name()).join("resources")
    }
}

fn machine() -> Vec<(String, String)> {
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

/// Replaces the text between `<!-- {tag} begin -->` and `<!-- {tag} end -->` in
/// BENCHMARKS.md (appending the block if it is not there).
fn write_section(path: &Path, tag: &str, body: &str) -> Result<(), String> {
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

struct Options {
    write: bool,
    quick: bool,
}

fn run(opts: &Options) -> Result<(), String> {
    let work = target_dir().join("bench");
    std::fs::create_dir_all(&work).map_err(|e| format!("{}: {e}", work.display()))?;
    let res = Resources::extract(&work)?;
    let (steps, repeats, cg_steps, mem_n) = if opts.quick {
        (5_000, 5, 1_000, 50)
    } else {
        (30_000, 21, 5_000, 300)
    };
    eprintln!("recording {steps} closed-loop steps ...");
    let recs = record(&res, steps)?;
    let mut out = String::new();
    let mut md = String::new();
    md.push_str(
        "## In-process, through the C ABI (`cargo run --release -p fmu_build --bin bench`)\n\n",
    );
    md.push_str("| | |\n|---|---|\n");
    for (k, v) in machine() {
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
    let mut profiles = String::new();
    for (w, rec) in Which::ALL.into_iter().zip(&recs) {
        eprintln!("timing {} ...", w.name());
        let t = time_fmu(w, &res, rec, repeats)?;
        let short = Recording {
            real_vr: rec.real_vr.clone(),
            bool_vr: rec.bool_vr.clone(),
            reals: rec.reals[..cg_steps * rec.real_vr.len()].to_vec(),
            bools: rec.bools[..cg_steps * rec.bool_vr.len()].to_vec(),
            steps: cg_steps,
        };
        eprintln!("callgrind {} ...", w.name());
        let ins = callgrind(w, &res, &short, &work);
        let m = memory(w, &res, mem_n)?;
        let (ins_s, top, own) = match &ins {
            Ok(i) => (format!("{:.0}", i.per_step), i.top.clone(), i.own.clone()),
            Err(e) => (format!("n/a ({e})"), vec![], vec![]),
        };
        let verdict = if t.do_step_ns < 1000.0 {
            "met"
        } else {
            "missed"
        };
        let line = format!(
            "| {} | {:.0} | {:.0}-{:.0} | {:.0} | {} | {verdict} | {:.0} | {:.1} | {} |\n",
            w.name(),
            t.do_step_ns,
            t.spread_ns.0,
            t.spread_ns.1,
            t.set_ns,
            ins_s,
            m.heap_bytes,
            m.per_instance_kib,
            m.state_bytes
        );
        out.push_str(&format!(
            "{:<15} doStep {:>7.0} ns/step (spread {:.0}-{:.0}, {} x {} steps), set inputs {:>4.0} ns, {} instructions/step, {:.0} heap bytes/instance ({:.1} KiB RSS), state {} bytes\n",
            w.name(), t.do_step_ns, t.spread_ns.0, t.spread_ns.1, t.repeats, t.steps, t.set_ns, ins_s, m.heap_bytes, m.per_instance_kib, m.state_bytes
        ));
        md.push_str(&line);
        if !top.is_empty() {
            profiles.push_str(&format!(
                "\n**{}**: instructions per step under fmi2DoStep, inclusive \
                 (`callgrind_annotate --inclusive=yes`) and own (exclusive)\n\n\
                 | inclusive | function | | own | function |\n|---:|---|---|---:|---|\n",
                w.name()
            ));
            for k in 0..top.len().max(own.len()).min(10) {
                let cell = |v: &[(f64, String)]| {
                    v.get(k).map_or((String::new(), String::new()), |(ir, f)| {
                        (format!("{ir:.0}"), format!("`{}`", f.replace('|', "\\|")))
                    })
                };
                let ((a, b), (c, d)) = (cell(&top), cell(&own));
                profiles.push_str(&format!("| {a} | {b} | | {c} | {d} |\n"));
            }
        }
    }
    md.push_str(&format!(
        "\nMemory per instance: {mem_n} instances, each instantiated and initialized; the heap \
         bytes they hold (counted by this binary's allocator, which the library shares) and \
         the RSS growth, divided by {mem_n}. Serialized state: fmi2SerializedFMUstateSize \
         after initialization.\n"
    ));
    md.push_str(&profiles);
    md.push('\n');
    print!("{out}");
    if opts.write {
        let path = project_dir().join("BENCHMARKS.md");
        write_section(&path, "bench:rust", &md)?;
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
                Some(w) => callgrind_child(w, Path::new(res), Path::new(rec)),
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

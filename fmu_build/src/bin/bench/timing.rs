//! Wall-clock time per step: each FMU replays its recording with and without fmi2DoStep.

use crate::fmi::{Inst, Which};
use crate::recording::{replay, Recording};
use crate::resources::Resources;
use std::time::Instant;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// One FMU's time per step (ns).
pub struct Timing {
    /// The median of (inputs + fmi2DoStep) minus the median of (inputs only).
    pub do_step_ns: f64,
    /// The median of setting the inputs only.
    pub set_ns: f64,
    /// The smallest and largest per-repeat difference.
    pub spread_ns: (f64, f64),
    pub repeats: usize,
    pub steps: usize,
}

/// Replays `rec` on a fresh instance of `which` `repeats` times with fmi2DoStep and as many
/// without, each from the state saved after initialization (after one warm-up replay).
pub fn time_fmu(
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

//! Memory per instance: heap bytes (counted by the bench's allocator), RSS growth, and the
//! serialized FMU state size.

use crate::count_alloc::live_bytes;
use crate::fmi::{Inst, Which};
use crate::resources::Resources;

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

/// One FMU's memory figures.
pub struct Memory {
    pub heap_bytes: f64,
    pub per_instance_kib: f64,
    pub state_bytes: usize,
}

/// Creates `n` initialized instances of `which` and measures what they hold.
pub fn memory(which: Which, res: &Resources, n: usize) -> Result<Memory, String> {
    // One instance first, so one-time costs (file caches, allocator arenas) are paid.
    let first = Inst::new(which, &res.dir(which), "m0")?;
    let state_bytes = first.serialized_size()?;
    let mut all = Vec::with_capacity(n);
    let (before, live0) = (rss_kib(), live_bytes());
    for k in 0..n {
        all.push(Inst::new(which, &res.dir(which), &format!("m{k:04}"))?);
    }
    let (after, live1) = (rss_kib(), live_bytes());
    drop(all);
    Ok(Memory {
        heap_bytes: (live1 - live0) as f64 / n as f64,
        per_instance_kib: (after - before) / n as f64,
        state_bytes,
    })
}

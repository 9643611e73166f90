//! Recording the closed loop through the C ABI, and replaying one FMU's recorded inputs.

use crate::fmi::{check, Inst, Which, H};
use crate::resources::Resources;
use quadfmu::model::{Causality, VarType};
use std::ffi::c_int;
use std::path::Path;

/// The inputs one FMU received at every step.
#[derive(Default)]
pub struct Recording {
    pub real_vr: Vec<u32>,
    pub bool_vr: Vec<u32>,
    /// `steps x real_vr.len()`, row major.
    pub reals: Vec<f64>,
    /// `steps x bool_vr.len()`.
    pub bools: Vec<c_int>,
    pub steps: usize,
}

impl Recording {
    pub fn new(real_vr: Vec<u32>, bool_vr: Vec<u32>) -> Self {
        Recording {
            real_vr,
            bool_vr,
            ..Default::default()
        }
    }

    /// The inputs of step `i`: the reals and the booleans.
    pub fn row(&self, i: usize) -> (&[f64], &[c_int]) {
        let (nr, nb) = (self.real_vr.len(), self.bool_vr.len());
        (
            &self.reals[i * nr..(i + 1) * nr],
            &self.bools[i * nb..(i + 1) * nb],
        )
    }

    /// The first `steps` steps.
    pub fn prefix(&self, steps: usize) -> Recording {
        Recording {
            real_vr: self.real_vr.clone(),
            bool_vr: self.bool_vr.clone(),
            reals: self.reals[..steps * self.real_vr.len()].to_vec(),
            bools: self.bools[..steps * self.bool_vr.len()].to_vec(),
            steps,
        }
    }

    /// Writes the recording to a file for a child process (`--callgrind-child`): the three
    /// counts (u64), the value references (u32), then the values, all little endian
    /// (`benches/ab_dostep.c` reads the same file).
    pub fn write(&self, path: &Path) -> Result<(), String> {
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

    /// Reads a file [`Recording::write`] wrote.
    pub fn read(path: &Path) -> Result<Recording, String> {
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

/// Runs the closed loop for `steps` steps and returns what each FMU received, in the
/// order of [`Which::ALL`] (plant, controller, battery).
pub fn record(res: &Resources, steps: usize) -> Result<[Recording; 3], String> {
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
pub fn replay(inst: &Inst, rec: &Recording, with_step: bool) -> Result<(), String> {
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

//! The classic fourth-order Runge-Kutta step shared by every integrator (the plant's
//! 15-vector and the standalone battery's state).
//!
//! For `dx/dt = f(x)` (the inputs held over the step) and a step `h`:
//! `k1 = f(x0)`, `k2 = f(x0 + h/2 k1)`, `k3 = f(x0 + h/2 k2)`, `k4 = f(x0 + h k3)`,
//! `x = x0 + h/6 (k1 + 2 k2 + 2 k3 + k4)`, evaluated in exactly this order and
//! association, so that every caller rounds the same way.

use std::ops::{Add, Mul};

/// The right-hand side `f` of an RK4 step, evaluated at the stages 2, 3 and 4. A closure is
/// one; a caller whose stage evaluation must be inlined into the step (the plant's: its
/// stages are one chain of dependent operations, BENCHMARKS.md) implements it with an
/// `#[inline(always)]` method, which a closure cannot carry.
pub trait Slope<V> {
    /// `f(x)`.
    fn slope(&mut self, x: &V) -> V;
}

impl<V, F: FnMut(&V) -> V> Slope<V> for F {
    #[inline(always)]
    fn slope(&mut self, x: &V) -> V {
        self(x)
    }
}

/// One RK4 step from `x0` of length `h`, given the first slope `k1 = f(x0)` (which callers
/// compute beforehand, with the algebraic values they also need at `x0`); `f` is evaluated
/// for the stages 2, 3 and 4, in that order.
#[inline(always)]
pub fn rk4_step<V>(x0: &V, h: f64, k1: V, f: &mut impl Slope<V>) -> V
where
    V: Copy + Add<Output = V> + Mul<f64, Output = V>,
{
    let k2 = f.slope(&(*x0 + k1 * (0.5 * h)));
    let k3 = f.slope(&(*x0 + k2 * (0.5 * h)));
    let k4 = f.slope(&(*x0 + k3 * h));
    *x0 + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn fourth_order_on_a_rotation() {
        // dx/dt = (-y, x) from (1, 0) for 1 s: exactly (cos 1, sin 1). The error of RK4 over
        // a fixed time scales as h^4: halving h divides it by about 16.
        let f = |x: &Vector2<f64>| Vector2::new(-x.y, x.x);
        let run = |n: usize| {
            let h = 1.0 / n as f64;
            let mut x = Vector2::new(1.0, 0.0);
            for _ in 0..n {
                x = rk4_step(&x, h, f(&x), &mut { f });
            }
            (x - Vector2::new(1f64.cos(), 1f64.sin())).norm()
        };
        let (e10, e20) = (run(10), run(20));
        assert!(e10 < 1e-5, "{e10}");
        let ratio = e10 / e20;
        assert!((14.0..18.0).contains(&ratio), "{ratio}");
    }
}

//! Test-only closed-loop harness: a point-mass NED plant
//! `m dv/dt = m g e3 + lambda(t) T Phi` with ideal attitude (R = R_d, thrust along the
//! commanded direction), the controller sampled every `h` with zero-order hold, the plant
//! integrated exactly for piecewise-constant force on a fine grid `dt`.

use super::attitude::{desired_attitude, desired_rate_feedforward, AttitudeController};
use super::position::{PositionController, PositionOutput};
use nalgebra::{UnitQuaternion, Vector3};

/// Setpoint `(p_d, v_d, a_d)` as a function of time.
pub type Setpoint = Box<dyn Fn(f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>)>;

pub struct Sim {
    /// Controller sample time (s).
    pub h: f64,
    /// Plant integration step (s); `h` is split into `ceil(h/dt)` equal sub-steps.
    pub dt: f64,
    pub t_end: f64,
    pub lambda: Box<dyn Fn(f64) -> f64>,
    pub setpoint: Setpoint,
    /// Adaptation enabled as a function of time.
    pub adapt: Box<dyn Fn(f64) -> bool>,
    /// External force (N, NED) as a function of time.
    pub wind: Box<dyn Fn(f64) -> Vector3<f64>>,
    pub p0: Vector3<f64>,
    pub v0: Vector3<f64>,
    /// `None`: ideal attitude (thrust along the commanded direction). `Some`: the attitude
    /// follows the rate command of this controller exactly (omega = omega_cmd, the plant's
    /// default), the thrust acts along the actual -b3, yaw setpoint 0, feed-forward from
    /// successive desired attitudes.
    pub attitude: Option<AttitudeController>,
}

impl Sim {
    /// Hover at `z = -1.5` with the given effectiveness profile.
    pub fn hover(h: f64, t_end: f64, lambda: impl Fn(f64) -> f64 + 'static) -> Self {
        let sp = Vector3::new(0.0, 0.0, -1.5);
        Sim {
            h,
            dt: 2.5e-4,
            t_end,
            lambda: Box::new(lambda),
            setpoint: Box::new(move |_| (sp, Vector3::zeros(), Vector3::zeros())),
            adapt: Box::new(|_| true),
            wind: Box::new(|_| Vector3::zeros()),
            p0: sp,
            v0: Vector3::zeros(),
            attitude: None,
        }
    }

    /// From hover at `z = -1.5`, a setpoint climbing with the constant acceleration `a_up`
    /// (m/s^2, up), starting at rest: the thrust needed is `m (g + a_up) / lambda`.
    pub fn climb(h: f64, t_end: f64, a_up: f64, lambda: impl Fn(f64) -> f64 + 'static) -> Self {
        let p0 = Vector3::new(0.0, 0.0, -1.5);
        let up = -Vector3::z();
        Sim {
            setpoint: Box::new(move |t| {
                (p0 + up * (0.5 * a_up * t * t), up * (a_up * t), up * a_up)
            }),
            ..Sim::hover(h, t_end, lambda)
        }
    }
}

#[derive(Default)]
pub struct Trace {
    pub t: Vec<f64>,
    pub p: Vec<Vector3<f64>>,
    pub sp: Vec<Vector3<f64>>,
    pub lambda: Vec<f64>,
    pub out: Vec<PositionOutput>,
    /// PID integral after each update (m s).
    pub integral: Vec<Vector3<f64>>,
    /// Angle between the actual and the commanded thrust direction (rad).
    pub tilt_err: Vec<f64>,
}

impl Trace {
    /// Indices of samples with `t0 <= t < t1`.
    pub fn window(&self, t0: f64, t1: f64) -> impl Iterator<Item = usize> + '_ {
        (0..self.t.len()).filter(move |&i| self.t[i] >= t0 && self.t[i] < t1)
    }

    /// Altitude error `z - z_d` (positive = below the setpoint).
    pub fn ez(&self, i: usize) -> f64 {
        self.p[i].z - self.sp[i].z
    }

    pub fn max_abs_ez(&self, t0: f64, t1: f64) -> f64 {
        self.window(t0, t1)
            .map(|i| self.ez(i).abs())
            .fold(0.0, f64::max)
    }

    pub fn rms_ez(&self, t0: f64, t1: f64) -> f64 {
        let (s, n) = self
            .window(t0, t1)
            .fold((0.0, 0usize), |(s, n), i| (s + self.ez(i).powi(2), n + 1));
        (s / n.max(1) as f64).sqrt()
    }

    pub fn rms_pos_err(&self, t0: f64, t1: f64) -> f64 {
        let (s, n) = self.window(t0, t1).fold((0.0, 0usize), |(s, n), i| {
            (s + (self.p[i] - self.sp[i]).norm_squared(), n + 1)
        });
        (s / n.max(1) as f64).sqrt()
    }

    /// Max |thrust_loss_est - (1 - lambda)| over the window.
    pub fn max_loss_err(&self, t0: f64, t1: f64) -> f64 {
        self.window(t0, t1)
            .map(|i| (self.out[i].thrust_loss_est - (1.0 - self.lambda[i])).abs())
            .fold(0.0, f64::max)
    }

    /// Last time in `[t0, t1)` at which |loss_est - (1 - lambda)| > tol, minus `t0`
    /// (0 if always within).
    pub fn settle_time(&self, t0: f64, t1: f64, tol: f64) -> f64 {
        let mut last = t0;
        for i in self.window(t0, t1) {
            if (self.out[i].thrust_loss_est - (1.0 - self.lambda[i])).abs() > tol {
                last = self.t[i];
            }
        }
        last - t0
    }

    pub fn max_theta(&self, t0: f64, t1: f64) -> f64 {
        self.window(t0, t1)
            .map(|i| self.out[i].theta_hat)
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Run the closed loop. Records one sample per controller call (before the plant step).
pub fn simulate(ctl: &mut PositionController, sim: &Sim) -> Trace {
    let m = ctl.mass();
    let g = ctl.g();
    let mut p = sim.p0;
    let mut v = sim.v0;
    let n_sub = (sim.h / sim.dt).ceil().max(1.0) as usize;
    let dt = sim.h / n_sub as f64;
    let steps = (sim.t_end / sim.h).round() as usize;
    let mut tr = Trace::default();
    let mut q = UnitQuaternion::identity();
    let mut q_d_prev: Option<UnitQuaternion<f64>> = None;
    for k in 0..steps {
        let t = k as f64 * sim.h;
        let (sp_p, sp_v, sp_a) = (sim.setpoint)(t);
        let out = ctl.update(&p, &v, &sp_p, &sp_v, &sp_a, sim.h, (sim.adapt)(t));
        assert!(out.f_d.iter().all(|x| x.is_finite()), "NaN at t = {t}");
        tr.t.push(t);
        tr.p.push(p);
        tr.sp.push(sp_p);
        tr.lambda.push((sim.lambda)(t));
        let thrust = out.thrust;
        let omega = match &sim.attitude {
            None => Vector3::zeros(),
            Some(att) => {
                let q_d = desired_attitude(&out.thrust_dir, 0.0);
                let ff = q_d_prev
                    .map(|prev| desired_rate_feedforward(&prev, &q_d, sim.h))
                    .unwrap_or_else(Vector3::zeros);
                q_d_prev = Some(q_d);
                att.rate_command(q.quaternion(), q_d.quaternion(), &ff)
                    .omega
            }
        };
        let actual_dir = |q: &UnitQuaternion<f64>| -(q * Vector3::z());
        tr.tilt_err.push(if sim.attitude.is_some() {
            actual_dir(&q).angle(&out.thrust_dir)
        } else {
            0.0
        });
        let cmd_dir = out.thrust_dir;
        tr.out.push(out);
        tr.integral.push(ctl.integral());
        for j in 0..n_sub {
            let ts = t + j as f64 * dt;
            let dir = if sim.attitude.is_some() {
                actual_dir(&q)
            } else {
                cmd_dir
            };
            let a = Vector3::z() * g + (dir * ((sim.lambda)(ts) * thrust) + (sim.wind)(ts)) / m;
            p += v * dt + a * (0.5 * dt * dt);
            v += a * dt;
            q *= UnitQuaternion::from_scaled_axis(omega * dt);
        }
    }
    tr
}

//! What each mode asks of the setpoint generator: the error eps and its rate for the
//! setpoint law (40)-(41), and the feed-forward of the reference.
//!
//! | q  | mode                | error eps (setpoint law 40-41)                 | v_r, a_r |
//! |----|---------------------|-------------------------------------------------|----------|
//! | -1 | take-off            | `[p_xy - o_xy, z - z_traj]` (53)                | 0        |
//! | 0  | trajectory approach | `p - p_r(t_gen)` (54)                           | 0        |
//! | 1  | trajectory tracking | `p - p_r(t_gen)`, eps_dot = `v - v_r` (38, 39)  | v_r, a_r |
//! | 2  | landing approach    | `[Psi_perp, 0]` (48)                            | 0        |
//! | 3  | landing             | `[Psi_perp, z]` (j = 0), `[0, 0, z]` (j = 1) (50) | 0      |
//! | 4  | disarm (motors off) | as landing                                      | 0        |
//!
//! `o_xy` is the take-off point ([`super::entry`]). Outside tracking eps_dot is the time
//! derivative of eps (v on the controlled axes, 0 on an axis whose error is identically
//! 0); the paper writes eps_dot = v, which differs only on those axes.

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::machine::Mode;
use super::AutomatonInput;
use crate::params::MissionParams;

type V3 = Vector3<f64>;

/// What the setpoint generator must do in the current mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SetpointTarget {
    /// eps.
    pub eps: V3,
    /// d eps / dt.
    pub eps_dot: V3,
    /// Velocity feed-forward v_r (0 outside tracking).
    pub v_r: V3,
    /// Acceleration feed-forward a_r (0 outside tracking).
    pub a_r: V3,
}

/// The target of `mode` with the emergency flag `emergency` (j) and the take-off point
/// `takeoff_xy` (o_xy), for the inputs `inp`.
pub fn mode_target(
    params: &MissionParams,
    mode: Mode,
    emergency: bool,
    takeoff_xy: &Vector2<f64>,
    inp: &AutomatonInput,
) -> SetpointTarget {
    let zero = V3::zeros();
    let pos = inp.measured.p;
    let vel = inp.measured.v;
    let psi = params.psi_perp(&pos);
    let (eps, eps_dot, v_r, a_r) = match mode {
        Mode::TakeOff => (
            V3::new(
                pos.x - takeoff_xy.x,
                pos.y - takeoff_xy.y,
                pos.z - params.z_traj,
            ),
            vel,
            zero,
            zero,
        ),
        Mode::Approach => (pos - inp.reference.p, vel, zero, zero),
        Mode::Tracking => (
            pos - inp.reference.p,
            vel - inp.reference.v,
            inp.reference.v,
            inp.reference.a,
        ),
        Mode::LandingApproach => (
            V3::new(psi.x, psi.y, 0.0),
            V3::new(vel.x, vel.y, 0.0),
            zero,
            zero,
        ),
        Mode::Landing | Mode::Disarm => {
            if emergency {
                (
                    V3::new(0.0, 0.0, pos.z),
                    V3::new(0.0, 0.0, vel.z),
                    zero,
                    zero,
                )
            } else {
                (V3::new(psi.x, psi.y, pos.z), vel, zero, zero)
            }
        }
    };
    SetpointTarget {
        eps,
        eps_dot,
        v_r,
        a_r,
    }
}

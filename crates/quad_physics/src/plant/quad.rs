//! The coupled QuadPlant: rigid body + propulsion power + battery + coupling + ground +
//! charger, integrated by fixed-step RK4 (see the module docs of [`crate::plant`]).

use super::atmosphere::DensityNear;
use super::battery::{each_model, PlantBattery};
use super::charger::{on_pad, Charger};
use super::ground::{classify_touchdown, lifts_off, CrashCause, Touchdown};
use super::params::{BatterySource, PlantParams, ThrustModelKind};
use super::power::PowerModel;
use super::rigid_body::{
    acceleration_from, body_z_axis, level_keep_yaw, normalize, quat_derivative,
    thrustless_acceleration, StateVec, IB, IP, IQ, IV, IW,
};
use crate::battery::model::{BatteryModel, BatteryState, Electrical, BATTERY_STATES};
use crate::battery::thrust_loss::ThrustLossModel;
use nalgebra::Vector3;
use quad_core::math::rk4::{rk4_step, Slope};
use quad_core::math::{substep_count, ParamError, StepError};
use serde::{Deserialize, Serialize};
use std::cell::Cell;
use std::fmt;

/// Inputs of one communication step (held constant over it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlantInputs {
    /// `thrust_cmd`, N.
    pub thrust_cmd: f64,
    /// `omega_cmd.*`, rad/s, body.
    pub omega_cmd: Vector3<f64>,
    /// `armed`.
    pub armed: bool,
    /// `wind_force.*`, N, NED.
    pub wind_force: Vector3<f64>,
    /// `ext_battery.voltage`, V (external mode only; <= 0 means "no measurement yet").
    pub ext_voltage: f64,
    /// `ext_battery.soe` (external mode with the SOE spline), clamped to [0, 1].
    pub ext_soe: f64,
}

impl Default for PlantInputs {
    /// Zero thrust and rates, disarmed, no wind, no external voltage, external SOE 1.
    fn default() -> Self {
        PlantInputs {
            thrust_cmd: 0.0,
            omega_cmd: Vector3::zeros(),
            armed: false,
            wind_force: Vector3::zeros(),
            ext_voltage: 0.0,
            ext_soe: 1.0,
        }
    }
}

/// Something the FMU should log (each kind once per occurrence: on its rising edge).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum PlantEvent {
    /// `thrust_cmd` outside [0, thrust_max] while armed; it was clamped.
    ThrustSaturated {
        /// Commanded thrust, N.
        commanded: f64,
        /// The bound applied, N (0 or thrust_max).
        limit: f64,
    },
    /// Eq. (8) has no real solution: the battery delivers only U_oc^2 / (4 R0).
    Brownout {
        /// Power demanded, W.
        demand: f64,
        /// Power available, W.
        available: f64,
        /// SOE at the time.
        soe: f64,
    },
    /// The internal battery reached SOE = 0 (nothing is delivered any more).
    Depleted {
        /// In the air (the vehicle will fall and crash).
        airborne: bool,
        /// Altitude -z, m.
        altitude: f64,
    },
    /// External battery mode with `ext_battery.voltage <= 0`: no power, motors stopped.
    NoExternalVoltage {
        /// The voltage read, V.
        voltage: f64,
    },
    /// Left the ground.
    Liftoff,
    /// A landing.
    Touchdown {
        /// |v| at touchdown, m/s.
        speed: f64,
    },
    /// A crash; the vehicle stays down.
    Crash {
        /// |v| at touchdown, m/s.
        speed: f64,
        /// Why.
        cause: CrashCause,
    },
    /// The battery was restored on the pad.
    ChargeComplete {
        /// Completed recharges so far.
        count: u32,
    },
}

impl fmt::Display for PlantEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            PlantEvent::ThrustSaturated { commanded, limit } => write!(
                f,
                "thrust_cmd = {commanded} N is outside [0, thrust_max]: clamped to {limit} N"
            ),
            PlantEvent::Brownout {
                demand,
                available,
                soe,
            } => write!(
                f,
                "brownout: the battery cannot deliver {demand:.1} W (maximum \
                 U_oc^2/(4 R0) = {available:.1} W at SOE {soe:.3}); thrust reduced"
            ),
            PlantEvent::Depleted { airborne, altitude } => {
                if airborne {
                    write!(
                        f,
                        "battery depleted (SOE = 0) in flight at altitude {altitude:.2} m: \
                         no power, the vehicle falls"
                    )
                } else {
                    write!(f, "battery depleted (SOE = 0) on the ground")
                }
            }
            PlantEvent::NoExternalVoltage { voltage } => write!(
                f,
                "ext_battery.voltage = {voltage} V: no external battery measurement yet, \
                 no power available (motors stopped)"
            ),
            PlantEvent::Liftoff => write!(f, "lift-off"),
            PlantEvent::Touchdown { speed } => write!(f, "touchdown at {speed:.3} m/s"),
            PlantEvent::Crash { speed, cause } => match cause {
                CrashCause::TouchdownSpeed => write!(
                    f,
                    "crash: touchdown at {speed:.3} m/s, faster than max_touchdown_speed"
                ),
                CrashCause::DepletedInFlight => write!(
                    f,
                    "crash: fell with a depleted battery, touchdown at {speed:.3} m/s"
                ),
            },
            PlantEvent::ChargeComplete { count } => {
                write!(f, "battery recharged on the pad (recharge #{count})")
            }
        }
    }
}

/// Why the plant refused to build or to step.
#[derive(Debug, Clone, PartialEq)]
pub enum PlantError {
    /// A bad parameter.
    Param(ParamError),
    /// A bad communication step (size, or more than 10^7 internal steps).
    Step(StepError),
    /// An input is NaN or infinite.
    NonFiniteInput {
        /// FMI name of the input.
        name: &'static str,
        /// Its value.
        value: f64,
    },
}

impl fmt::Display for PlantError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlantError::Param(e) => e.fmt(f),
            PlantError::Step(e) => e.fmt(f),
            PlantError::NonFiniteInput { name, value } => {
                write!(f, "input {name} must be finite, got {value}")
            }
        }
    }
}

impl std::error::Error for PlantError {}

impl From<ParamError> for PlantError {
    fn from(e: ParamError) -> Self {
        PlantError::Param(e)
    }
}

impl From<StepError> for PlantError {
    fn from(e: StepError) -> Self {
        PlantError::Step(e)
    }
}

/// Every output of the QuadPlant table of docs/interface.md.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlantOutputs {
    /// `pos.*`, m, NED.
    pub pos: Vector3<f64>,
    /// `vel.*`, m/s, NED.
    pub vel: Vector3<f64>,
    /// `att.w, .x, .y, .z`, body to NED.
    pub att: [f64; 4],
    /// `omega.*`, rad/s.
    pub omega: Vector3<f64>,
    /// `thrust`, N, delivered.
    pub thrust: f64,
    /// `thrust_effectiveness`, lambda (thrust = lambda clamp(thrust_cmd, 0, thrust_max)).
    pub thrust_effectiveness: f64,
    /// `thrust_loss`, 1 - lambda.
    pub thrust_loss: f64,
    /// `power`, W: electrical power demand P.
    pub power: f64,
    /// `battery.soe`.
    pub battery_soe: f64,
    /// `battery.soc`.
    pub battery_soc: f64,
    /// `battery.voltage`, V, U_L.
    pub battery_voltage: f64,
    /// `battery.ocv`, V, U_oc.
    pub battery_ocv: f64,
    /// `battery.current`, A, I_L.
    pub battery_current: f64,
    /// `battery.r0`, Ohm.
    pub battery_r0: f64,
    /// `on_ground`.
    pub on_ground: bool,
    /// `crashed`.
    pub crashed: bool,
    /// `charge_complete`.
    pub charge_complete: bool,
    /// `charge_count`.
    pub charge_count: u32,
}

/// Algebraic quantities at one state (thrust, power, battery operating point).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Algebraic {
    /// Delivered thrust T, N.
    pub thrust: f64,
    /// Effective lambda (coupling times brownout/cut-off factor).
    pub lambda: f64,
    /// Electrical power demand P, W.
    pub power: f64,
    /// Battery operating point (mirrors the external values in external mode).
    pub electrical: Electrical,
    /// SOE and SOC used (internal state or external input).
    pub soe: f64,
    /// SOC (= SOE input in external mode).
    pub soc: f64,
    /// Brownout (limited with SOE > 0, internal battery).
    pub brownout: bool,
    /// No external voltage (external mode, ext voltage <= 0).
    pub no_voltage: bool,
    /// Total axial flow through the rotors `v_i + V_perp`, m/s (the root of the power
    /// model's induced-velocity equation; 0 without thrust).
    pub flow: f64,
    /// Derivative of the internal battery's state at this point (zero in external mode).
    pub battery_rate: BatteryState,
}

/// Rising-edge flags so that each event kind is reported once per occurrence.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
struct EventFlags {
    saturated: bool,
    brownout: bool,
    depleted: bool,
    no_voltage: bool,
}

/// What holds during an internal step: the inputs, the constants derived from the
/// parameters (built once per communication step), and whether the vehicle is held on the
/// ground.
#[derive(Clone, Copy)]
struct Ctx {
    thrust_req: f64,
    omega_cmd: Vector3<f64>,
    held: bool,
    ext_voltage: f64,
    ext_soe: f64,
    power: PowerModel,
    /// `g e3 + f_e / m` (eq. (1)).
    thrustless: Vector3<f64>,
    inv_mass: f64,
}

/// The reference of the density expansion ([`DensityNear`]: the formula to rounding,
/// without a `powf` per evaluation). Part of the state: moved to the altitude an internal
/// step starts from when that altitude is no longer [covered](DensityNear::covers), and
/// only then, so a run does not depend on where the communication points fall, and a
/// restored state continues bit for bit. The battery keeps the references of its own
/// expansions the same way ([`BatteryModel::begin_substep`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Anchor {
    rho: DensityNear,
}

/// The body z axis `R e3` (NED) at the attitude of `x`.
fn axis(x: &StateVec) -> Vector3<f64> {
    body_z_axis(&[x[IQ], x[IQ + 1], x[IQ + 2], x[IQ + 3]])
}

/// The RK4 stages 2-4 of an internal step: the slope at a stage, each stage's
/// induced-velocity iteration started from the root of the one before (the first from
/// stage 1's), `flow` the last root found.
struct Stages<'a> {
    plant: &'a Plant,
    ctx: &'a Ctx,
    flow: f64,
}

impl Slope<StateVec> for Stages<'_> {
    #[inline(always)]
    fn slope(&mut self, x: &StateVec) -> StateVec {
        let (k, flow) = self.plant.slope(x, self.ctx, self.flow);
        self.flow = flow;
        k
    }
}

/// The QuadPlant. Its whole state is this struct (serializable; a restored copy continues
/// bit-identically).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plant {
    params: PlantParams,
    loss_model: ThrustLossModel,
    battery: PlantBattery,
    pos: Vector3<f64>,
    vel: Vector3<f64>,
    att: [f64; 4],
    omega: Vector3<f64>,
    on_ground: bool,
    crashed: bool,
    depleted_in_flight: bool,
    charger: Charger,
    flags: EventFlags,
    time: f64,
    anchor: Anchor,
    /// The axial flow of the last RK4 stage of the last internal step: where the next
    /// internal step's induced-velocity iteration starts (any value is safe, see
    /// [`super::power`]; set only by internal steps, so it does not depend on where the
    /// communication points fall).
    flow: f64,
    last: Algebraic,
}

impl Plant {
    /// Build the plant at `init.pos` (on the ground when `init.pos.z = 0`), level attitude,
    /// zero rates, battery at `soe_init`.
    pub fn new(params: PlantParams) -> Result<Plant, PlantError> {
        params.validate()?;
        let battery = PlantBattery::new(&params)?;
        let loss_model = match params.thrust_model {
            ThrustModelKind::SoeSpline => ThrustLossModel::soe_spline(&params.loss_table)?,
            ThrustModelKind::Voltage => {
                let u_full = if params.thrust_u_full > 0.0 {
                    params.thrust_u_full
                } else {
                    battery.full_loaded_voltage(params.hover_power())?
                };
                ThrustLossModel::voltage(params.thrust_k_u, u_full)?
            }
        };
        let pos = Vector3::from(params.init_pos);
        let on_ground = pos.z >= 0.0;
        let mut plant = Plant {
            loss_model,
            pos,
            vel: Vector3::zeros(),
            att: [1.0, 0.0, 0.0, 0.0],
            omega: Vector3::zeros(),
            on_ground,
            crashed: false,
            depleted_in_flight: !on_ground && battery.depleted(),
            // A plant starting in the air or with a pack below full has flown already.
            charger: Charger::new(!on_ground || params.battery.soe_init < 1.0),
            flags: EventFlags::default(),
            time: 0.0,
            flow: 0.0, // the cold start
            anchor: Anchor {
                rho: DensityNear::new(-pos.z),
            },
            last: Algebraic {
                thrust: 0.0,
                lambda: 1.0,
                power: 0.0,
                electrical: battery.electrical(0.0),
                soe: battery.soe(),
                soc: battery.soc(),
                brownout: false,
                no_voltage: false,
                flow: 0.0,
                battery_rate: BatteryState::zeros(),
            },
            battery,
            params,
        };
        let ctx = plant.ctx(&PlantInputs::default(), 0.0);
        plant.last = plant.algebraic_at(&plant.state_vec(), &ctx);
        Ok(plant)
    }

    /// The parameters.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// The internal battery.
    pub fn battery(&self) -> &PlantBattery {
        &self.battery
    }

    /// The thrust-loss law in use.
    pub fn loss_model(&self) -> &ThrustLossModel {
        &self.loss_model
    }

    /// Simulated time, s (sum of the step sizes).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The algebraic quantities at the end of the last step.
    pub fn algebraic_outputs(&self) -> &Algebraic {
        &self.last
    }

    /// All outputs at the end of the last step.
    pub fn outputs(&self) -> PlantOutputs {
        let a = &self.last;
        let (r0, soe, soc) = match self.params.battery_source {
            BatterySource::Internal => (self.battery.r0(), self.battery.soe(), self.battery.soc()),
            BatterySource::External => (0.0, a.soe, a.soc),
        };
        PlantOutputs {
            pos: self.pos,
            vel: self.vel,
            att: self.att,
            omega: self.omega,
            thrust: a.thrust,
            thrust_effectiveness: a.lambda,
            thrust_loss: 1.0 - a.lambda,
            power: a.power,
            battery_soe: soe,
            battery_soc: soc,
            battery_voltage: a.electrical.voltage,
            battery_ocv: a.electrical.ocv,
            battery_current: a.electrical.current,
            battery_r0: r0,
            on_ground: self.on_ground,
            crashed: self.crashed,
            charge_complete: self.charger.charge_complete,
            charge_count: self.charger.charge_count,
        }
    }

    fn state_vec(&self) -> StateVec {
        let mut x = StateVec::zeros();
        x.fixed_rows_mut::<3>(IP).copy_from(&self.pos);
        x.fixed_rows_mut::<3>(IV).copy_from(&self.vel);
        for i in 0..4 {
            x[IQ + i] = self.att[i];
        }
        x.fixed_rows_mut::<3>(IW).copy_from(&self.omega);
        x.fixed_rows_mut::<BATTERY_STATES>(IB)
            .copy_from(&self.battery.state());
        x
    }

    /// The context at the current state for `inputs` and requested thrust `thrust_req`.
    fn ctx(&self, inputs: &PlantInputs, thrust_req: f64) -> Ctx {
        Ctx {
            thrust_req,
            omega_cmd: inputs.omega_cmd,
            held: self.on_ground,
            ext_voltage: inputs.ext_voltage,
            ext_soe: inputs.ext_soe,
            power: PowerModel::new(&self.params.power),
            thrustless: thrustless_acceleration(
                self.params.mass,
                self.params.g,
                &inputs.wind_force,
            ),
            inv_mass: 1.0 / self.params.mass,
        }
    }

    /// Thrust effectiveness of the coupling: `(1 - loss(SOE, U_L)) (1 - thrust.extra_loss)`.
    fn effectiveness(&self, soe: f64, u_l: f64) -> f64 {
        (1.0 - self.loss_model.loss(soe, u_l)) * (1.0 - self.params.extra_loss)
    }

    /// Moves the expansion references to the state `x` an internal step starts from where
    /// `x` is not covered: the density's here, the battery's by the battery.
    fn move_references(&mut self, x: &StateVec) {
        let h = -x[IP + 2];
        if !self.anchor.rho.covers(h) {
            self.anchor.rho = DensityNear::new(h);
        }
        self.battery.begin_substep();
    }

    /// [`Plant::algebraic`] at a state on its own (the outputs), the references unchanged.
    fn algebraic_at(&self, x: &StateVec, ctx: &Ctx) -> Algebraic {
        self.algebraic(x, ctx, &axis(x), self.flow)
    }

    /// Thrust, power and battery operating point at state `x` with body z axis `b3` (see the
    /// module docs); density by the expansion about its reference; the induced-velocity
    /// iteration starts from the axial flow `start` (NaN: cold).
    #[inline(always)]
    fn algebraic(&self, x: &StateVec, ctx: &Ctx, b3: &Vector3<f64>, start: f64) -> Algebraic {
        let rho = self.anchor.rho.at(-x[IP + 2]);
        let up = -b3;
        let v = Vector3::new(x[IV], x[IV + 1], x[IV + 2]);
        match self.params.battery_source {
            BatterySource::Internal => {
                let xb = x.fixed_rows::<BATTERY_STATES>(IB).into_owned();
                each_model!(&self.battery, bat => {
                    self.internal_algebraic(bat, &xb, ctx, rho, &v, &up, start)
                })
            }
            BatterySource::External => {
                let treq = ctx.thrust_req;
                let flow = Cell::new(start);
                let demand = |lam: f64| {
                    let breakdown = ctx.power.power_from(lam * treq, rho, &v, &up, flow.get());
                    flow.set(breakdown.flow);
                    breakdown.total
                };
                let u = ctx.ext_voltage;
                let no_voltage = u.is_nan() || u <= 0.0;
                let soe = ctx.ext_soe.clamp(0.0, 1.0);
                let lam_c = self.effectiveness(soe, u.max(0.0));
                let p = demand(lam_c);
                let lambda = if no_voltage { 0.0 } else { lam_c };
                let electrical = Electrical {
                    ocv: u.max(0.0),
                    current: if no_voltage { 0.0 } else { p / u },
                    voltage: u.max(0.0),
                    power_delivered: if no_voltage { 0.0 } else { p },
                    limited: no_voltage,
                };
                Algebraic {
                    thrust: lambda * treq,
                    lambda,
                    power: p,
                    electrical,
                    soe,
                    soc: soe,
                    brownout: false,
                    no_voltage,
                    flow: flow.get(),
                    battery_rate: BatteryState::zeros(),
                }
            }
        }
    }

    /// The internal-battery part of [`Plant::algebraic`] (module docs, steps 3-6) for the
    /// model `bat` at its stage state `xb`, density `rho`, velocity `v` and thrust axis
    /// `up`, the induced-velocity iteration started from the axial flow `start`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn internal_algebraic<B: BatteryModel>(
        &self,
        bat: &B,
        xb: &BatteryState,
        ctx: &Ctx,
        rho: f64,
        v: &Vector3<f64>,
        up: &Vector3<f64>,
        start: f64,
    ) -> Algebraic {
        let treq = ctx.thrust_req;
        // Each power evaluation starts from the root of the previous one (the voltage law's
        // loop evaluates several), the first from `start`.
        let flow = Cell::new(start);
        let demand = |lam: f64| {
            let breakdown = ctx.power.power_from(lam * treq, rho, v, up, flow.get());
            flow.set(breakdown.flow);
            breakdown.total
        };
        let stage = bat.stage(xb);
        let soe = bat.stage_soe(&stage);
        let electrical = |p: f64| bat.operating_point(&stage, p);
        let (lam_c, p, e) = if !self.loss_model.uses_voltage() {
            // SOE spline: lambda from the state, no loop.
            let lam = self.effectiveness(soe, 0.0);
            let p = demand(lam);
            (lam, p, electrical(p))
        } else if treq > 0.0 {
            // Algebraic loop lambda -> P -> U_L -> lambda: fixed point from
            // lambda = 1 (contraction factor ~0.03 at the defaults).
            let mut lam = 1.0;
            for _ in 0..8 {
                let e = electrical(demand(lam));
                let new = self.effectiveness(soe, e.voltage);
                let done = (new - lam).abs() <= 1e-12;
                lam = new;
                if done {
                    break;
                }
            }
            let p = demand(lam);
            (lam, p, electrical(p))
        } else {
            // No thrust requested: P = avionics whatever lambda is.
            let p = demand(0.0);
            let e = electrical(p);
            (self.effectiveness(soe, e.voltage), p, e)
        };
        let depleted = bat.stage_depleted(&stage);
        let beta = if e.limited {
            let av = self.params.power.avionics;
            if p > av && e.power_delivered > av {
                ((e.power_delivered - av) / (p - av))
                    .powf(2.0 / 3.0)
                    .min(1.0)
            } else {
                0.0
            }
        } else {
            1.0
        };
        let lambda = lam_c * beta;
        Algebraic {
            thrust: lambda * treq,
            lambda,
            power: p,
            electrical: e,
            soe: soe.clamp(0.0, 1.0),
            soc: bat.stage_soc(&stage).clamp(0.0, 1.0),
            brownout: e.limited && !depleted,
            no_voltage: false,
            flow: flow.get(),
            battery_rate: bat.derivative(&stage, &e),
        }
    }

    /// State derivative at `x` with body z axis `b3` and algebraic values `a`. Inlined, as
    /// [`Plant::slope`] and [`Plant::algebraic`] are: the RK4 stages are one chain of
    /// dependent operations, and inlined the work beside it overlaps it (BENCHMARKS.md).
    #[inline(always)]
    fn derivative(&self, x: &StateVec, ctx: &Ctx, a: &Algebraic, b3: &Vector3<f64>) -> StateVec {
        let mut dx = StateVec::zeros();
        if !ctx.held {
            let q = [x[IQ], x[IQ + 1], x[IQ + 2], x[IQ + 3]];
            let w = Vector3::new(x[IW], x[IW + 1], x[IW + 2]);
            dx.fixed_rows_mut::<3>(IP).copy_from(&x.fixed_rows::<3>(IV));
            let acc = acceleration_from(&ctx.thrustless, ctx.inv_mass, a.thrust, b3);
            dx.fixed_rows_mut::<3>(IV).copy_from(&acc);
            let dq = quat_derivative(&q, &w);
            for i in 0..4 {
                dx[IQ + i] = dq[i];
            }
            let tau = self.params.rate_time_constant;
            if tau > 0.0 {
                dx.fixed_rows_mut::<3>(IW)
                    .copy_from(&((ctx.omega_cmd - w) / tau));
            }
        }
        if self.params.battery_source == BatterySource::Internal {
            dx.fixed_rows_mut::<BATTERY_STATES>(IB)
                .copy_from(&a.battery_rate);
        }
        dx
    }

    /// The RK4 slope at a stage `x`, the induced-velocity iteration started from `start`;
    /// and the axial flow found there.
    #[inline(always)]
    fn slope(&self, x: &StateVec, ctx: &Ctx, start: f64) -> (StateVec, f64) {
        let b3 = axis(x);
        let a = self.algebraic(x, ctx, &b3, start);
        (self.derivative(x, ctx, &a, &b3), a.flow)
    }

    /// Requested thrust: `clamp(thrust_cmd, 0, thrust_max)` when armed and not crashed.
    fn requested_thrust(&self, inputs: &PlantInputs) -> f64 {
        if inputs.armed && !self.crashed {
            inputs.thrust_cmd.clamp(0.0, self.params.thrust_max)
        } else {
            0.0
        }
    }

    /// The algebraic outputs (thrust, power, battery operating point) at the current state
    /// for `inputs`, without integrating: the outputs at initialization, where the inputs
    /// set before `fmi2ExitInitializationMode` count. Non-finite inputs are refused.
    pub fn evaluate(&mut self, inputs: &PlantInputs) -> Result<(), PlantError> {
        let treq = self.requested_thrust(inputs);
        if !treq.is_finite() {
            return Err(PlantError::NonFiniteInput {
                name: "thrust_cmd",
                value: inputs.thrust_cmd,
            });
        }
        let ctx = self.ctx(inputs, treq);
        self.last = self.algebraic_at(&self.state_vec(), &ctx);
        Ok(())
    }

    /// Advance by one communication step `h` with `inputs` held; new events are appended
    /// to `events`. Refuses (and leaves the state unchanged) a non-finite or non-positive
    /// `h`, a step needing more than 10^7 internal steps, and non-finite inputs.
    pub fn step(
        &mut self,
        inputs: &PlantInputs,
        h: f64,
        events: &mut Vec<PlantEvent>,
    ) -> Result<(), PlantError> {
        let checks: [(&'static str, f64); 9] = [
            ("thrust_cmd", inputs.thrust_cmd),
            ("omega_cmd.x", inputs.omega_cmd.x),
            ("omega_cmd.y", inputs.omega_cmd.y),
            ("omega_cmd.z", inputs.omega_cmd.z),
            ("wind_force.x", inputs.wind_force.x),
            ("wind_force.y", inputs.wind_force.y),
            ("wind_force.z", inputs.wind_force.z),
            ("ext_battery.voltage", inputs.ext_voltage),
            ("ext_battery.soe", inputs.ext_soe),
        ];
        for (name, value) in checks {
            if !value.is_finite() {
                return Err(PlantError::NonFiniteInput { name, value });
            }
        }
        let n = substep_count(h, self.params.step_max)?;
        let hs = h / n as f64;

        let armed = inputs.armed && !self.crashed;
        let treq = self.requested_thrust(inputs);
        let saturated = armed && treq != inputs.thrust_cmd;
        if saturated && !self.flags.saturated {
            events.push(PlantEvent::ThrustSaturated {
                commanded: inputs.thrust_cmd,
                limit: treq,
            });
        }
        self.flags.saturated = saturated;

        let mut ctx = self.ctx(inputs, treq);
        for _ in 0..n {
            self.substep(inputs, &ctx, hs, events);
        }
        self.time += h;
        ctx.held = self.on_ground;
        self.last = self.algebraic_at(&self.state_vec(), &ctx);
        Ok(())
    }

    /// One internal step of length `hs` from the context `step` of the communication step.
    fn substep(&mut self, inputs: &PlantInputs, step: &Ctx, hs: f64, events: &mut Vec<PlantEvent>) {
        let tau = self.params.rate_time_constant;
        let mut ctx = Ctx {
            held: self.on_ground,
            ..*step
        };
        if ctx.held {
            self.omega = Vector3::zeros();
        } else if tau == 0.0 {
            self.omega = inputs.omega_cmd;
        }
        let mut x0 = self.state_vec();
        self.move_references(&x0);
        let mut b1 = axis(&x0);
        let mut a1 = self.algebraic(&x0, &ctx, &b1, self.flow);
        if self.on_ground && !self.crashed {
            // Eq. (1), its z component (NED: positive is down).
            let net_down = acceleration_from(&ctx.thrustless, ctx.inv_mass, a1.thrust, &b1).z;
            if lifts_off(net_down) {
                self.on_ground = false;
                ctx.held = false;
                if inputs.armed {
                    self.charger.take_off();
                }
                events.push(PlantEvent::Liftoff);
                if tau == 0.0 {
                    self.omega = inputs.omega_cmd;
                }
                x0 = self.state_vec();
                b1 = axis(&x0);
                a1 = self.algebraic(&x0, &ctx, &b1, self.flow);
            }
        }
        // Classic RK4. Each stage starts the induced-velocity iteration from the root of
        // the one before (the first from the last stage of the previous internal step):
        // the same root to rounding, found in fewer iterations.
        let k1 = self.derivative(&x0, &ctx, &a1, &b1);
        let mut stages = Stages {
            plant: self,
            ctx: &ctx,
            flow: a1.flow,
        };
        let x = rk4_step(&x0, hs, k1, &mut stages);
        self.flow = stages.flow;

        // Write back.
        if !ctx.held {
            self.pos = x.fixed_rows::<3>(IP).into_owned();
            self.vel = x.fixed_rows::<3>(IV).into_owned();
            self.att = normalize(&[x[IQ], x[IQ + 1], x[IQ + 2], x[IQ + 3]]);
            self.omega = x.fixed_rows::<3>(IW).into_owned();
        }
        let internal = self.params.battery_source == BatterySource::Internal;
        if internal {
            let xb = x.fixed_rows::<BATTERY_STATES>(IB).into_owned();
            self.battery.end_substep(&xb, hs);
        }

        // Touchdown.
        if !self.on_ground && self.pos.z > 0.0 {
            let speed = self.vel.norm();
            self.pos.z = 0.0;
            self.vel = Vector3::zeros();
            self.omega = Vector3::zeros();
            self.att = level_keep_yaw(&self.att);
            self.on_ground = true;
            match classify_touchdown(
                speed,
                self.params.max_touchdown_speed,
                self.depleted_in_flight,
            ) {
                Touchdown::Landed => events.push(PlantEvent::Touchdown { speed }),
                Touchdown::Crashed(cause) => {
                    self.crashed = true;
                    events.push(PlantEvent::Crash { speed, cause });
                }
            }
        }

        // Depletion, brownout, missing external voltage (rising edges).
        if internal {
            if self.battery.depleted() {
                if !self.flags.depleted {
                    events.push(PlantEvent::Depleted {
                        airborne: !self.on_ground,
                        altitude: -self.pos.z,
                    });
                }
                self.flags.depleted = true;
                if !self.on_ground {
                    self.depleted_in_flight = true;
                }
            } else {
                self.flags.depleted = false;
                self.depleted_in_flight = false;
            }
        }
        if a1.brownout && !self.flags.brownout {
            events.push(PlantEvent::Brownout {
                demand: a1.power,
                available: a1.electrical.power_delivered,
                soe: a1.soe,
            });
        }
        self.flags.brownout = a1.brownout;
        if a1.no_voltage && !self.flags.no_voltage {
            events.push(PlantEvent::NoExternalVoltage {
                voltage: inputs.ext_voltage,
            });
        }
        self.flags.no_voltage = a1.no_voltage;

        // Charging pad.
        let p = &self.params;
        let charging = !inputs.armed
            && self.on_ground
            && !self.crashed
            && on_pad(self.pos.x, self.pos.y, p.pad_x, p.pad_y, p.pad_radius);
        if self.charger.update(hs, charging, p.charge_time) {
            self.battery.recharge();
            self.flags.depleted = false;
            self.depleted_in_flight = false;
            events.push(PlantEvent::ChargeComplete {
                count: self.charger.charge_count,
            });
        }
    }
}

impl Plant {
    /// Changes `thrust.extra_loss` (tunable) mid-run: a sudden drop of effectiveness.
    pub fn set_extra_loss(&mut self, extra: f64) -> Result<(), PlantError> {
        super::params::check_extra_loss(extra).map_err(PlantError::Param)?;
        self.params.extra_loss = extra;
        Ok(())
    }

    /// Changes `battery.discharge_factor` (tunable) mid-run.
    pub fn set_discharge_factor(&mut self, df: f64) -> Result<(), PlantError> {
        self.battery
            .set_discharge_factor(df)
            .map_err(PlantError::Param)?;
        self.params.battery.discharge_factor = df;
        Ok(())
    }

    /// Checks of a state restored from bytes: finite, normalized attitude, the battery's
    /// checks ([`BatteryModel::validate_state`], its model the one the parameters name),
    /// the density reference consistent.
    pub fn validate_state(&self) -> Result<(), String> {
        self.params
            .validate()
            .map_err(|e| format!("the restored parameters are invalid: {e}"))?;
        let finite = self
            .pos
            .iter()
            .chain(self.vel.iter())
            .chain(self.omega.iter())
            .all(|x| x.is_finite())
            && self.att.iter().all(|x| x.is_finite())
            && self.time.is_finite();
        if !finite {
            return Err("the plant state holds a non-finite number".into());
        }
        let n = self.att.iter().map(|x| x * x).sum::<f64>().sqrt();
        if (n - 1.0).abs() > 1e-6 {
            return Err(format!("the attitude quaternion has norm {n}, not 1"));
        }
        self.battery.validate_state()?;
        if self.battery.kind() != self.params.battery_model {
            return Err(format!(
                "the battery is a {:?} model, but battery.model says {:?}",
                self.battery.kind(),
                self.params.battery_model
            ));
        }
        if !self.anchor.rho.is_consistent() {
            return Err("the density reference is inconsistent".into());
        }
        Ok(())
    }
}

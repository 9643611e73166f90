//! The start values of the model descriptions are the defaults of the physics, control and
//! mission code: a default changed in one place and not the other fails here.

use quadfmu::battery::rint::RintParams;
use quadfmu::cosim::{Master, ModelUnit, Value};
use quadfmu::fmu::quad_controller::QuadController;
use quadfmu::fmu::quad_plant::QuadPlant;
use quadfmu::fmu::rint_battery::RintBattery;
use quadfmu::model::{Environment, Model, VariableAccess};
use quadfmu::plant::PlantParams;

#[test]
fn plant_description_start_values_are_the_physics_defaults() {
    let m = QuadPlant::new(&Environment::default());
    assert_eq!(m.params().unwrap(), PlantParams::default());
}

#[test]
fn battery_description_start_values_are_the_rint_defaults() {
    let b = RintBattery::new(&Environment::default());
    let v = b.vars();
    let from_xml = RintParams {
        capacity_ah: v.battery_capacity,
        energy_wh: v.battery_energy,
        v_l: v.battery_v_L,
        k_soe: v.battery_k_soe,
        lambda_b: v.battery_lambda_b,
        gamma: v.battery_gamma,
        r0_init: v.battery_r0_init,
        r0_drift: v.battery_r0_drift,
        r0_sigma: v.battery_r0_sigma,
        seed: v.battery_seed as u64,
        soe_init: v.battery_soe_init,
        discharge_factor: v.battery_discharge_factor,
    };
    assert_eq!(from_xml, RintParams::default());
}

#[test]
fn controller_description_start_values_are_the_control_and_mission_defaults() {
    use quadfmu::control::position::{AdaptiveParams, PositionGains};
    use quadfmu::mission::params::MissionParams;
    let c = QuadController::new(&Environment::default());
    let v = c.vars();
    let g = PositionGains::default();
    assert_eq!(
        [v.kp_xy, v.kp_z, v.kv_xy, v.kv_z],
        [g.kp.x, g.kp.z, g.kv.x, g.kv.z]
    );
    assert_eq!(
        [v.ki_xy, v.ki_z, v.ki_limit],
        [g.ki.x, g.ki.z, g.integral_limit]
    );
    let a = AdaptiveParams::for_vehicle(v.mass, v.g);
    assert_eq!(
        [
            v.gamma_theta,
            v.theta_min,
            v.theta_init,
            v.cmrac_l,
            v.pmrac_k_pr
        ],
        [
            a.gamma_theta,
            a.theta_min,
            a.theta_init,
            a.cmrac_l[0],
            a.pmrac_k_pr[0]
        ]
    );
    assert_eq!(v.adapt_tau, a.tau_est);
    // theta_max defaults to m g, which the description writes rounded to its decimals.
    assert!((v.theta_max - a.theta_max).abs() < 1e-12 * a.theta_max);
    let att = quadfmu::control::attitude::AttitudeController::default();
    assert_eq!(
        [v.att_k, v.att_k, v.att_k_yaw, v.omega_max],
        [att.k.x, att.k.y, att.k.z, att.omega_max]
    );
    let m = MissionParams::default();
    assert_eq!(
        [
            v.dT_M_max,
            v.delta_M,
            v.dT_crit,
            v.delta_crit,
            v.v_traj,
            v.z_traj
        ],
        [
            m.dt_m_max,
            m.delta_m,
            m.dt_crit,
            m.delta_crit,
            m.v_traj,
            m.z_traj
        ]
    );
    assert_eq!(
        [v.r_m, v.r_t, v.h_a, v.R_m, v.R_t, v.eps_z, v.resume_radius],
        [
            m.pad_entry_radius,
            m.pad_exit_radius,
            m.h_a,
            m.tracking_entry_radius,
            m.tracking_exit_radius,
            m.eps_z,
            m.resume_radius
        ]
    );
    assert_eq!(
        [
            v.K_safety,
            v.T_land,
            v.voltage_return,
            v.voltage_critical,
            v.voltage_filter_tau,
            v.charge_timeout
        ],
        [
            m.k_safety,
            m.t_land,
            m.voltage_return,
            m.voltage_critical,
            m.voltage_filter_tau,
            m.charge_timeout
        ]
    );
    assert_eq!(
        [v.v_M, v.K_eps],
        [m.gains.tracking.v_m, m.gains.tracking.k_eps.x]
    );
}

#[test]
fn every_variable_of_the_tables_is_reachable_by_name_in_the_native_master() {
    let env = Environment::default();
    let mut m = Master::new();
    m.add(Box::new(ModelUnit::<QuadController>::new("c", &env)));
    m.add(Box::new(ModelUnit::<QuadPlant>::new("p", &env)));
    for v in <QuadPlant as Model>::Vars::variables() {
        assert!(m.get("p", v.name).is_ok(), "{}", v.name);
    }
    // A type mismatch is an error, not a silent conversion.
    assert!(m.set("p", "mass", Value::Integer(1)).is_err());
}

#[test]
fn tunable_parameters_act_mid_run_and_fixed_ones_are_refused() {
    let env = Environment::default();
    let mut m = Master::new();
    m.add(Box::new(ModelUnit::<QuadPlant>::new("p", &env)));
    m.set("p", "armed", true).unwrap();
    m.set("p", "thrust_cmd", 5.0).unwrap();
    m.initialize(0.0).unwrap();
    m.step(0.002).unwrap();
    let lam_prev = m.real("p", "thrust_effectiveness").unwrap();
    m.step(0.002).unwrap();
    let lam0 = m.real("p", "thrust_effectiveness").unwrap();
    m.set("p", "thrust.extra_loss", 0.1).unwrap();
    m.step(0.002).unwrap();
    let lam1 = m.real("p", "thrust_effectiveness").unwrap();
    // The battery's own effectiveness drifts by (lam0 - lam_prev) per step (less with less
    // thrust); on top of that the extra loss multiplies it by 0.9.
    let drift = (lam0 - lam_prev).abs();
    assert!(drift < 1e-5, "drift {drift}");
    assert!((lam1 - 0.9 * lam0).abs() <= 2.0 * drift, "{lam0} -> {lam1}");
    let e = m.set("p", "mass", 1.0).unwrap_err();
    assert!(e.contains("fixed parameter"), "{e}");
}

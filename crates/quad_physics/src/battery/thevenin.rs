//! The Thevenin battery: a series resistance R0 and one RC branch (R1 parallel to C1) in
//! series with a tabulated open-circuit voltage OCV(SOC) (the first-order equivalent circuit,
//! e.g. Chen and Rincón-Mora, "Accurate electrical battery model capable of predicting
//! runtime and I-V performance", IEEE Trans. Energy Conversion 21(2), 2006, with one of its
//! two RC branches). A second [`BatteryModel`] of the plant (`battery.model = 1`).
//!
//! Equations (SI units; `Q_c = battery.capacity` Ah, `df = battery.discharge_factor`):
//! - `OCV(SOC)`: linear interpolation of `battery.thevenin.ocv_table`, rows `(SOC_k, U_k)`
//!   with `SOC_0 = 0 < SOC_1 < ... < SOC_n = 1` and `0 < U_0 <= U_1 <= ... <= U_n`; SOC
//!   clamped to [0, 1].
//! - Loaded voltage: `U_L = OCV(SOC) - U_1 - R0 I`; the load takes `P = U_L I`, so with the
//!   source voltage `E = OCV(SOC) - U_1` the current is eq. (8) with `E` for `U_oc`:
//!   `I = 2 P / (E + sqrt(E^2 - 4 R0 P))`. Brownout when `E^2 < 4 R0 P`: `I = E / (2 R0)`,
//!   `U_L = E / 2`, `P_delivered = E^2 / (4 R0)`, limited. Cut-off when `SOC <= 0` or
//!   `E <= 0`: a positive demand gets nothing (`I = 0`, `U_L = 0`, limited).
//! - `dSOC/dt = -df I / (3600 Q_c)` (coulomb counting, eq. (3)).
//! - `dU_1/dt = I / C1 - U_1 / (R1 C1)` (the RC branch: the current through C1 is what R1
//!   does not carry).
//! - SOE, the energy the cells still hold over that of a full pack:
//!   `SOE(SOC) = W(SOC) / W(1)`, `W(s) = integral_0^s OCV(u) du` (exact: OCV is piecewise
//!   linear), and `E_full = 3600 Q_c W(1)` J. Then `dSOE/dt = -df OCV I / E_full`: the cells
//!   give `OCV I = P_delivered + R0 I^2 + U_1^2 / R1 + d/dt (C1 U_1^2 / 2)`.
//! - State `(SOC, U_1)`, initially `(battery.soe_init, 0)` (a rested pack); saturation of
//!   SOC to [0, 1] after each internal step; recharge: `(1, 0)`. R0 is constant.
//!
//! Defaults ([`TheveninParams::default`]): the plant's default pack, a 4S 1500 mAh LiPo
//! (`battery.capacity` 1.5 Ah). OCV table: the default Rint curve of eq. (7)
//! (`14.4 + 2.4 SOC - 2.4 exp(-10 SOC)` V: 16.8 V full, 12.0 V empty, 4.2 and 3.0 V per cell)
//! sampled at 13 SOC values and rounded to mV, so that both models describe the same pack.
//! R0 = 0.04 Ohm, the Rint `battery.r0_init`. RC branch from Chen and Rincón-Mora's
//! polymer Li-ion cell at mid SOC (`R_TS = 46.69 mOhm`, `C_TS = 703.6 F`, `R_series =
//! 74.46 mOhm`: ratio `R_TS / R_series = 0.627`, time constant 32.9 s), scaled to this pack
//! by keeping that ratio to R0 and the time constant: R1 = 0.025 Ohm, C1 = 1300 F
//! (`R1 C1 = 32.5 s`).

use super::model::{operating_point, BatteryModel, BatteryState, Electrical};
use super::rint::check_discharge_factor;
use quad_core::math::{check_positive, check_range, ParamError};
use serde::{Deserialize, Serialize};

/// FMI name of the OCV table.
pub const OCV_TABLE_NAME: &str = "battery.thevenin.ocv_table";

/// Default OCV table (SOC, V): the default Rint curve (module docs).
pub const DEFAULT_OCV_TABLE: [(f64, f64); 13] = [
    (0.0, 12.000),
    (0.05, 13.064),
    (0.1, 13.757),
    (0.15, 14.224),
    (0.2, 14.555),
    (0.3, 15.001),
    (0.4, 15.316),
    (0.5, 15.584),
    (0.6, 15.834),
    (0.7, 16.078),
    (0.8, 16.319),
    (0.9, 16.560),
    (1.0, 16.800),
];

/// Parameters of the Thevenin circuit (`battery.thevenin.*`); capacity, initial SOC and
/// discharge factor are the pack's shared `battery.*` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TheveninParams {
    /// `battery.thevenin.R0`, Ohm, > 0. Default 0.04.
    pub r0: f64,
    /// `battery.thevenin.R1`, Ohm, > 0. Default 0.025.
    pub r1: f64,
    /// `battery.thevenin.C1`, F, > 0. Default 1300.
    pub c1: f64,
    /// `battery.thevenin.ocv_table`: (SOC, OCV in V) rows. Default [`DEFAULT_OCV_TABLE`].
    pub ocv_table: Vec<(f64, f64)>,
}

impl Default for TheveninParams {
    fn default() -> Self {
        TheveninParams {
            r0: 0.04,
            r1: 0.025,
            c1: 1300.0,
            ocv_table: DEFAULT_OCV_TABLE.to_vec(),
        }
    }
}

impl TheveninParams {
    /// Check every parameter; the error names it by its FMI name.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_positive("battery.thevenin.R0", self.r0)?;
        check_positive("battery.thevenin.R1", self.r1)?;
        check_positive("battery.thevenin.C1", self.c1)?;
        let t = &self.ocv_table;
        let bad = |m: String| Err(ParamError::new(OCV_TABLE_NAME, m));
        if t.len() < 2 {
            return bad(format!("needs at least 2 rows (SOC, OCV), got {}", t.len()));
        }
        for (k, &(s, u)) in t.iter().enumerate() {
            if !(s.is_finite() && u.is_finite() && u > 0.0) {
                return bad(format!(
                    "row {}: ({s}, {u}): SOC must be finite and OCV finite and > 0",
                    k + 1
                ));
            }
            if k > 0 {
                let (s0, u0) = t[k - 1];
                if s <= s0 {
                    return bad(format!(
                        "row {}: SOC {s} is not above the previous row's {s0} (SOC must \
                         increase)",
                        k + 1
                    ));
                }
                if u < u0 {
                    return bad(format!(
                        "row {}: OCV {u} V is below the previous row's {u0} V (OCV must not \
                         fall as SOC rises)",
                        k + 1
                    ));
                }
            }
        }
        if t[0].0 != 0.0 || t[t.len() - 1].0 != 1.0 {
            return bad(format!(
                "must span SOC 0 to 1, got {} to {}",
                t[0].0,
                t[t.len() - 1].0
            ));
        }
        Ok(())
    }

    /// OCV(SOC), linear interpolation, SOC clamped to [0, 1] (the table must be valid).
    pub fn ocv(&self, soc: f64) -> f64 {
        let t = &self.ocv_table;
        let s = soc.clamp(0.0, 1.0);
        let k = segment(t, s);
        let ((s0, u0), (s1, u1)) = (t[k], t[k + 1]);
        u0 + (u1 - u0) * ((s - s0) / (s1 - s0))
    }
}

/// The segment `k` of table `t` holding `s` in [0, 1]: `t[k].0 <= s <= t[k + 1].0`.
fn segment(t: &[(f64, f64)], s: f64) -> usize {
    t.partition_point(|&(x, _)| x <= s).clamp(1, t.len() - 1) - 1
}

/// `W(SOC_k) = integral_0^SOC_k OCV`, V (per unit SOC), at each row of the table.
fn cumulative_integral(t: &[(f64, f64)]) -> Vec<f64> {
    let mut w = Vec::with_capacity(t.len());
    let mut acc = 0.0;
    w.push(acc);
    for k in 1..t.len() {
        acc += 0.5 * (t[k].0 - t[k - 1].0) * (t[k].1 + t[k - 1].1);
        w.push(acc);
    }
    w
}

/// A Thevenin stage: SOC and U_1 as integrated, OCV(SOC) there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TheveninStage {
    soc: f64,
    u1: f64,
    ocv: f64,
}

/// State and parameters of one Thevenin battery.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TheveninBattery {
    params: TheveninParams,
    /// `battery.capacity`, Ah.
    capacity_ah: f64,
    /// `battery.discharge_factor`.
    discharge_factor: f64,
    /// W at each table row ([`cumulative_integral`]).
    energy_table: Vec<f64>,
    /// State of charge in [0, 1].
    pub soc: f64,
    /// Voltage across the RC branch U_1, V.
    pub u1: f64,
}

impl TheveninBattery {
    /// A rested battery (`U_1 = 0`) at SOC `soc_init` (`battery.soe_init`) with capacity
    /// `capacity_ah` (`battery.capacity`) and discharge factor `discharge_factor`.
    pub fn new(
        params: TheveninParams,
        capacity_ah: f64,
        soc_init: f64,
        discharge_factor: f64,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        check_positive("battery.capacity", capacity_ah)?;
        check_range("battery.soe_init", soc_init, 0.0, 1.0)?;
        check_discharge_factor(discharge_factor)?;
        Ok(TheveninBattery {
            energy_table: cumulative_integral(&params.ocv_table),
            params,
            capacity_ah,
            discharge_factor,
            soc: soc_init,
            u1: 0.0,
        })
    }

    /// The circuit's parameters.
    pub fn params(&self) -> &TheveninParams {
        &self.params
    }

    /// `battery.capacity`, Ah.
    pub fn capacity_ah(&self) -> f64 {
        self.capacity_ah
    }

    /// `battery.discharge_factor`.
    pub fn discharge_factor(&self) -> f64 {
        self.discharge_factor
    }

    /// SOE at SOC `soc` (clamped to [0, 1]): `W(SOC) / W(1)` (module docs).
    pub fn soe_at(&self, soc: f64) -> f64 {
        let t = &self.params.ocv_table;
        let w = &self.energy_table;
        let s = soc.clamp(0.0, 1.0);
        let k = segment(t, s);
        let part = w[k] + 0.5 * (s - t[k].0) * (t[k].1 + self.params.ocv(s));
        part / w[w.len() - 1]
    }

    /// Energy stored in C1 at RC voltage `u1`, J: `C1 u1^2 / 2`.
    pub fn capacitor_energy(&self, u1: f64) -> f64 {
        0.5 * self.params.c1 * u1 * u1
    }
}

impl BatteryModel for TheveninBattery {
    type Stage = TheveninStage;

    fn state(&self) -> BatteryState {
        BatteryState::new(self.soc, self.u1)
    }

    fn stage(&self, x: &BatteryState) -> TheveninStage {
        TheveninStage {
            soc: x[0],
            u1: x[1],
            ocv: self.params.ocv(x[0]),
        }
    }

    fn operating_point(&self, s: &TheveninStage, p: f64) -> Electrical {
        let source = s.ocv - s.u1;
        if source <= 0.0 {
            // The RC branch holds the whole OCV: nothing can be delivered.
            return Electrical {
                ocv: s.ocv,
                current: 0.0,
                voltage: 0.0,
                power_delivered: 0.0,
                limited: p > 0.0,
            };
        }
        let e = operating_point(source, self.params.r0, p, s.soc <= 0.0);
        Electrical { ocv: s.ocv, ..e }
    }

    fn derivative(&self, s: &TheveninStage, e: &Electrical) -> BatteryState {
        let p = &self.params;
        let dsoc = -self.discharge_factor * e.current / (3600.0 * self.capacity_ah);
        let du1 = (e.current - s.u1 / p.r1) / p.c1;
        BatteryState::new(dsoc, du1)
    }

    fn stage_soe(&self, s: &TheveninStage) -> f64 {
        self.soe_at(s.soc)
    }

    fn stage_soc(&self, s: &TheveninStage) -> f64 {
        s.soc
    }

    fn stage_depleted(&self, s: &TheveninStage) -> bool {
        s.soc <= 0.0
    }

    /// `R0 I^2 + U_1^2 / R1`.
    fn losses(&self, s: &TheveninStage, e: &Electrical) -> f64 {
        e.current * e.current * self.params.r0 + s.u1 * s.u1 / self.params.r1
    }

    fn begin_substep(&mut self) {}

    fn end_substep(&mut self, x: &BatteryState, _h: f64) {
        self.soc = x[0].clamp(0.0, 1.0);
        self.u1 = x[1];
    }

    fn recharge(&mut self) {
        self.soc = 1.0;
        self.u1 = 0.0;
    }

    fn soe(&self) -> f64 {
        self.soe_at(self.soc)
    }

    fn soc(&self) -> f64 {
        self.soc
    }

    fn r0(&self) -> f64 {
        self.params.r0
    }

    fn full_energy(&self) -> f64 {
        3600.0 * self.capacity_ah * self.energy_table[self.energy_table.len() - 1]
    }

    fn depleted(&self) -> bool {
        self.soc <= 0.0
    }

    /// At SOC 1, `U_1 = 0`.
    fn full_loaded_voltage(&self, p: f64) -> Result<f64, ParamError> {
        super::model::full_loaded_voltage(
            self.params.ocv(1.0),
            self.params.r0,
            "battery.thevenin.R0",
            p,
        )
    }

    fn set_discharge_factor(&mut self, df: f64) -> Result<(), ParamError> {
        check_discharge_factor(df)?;
        self.discharge_factor = df;
        Ok(())
    }

    /// Its own parameters valid, the integral table theirs, SOC in [0, 1], U_1 finite.
    fn validate_state(&self) -> Result<(), String> {
        let own = |e: ParamError| format!("the battery's own parameters are invalid: {e}");
        self.params.validate().map_err(own)?;
        check_positive("battery.capacity", self.capacity_ah).map_err(own)?;
        check_discharge_factor(self.discharge_factor).map_err(own)?;
        if self.energy_table != cumulative_integral(&self.params.ocv_table) {
            return Err("the battery's energy table differs from its OCV table".into());
        }
        if !(0.0..=1.0).contains(&self.soc) {
            return Err(format!("SOC = {} is outside [0, 1]", self.soc));
        }
        if !self.u1.is_finite() {
            return Err(format!("U_1 = {} is not finite", self.u1));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pack(soc: f64) -> TheveninBattery {
        TheveninBattery::new(TheveninParams::default(), 1.5, soc, 1.0).unwrap()
    }

    #[test]
    fn ocv_table_interpolates_and_soe_integrates_it() {
        let b = pack(1.0);
        let p = b.params();
        assert_eq!(p.ocv(1.0), 16.8);
        assert_eq!(p.ocv(0.0), 12.0);
        assert_eq!(p.ocv(-0.5), 12.0);
        // Halfway between rows 0.3 (15.001 V) and 0.4 (15.316 V).
        assert!((p.ocv(0.35) - 15.1585).abs() < 1e-12);
        // SOE of a two-row table (linear OCV from U0 to U1): W(s) = U0 s + (U1 - U0) s^2 / 2.
        let lin = TheveninBattery::new(
            TheveninParams {
                ocv_table: vec![(0.0, 12.0), (1.0, 16.8)],
                ..TheveninParams::default()
            },
            1.5,
            1.0,
            1.0,
        )
        .unwrap();
        for s in [0.0, 0.1, 0.37, 0.5, 0.9, 1.0] {
            let w = 12.0 * s + 2.4 * s * s;
            assert!((lin.soe_at(s) - w / 14.4).abs() < 1e-15, "{s}");
        }
        assert!((lin.full_energy() - 3600.0 * 1.5 * 14.4).abs() < 1e-9);
        // The default table: SOE is monotone, 0 and 1 at the ends, below SOC inside (the
        // low-SOC charge is delivered at a lower voltage).
        assert_eq!((b.soe_at(0.0), b.soe_at(1.0)), (0.0, 1.0));
        let mut prev = 0.0;
        for i in 1..=100 {
            let s = i as f64 / 100.0;
            let e = b.soe_at(s);
            assert!(e > prev && (s == 1.0 || e < s), "{s}: {e}");
            prev = e;
        }
        // E_full = 3600 Q W(1), W(1) by the trapezoidal rule of the table rows.
        let w1: f64 = DEFAULT_OCV_TABLE
            .windows(2)
            .map(|r| 0.5 * (r[1].0 - r[0].0) * (r[1].1 + r[0].1))
            .sum();
        assert!((b.full_energy() - 5400.0 * w1).abs() < 1e-9);
        // The curve the table samples integrates to 14.4 + 1.2 - 0.24 (1 - e^-10) = 15.36 V;
        // the chords undercut it at the knee by a few mV.
        let exact = 15.6 - 0.24 * (1.0 - (-10f64).exp());
        assert!(w1 < exact && exact - w1 < 0.01, "{w1} vs {exact}");
    }

    #[test]
    fn operating_point_meets_the_demand_through_both_resistances() {
        let mut b = pack(0.6);
        b.u1 = 0.3;
        let s = b.stage(&b.state());
        for p in [0.0, 5.0, 120.0, 600.0] {
            let e = b.operating_point(&s, p);
            assert!(!e.limited);
            assert_eq!(e.ocv, 15.834);
            assert!((e.voltage * e.current - p).abs() <= 1e-9 * p.max(1.0));
            assert!((e.voltage - (e.ocv - 0.3 - 0.04 * e.current)).abs() < 1e-12);
        }
        // Brownout: at most (OCV - U_1)^2 / (4 R0).
        let pmax = (15.834f64 - 0.3).powi(2) / 0.16;
        let e = b.operating_point(&s, 2.0 * pmax);
        assert!(e.limited && (e.power_delivered - pmax).abs() < 1e-9 * pmax);
        // Cut-off at SOC 0: nothing, no NaN; the RC branch relaxes.
        let empty = b.stage(&BatteryState::new(0.0, 0.3));
        let e = b.operating_point(&empty, 120.0);
        assert!(e.limited && e.current == 0.0 && e.voltage == 0.0);
        let d = b.derivative(&empty, &e);
        assert_eq!(d[0], 0.0);
        assert!((d[1] + 0.3 / (0.025 * 1300.0)).abs() < 1e-15);
    }

    #[test]
    fn energy_and_charge_bookkeeping_standalone() {
        // The cells give OCV I = P + R0 I^2 + U_1^2 / R1 + d/dt (C1 U_1^2 / 2): integrate the
        // delivered power plus the losses (trapezoidal rule) alongside the RK4 steps; with
        // the energy now in C1 it is (1 - SOE) E_full. The charge, the integral of I, is
        // (1 - SOC) 3600 Q_c.
        let mut b = pack(1.0);
        let p = 120.0;
        let h = 0.01;
        let rates = |b: &TheveninBattery| {
            let s = b.stage(&b.state());
            let e = b.operating_point(&s, p);
            (e.power_delivered + b.losses(&s, &e), e.current)
        };
        let (mut energy, mut charge) = (0.0, 0.0);
        let mut prev = rates(&b);
        let mut current_1s_before = 0.0;
        for i in 0..30_000 {
            if i == 29_900 {
                current_1s_before = prev.1;
            }
            b.integrate(p, h, 1e-3).unwrap();
            let now = rates(&b);
            energy += 0.5 * h * (prev.0 + now.0);
            charge += 0.5 * h * (prev.1 + now.1);
            prev = now;
        }
        let drawn = (1.0 - b.soe()) * b.full_energy();
        let stored = b.capacitor_energy(b.u1);
        assert!(1.0 - b.soe() > 0.4, "{}", b.soe());
        assert!(stored > 1.0, "{stored}");
        assert!(
            (energy + stored - drawn).abs() < 1e-4 * drawn,
            "{energy} + {stored} vs {drawn}"
        );
        let expected_q = (1.0 - b.soc) * 3600.0 * 1.5;
        assert!(
            (charge - expected_q).abs() < 1e-4 * expected_q,
            "{charge} vs {expected_q}"
        );
        // After 300 s (9 time constants) U_1 follows the slowly rising current I(t) with the
        // lag of a first-order filter: U_1 = R1 (I - tau dI/dt) + O(tau^2 d2I/dt2).
        let i_now = b.electrical_now(p).current;
        let di_dt = i_now - current_1s_before;
        let tau = 0.025 * 1300.0;
        let lag = 0.025 * tau * di_dt;
        assert!(lag > 1e-4, "{lag}");
        let predicted = 0.025 * i_now - lag;
        assert!(
            (b.u1 - predicted).abs() < 0.1 * lag,
            "U_1 {} vs {predicted} (lag {lag})",
            b.u1
        );
    }

    #[test]
    fn discharge_factor_scales_the_charge_drain() {
        let mut a = pack(1.0);
        let mut b = TheveninBattery::new(TheveninParams::default(), 1.5, 1.0, 1.7).unwrap();
        a.integrate(100.0, 1.0, 1e-3).unwrap();
        b.integrate(100.0, 1.0, 1e-3).unwrap();
        let ratio = (1.0 - b.soc) / (1.0 - a.soc);
        assert!((ratio - 1.7).abs() < 1e-4, "{ratio}");
        b.set_discharge_factor(0.0).unwrap_err();
        b.recharge();
        assert_eq!((b.soc, b.u1, b.soe()), (1.0, 0.0, 1.0));
    }

    #[test]
    fn depletion_step_size_independence_and_refusals() {
        let mut b = pack(1e-4);
        let s = b.integrate(200.0, 0.1, 1e-3).unwrap();
        assert!(s.depleted_now && b.soc == 0.0 && b.depleted());
        let s = b.integrate(200.0, 0.1, 1e-3).unwrap();
        assert!(s.any_limited && !s.depleted_now && s.electrical.voltage == 0.0);
        assert!(b.u1.is_finite() && b.u1 > 0.0);
        let before = b.clone();
        assert!(b.integrate(f64::NAN, 0.01, 1e-3).is_err());
        assert!(b.integrate(5.0, 0.0, 1e-3).is_err());
        assert_eq!(b, before);
        let mut x = pack(0.8);
        let mut y = x.clone();
        for _ in 0..1000 {
            x.integrate(150.0, 0.001, 1e-3).unwrap();
        }
        for _ in 0..50 {
            y.integrate(150.0, 0.02, 1e-3).unwrap();
        }
        assert_eq!(x, y);
        x.validate_state().unwrap();
    }

    #[test]
    fn validation_names_parameters() {
        let bad = |f: &dyn Fn(&mut TheveninParams)| {
            let mut p = TheveninParams::default();
            f(&mut p);
            p.validate().unwrap_err().to_string()
        };
        assert_eq!(
            bad(&|p| p.r0 = 0.0),
            "battery.thevenin.R0 must be > 0, got 0"
        );
        assert!(bad(&|p| p.r1 = -1.0).starts_with("battery.thevenin.R1"));
        assert!(bad(&|p| p.c1 = f64::NAN).starts_with("battery.thevenin.C1"));
        assert!(bad(&|p| p.ocv_table.truncate(1)).starts_with("battery.thevenin.ocv_table"));
        assert!(bad(&|p| p.ocv_table[3].0 = 0.01).contains("SOC must increase"));
        assert!(bad(&|p| p.ocv_table[3].1 = 13.0).contains("must not fall"));
        assert!(bad(&|p| p.ocv_table[0].1 = 0.0).contains("OCV finite and > 0"));
        assert!(bad(&|p| p.ocv_table.pop().map(|_| ()).unwrap()).contains("must span SOC 0 to 1"));
        let e = TheveninBattery::new(TheveninParams::default(), 0.0, 1.0, 1.0).unwrap_err();
        assert!(e.to_string().starts_with("battery.capacity"));
    }
}

//! The EPAS ECU at 1 kHz (docs/model.md §4.5): basic steering torque (power law or table, in speed),
//! the stability compensator, active return, active damping, friction and inertia
//! compensation, and the servo motor with its limits and lag. All torques here are
//! pinion-equivalent N·m unless named `motor_`.
//!
//! # Why the compensation functions act on the steering-wheel estimate
//!
//! Friction and inertia compensation are driven by the rate and acceleration of the ECU's
//! steering-wheel-angle estimate θ_s = θ_p + T_s/k_tb (pinion angle plus torsion-bar twist),
//! not by the rack's own rate. Under angle control θ_s is the imposed input-shaft angle (up to
//! the torsion-bar damping and the 0.5 ms sensor filter, which leave < 5 % of a rack oscillation
//! at 12 Hz in it), so both compensations are a feedforward of the driver's steering:
//!
//! * they add no feedback path around the rack, so they cannot create a limit cycle, at any
//!   rack friction including none: held still (ω_sw = 0) they are exactly zero, and the closed
//!   loop is the one without them;
//! * a rate-driven law on the rack velocity instead, `T_fc0·tanh(ω_p/ω_0)`, is a negative
//!   damping of slope T_fc0/ω_0 near standstill; it stays passive only with a damping
//!   c ≥ T_fc0/ω_0 (≈ 50 N·m·s/rad for 1 N·m over 0.02 rad/s), which would cost more torque
//!   than the friction it removes.
//!
//! Both scale with the BST factor `bst.gain`: they belong to the assist path, so "BST × 0" is
//! the unassisted car (the seed's Figure 11/12 sweep), and twice the BST compensates twice the
//! friction, up to the compensation's output limit (≈ 0.9 of the rack friction's pinion
//! equivalent), so the rack is never pushed harder than it resists.

use super::util::{DEG_PER_RAD, bracket, interp_clamped};
use crate::setup::{BstCurve, BstForm, EcuParams};

/// One BST curve, ready to evaluate.
#[derive(Debug, Clone)]
enum Curve {
    /// Seed eq. 5, Figure-6 reading: the rack assist force for torque T is (T/A)^(1/B).
    PowerLaw { inv_a: f64, inv_b: f64 },
    /// Seed eq. 5, total-force reading: the driver torque for a total rack force is A·F^B; the
    /// assist supplies the rest.
    PowerLawTotal { inv_a: f64, inv_b: f64 },
    /// Assist vs torsion-bar torque; extrapolated with the last slope.
    Table {
        torsion_bar_torque_nm: Vec<f64>,
        assist_nm: Vec<f64>,
    },
    /// A·max(|T| − T0, 0)^B.
    Boost { a: f64, b: f64, t0: f64 },
}

impl Curve {
    fn new(c: &BstCurve, form: BstForm) -> Self {
        match form {
            // 1/A: the tick multiplies (a division is three to four multiplications' latency).
            BstForm::PowerLaw => Curve::PowerLaw {
                inv_a: 1.0 / c.a,
                inv_b: 1.0 / c.b,
            },
            BstForm::PowerLawTotal => Curve::PowerLawTotal {
                inv_a: 1.0 / c.a,
                inv_b: 1.0 / c.b,
            },
            BstForm::Boost => Curve::Boost {
                a: c.a,
                b: c.b,
                t0: c.t0_nm,
            },
            BstForm::Table => Curve::Table {
                torsion_bar_torque_nm: c.torsion_bar_torque_nm.clone(),
                assist_nm: c.assist_nm.clone(),
            },
        }
    }

    /// Assist magnitude and its gradient d(assist)/d|T| at torque magnitude `t_abs`.
    fn assist(&self, t_abs: f64, pinion_radius_m: f64) -> (f64, f64) {
        match self {
            Curve::PowerLaw { inv_a, inv_b } => {
                if t_abs <= 0.0 {
                    return (0.0, 0.0);
                }
                // F_assist = (T/A)^(1/B); d/dT of r_p·F is (1/B)·r_p·F/T.
                let assist = pinion_radius_m * pow_positive(t_abs * inv_a, *inv_b);
                (assist, inv_b * assist / t_abs)
            }
            Curve::PowerLawTotal { inv_a, inv_b } => {
                if t_abs <= 0.0 {
                    return (0.0, 0.0);
                }
                // F_total = (T/A)^(1/B); assist = r_p·F_total − T, never negative.
                let force = pow_positive(t_abs * inv_a, *inv_b);
                let assist = pinion_radius_m * force - t_abs;
                if assist <= 0.0 {
                    (0.0, 0.0)
                } else {
                    (assist, pinion_radius_m * inv_b * force / t_abs - 1.0)
                }
            }
            Curve::Boost { a, b, t0 } => {
                let excess = t_abs - t0;
                if excess <= 0.0 {
                    (0.0, 0.0)
                } else {
                    // excess^(b−1) = excess^b / excess: one power, not two.
                    let power = pow_positive(excess, *b);
                    (a * power, a * b * power / excess)
                }
            }
            Curve::Table {
                torsion_bar_torque_nm,
                assist_nm,
            } => {
                let n = torsion_bar_torque_nm.len();
                if n < 2 {
                    return (0.0, 0.0);
                }
                let (i, w) = if t_abs >= torsion_bar_torque_nm[n - 1] {
                    (
                        n - 2,
                        (t_abs - torsion_bar_torque_nm[n - 2])
                            / (torsion_bar_torque_nm[n - 1] - torsion_bar_torque_nm[n - 2]),
                    )
                } else {
                    bracket(torsion_bar_torque_nm, t_abs)
                };
                let slope = (assist_nm[i + 1] - assist_nm[i])
                    / (torsion_bar_torque_nm[i + 1] - torsion_bar_torque_nm[i]);
                let value = assist_nm[i] + w * (assist_nm[i + 1] - assist_nm[i]);
                (value.max(0.0), slope.max(0.0))
            }
        }
    }
}

/// xʸ for x > 0 as e^(y·ln x), with the inlined exp: libm's pow was 4 % of an evaluation, the
/// power-law BST calling it once or twice a tick. The rounding of y·ln x is magnified by
/// |y·ln x|, so the relative error is about (|y·ln x| + 2) ulp: below 5e-15 where the BST works
/// (x = T/A from 1e-6 to 1e3, y up to 10), far finer than the curves, which are fits.
#[inline]
fn pow_positive(x: f64, y: f64) -> f64 {
    super::exp::exp(y * x.ln())
}

/// Assist torque magnitude of one curve alone (no speed blending, no overall gain) at
/// torsion-bar torque `t_nm`: what the GUI plots for each speed curve.
pub fn curve_assist_nm(curve: &BstCurve, form: BstForm, t_nm: f64, pinion_radius_m: f64) -> f64 {
    Curve::new(curve, form)
        .assist(t_nm.abs(), pinion_radius_m)
        .0
}

/// The velocity-dependent boost: curves at increasing speeds, blended linearly in speed.
#[derive(Debug, Clone)]
pub struct Bst {
    speeds_mps: Vec<f64>,
    curves: Vec<Curve>,
    pinion_radius_m: f64,
    gain: f64,
}

impl Bst {
    /// Builds the boost from validated parameters.
    pub fn new(params: &crate::setup::BstParams, pinion_radius_m: f64) -> Self {
        let curves = params
            .curves
            .iter()
            .map(|c| Curve::new(c, params.form))
            .collect();
        Self {
            speeds_mps: params.curves.iter().map(|c| c.speed_kph / 3.6).collect(),
            curves,
            gain: params.gain,
            pinion_radius_m,
        }
    }

    /// Signed assist torque and its gradient ∂T_bst/∂T_s at torsion-bar torque `t_nm`, speed `v`.
    pub fn evaluate(&self, t_nm: f64, speed_mps: f64) -> (f64, f64) {
        let t_abs = t_nm.abs();
        let (assist, gradient) = match self.curves.len() {
            0 => (0.0, 0.0),
            1 => self.curves[0].assist(t_abs, self.pinion_radius_m),
            _ => {
                let (i, w) = bracket(&self.speeds_mps, speed_mps);
                // At a curve's own speed only that curve counts (saves a powf per tick).
                if w <= 0.0 {
                    self.curves[i].assist(t_abs, self.pinion_radius_m)
                } else if w >= 1.0 {
                    self.curves[i + 1].assist(t_abs, self.pinion_radius_m)
                } else {
                    let (a0, g0) = self.curves[i].assist(t_abs, self.pinion_radius_m);
                    let (a1, g1) = self.curves[i + 1].assist(t_abs, self.pinion_radius_m);
                    ((1.0 - w) * a0 + w * a1, (1.0 - w) * g0 + w * g1)
                }
            }
        };
        ((self.gain * assist).copysign(t_nm), self.gain * gradient)
    }
}

/// What the ECU sees each tick.
#[derive(Debug, Clone, Copy)]
pub struct EcuInputs {
    /// Filtered torsion-bar torque T_s.
    pub torque_nm: f64,
    /// Pinion angle θ_p.
    pub pinion_angle_rad: f64,
    /// Pinion rate ω_s (from the motor position).
    pub pinion_rate_rad_s: f64,
    pub speed_mps: f64,
}

/// The individual contributions of one tick (for traces and tests).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EcuOutput {
    pub bst_nm: f64,
    pub compensator_nm: f64,
    pub damping_nm: f64,
    pub return_nm: f64,
    pub friction_comp_nm: f64,
    pub inertia_comp_nm: f64,
    /// Total requested assist, pinion-equivalent.
    pub command_nm: f64,
}

/// ECU calibration in SI, plus its filter states.
#[derive(Debug, Clone)]
pub struct Ecu {
    bst: Bst,
    /// Reciprocals of the constants the tick divides by (torsion-bar stiffness, sample time,
    /// fade torques, rate scale): it multiplies instead, a division costing three to four
    /// multiplications' latency, eight of them a tick.
    inv_torsion_bar_stiffness: f64,
    sample_rate_hz: f64,
    compensator_on: bool,
    lead_time_s: f64,
    torque_rate_gain_s: f64,
    derivative_decay: f64,
    return_gain: f64,
    return_speeds_mps: Vec<f64>,
    return_stiffness_nm_per_deg: Vec<f64>,
    return_rate_damping: f64,
    inv_return_fade_nm: f64,
    return_max_nm: f64,
    damping_gain: f64,
    damping_speeds_mps: Vec<f64>,
    damping_nms_per_rad: Vec<f64>,
    inv_damping_fade_nm: f64,
    /// BST factor × friction-compensation gain.
    friction_comp_gain: f64,
    friction_comp_speeds_mps: Vec<f64>,
    friction_comp_nm: Vec<f64>,
    inv_friction_comp_rate_scale: f64,
    inv_friction_comp_fade_nm: f64,
    friction_comp_max_nm: f64,
    sw_rate_decay: f64,
    /// BST factor × inertia-compensation gain.
    inertia_comp_gain: f64,
    inertia_comp_speeds_mps: Vec<f64>,
    inertia_comp_kgm2: Vec<f64>,
    sw_acceleration_decay: f64,
    // state
    previous_torque_nm: Option<f64>,
    torque_rate_nm_s: f64,
    /// Previous steering-wheel-angle estimate θ_s [rad] and its filtered rate.
    previous_sw_angle_rad: Option<f64>,
    sw_rate_rad_s: f64,
    previous_sw_rate_rad_s: f64,
    sw_acceleration_rad_s2: f64,
}

/// Decay factor of a first-order low-pass with time constant `tau_s` sampled every `step_s`.
fn lowpass_decay(tau_s: f64, step_s: f64) -> f64 {
    if tau_s > 0.0 {
        (-step_s / tau_s).exp()
    } else {
        0.0
    }
}

fn kph_to_mps(speeds_kph: &[f64]) -> Vec<f64> {
    speeds_kph.iter().map(|v| v / 3.6).collect()
}

impl Ecu {
    /// Builds the ECU for a given plant (pinion radius, torsion-bar stiffness) and sample time.
    pub fn new(
        p: &EcuParams,
        pinion_radius_m: f64,
        torsion_bar_stiffness_nm_per_rad: f64,
        sample_s: f64,
    ) -> Self {
        let fc = &p.friction_compensation;
        let ic = &p.inertia_compensation;
        Self {
            bst: Bst::new(&p.bst, pinion_radius_m),
            inv_torsion_bar_stiffness: 1.0 / torsion_bar_stiffness_nm_per_rad,
            sample_rate_hz: 1.0 / sample_s,
            compensator_on: p.compensator.enabled,
            lead_time_s: p.compensator.lead_time_s,
            torque_rate_gain_s: p.compensator.torque_rate_gain_s,
            derivative_decay: lowpass_decay(p.compensator.derivative_filter_s, sample_s),
            return_gain: p.active_return.gain,
            return_speeds_mps: kph_to_mps(&p.active_return.speeds_kph),
            return_stiffness_nm_per_deg: p.active_return.stiffness_nm_per_deg.clone(),
            return_rate_damping: p.active_return.rate_damping_nms_per_rad,
            inv_return_fade_nm: 1.0 / p.active_return.fade_torque_nm,
            return_max_nm: p.active_return.max_torque_nm,
            damping_gain: p.active_damping.gain,
            damping_speeds_mps: kph_to_mps(&p.active_damping.speeds_kph),
            damping_nms_per_rad: p.active_damping.damping_nms_per_rad.clone(),
            inv_damping_fade_nm: 1.0 / p.active_damping.fade_torque_nm,
            friction_comp_gain: p.bst.gain * fc.gain,
            friction_comp_speeds_mps: kph_to_mps(&fc.speeds_kph),
            friction_comp_nm: fc.torque_nm.clone(),
            inv_friction_comp_rate_scale: 1.0 / fc.rate_scale_rad_s,
            inv_friction_comp_fade_nm: 1.0 / fc.fade_torque_nm,
            friction_comp_max_nm: fc.max_torque_nm,
            sw_rate_decay: lowpass_decay(fc.rate_filter_s, sample_s),
            inertia_comp_gain: p.bst.gain * ic.gain,
            inertia_comp_speeds_mps: kph_to_mps(&ic.speeds_kph),
            inertia_comp_kgm2: ic.inertia_kgm2.clone(),
            sw_acceleration_decay: lowpass_decay(ic.acceleration_filter_s, sample_s),
            previous_torque_nm: None,
            torque_rate_nm_s: 0.0,
            previous_sw_angle_rad: None,
            sw_rate_rad_s: 0.0,
            previous_sw_rate_rad_s: 0.0,
            sw_acceleration_rad_s2: 0.0,
        }
    }

    /// The boost map (for plots and tests).
    pub fn bst(&self) -> &Bst {
        &self.bst
    }

    /// One ECU tick: the requested assist torque (pinion-equivalent).
    pub fn tick(&mut self, input: &EcuInputs) -> EcuOutput {
        let t_s = input.torque_nm;
        let (bst_nm, gradient) = self.bst.evaluate(t_s, input.speed_mps);

        // Filtered derivative of the sensed torque: the phase lead that stabilises the loop.
        let raw_rate = match self.previous_torque_nm {
            Some(prev) => (t_s - prev) * self.sample_rate_hz,
            None => 0.0,
        };
        self.previous_torque_nm = Some(t_s);
        self.torque_rate_nm_s =
            raw_rate + (self.torque_rate_nm_s - raw_rate) * self.derivative_decay;
        let compensator_nm = if self.compensator_on {
            (gradient * self.lead_time_s + self.torque_rate_gain_s) * self.torque_rate_nm_s
        } else {
            0.0
        };

        let damping = self.damping_gain
            * interp_clamped(
                &self.damping_speeds_mps,
                &self.damping_nms_per_rad,
                input.speed_mps,
            );
        let damping_fade = 1.0 / (1.0 + (t_s * self.inv_damping_fade_nm).powi(2));
        let damping_nm = -damping * input.pinion_rate_rad_s * damping_fade;

        // SWA estimate: pinion angle plus torsion-bar twist.
        let sw_angle_rad = input.pinion_angle_rad + t_s * self.inv_torsion_bar_stiffness;
        let swa_estimate_deg = sw_angle_rad * DEG_PER_RAD;
        let (friction_comp_nm, inertia_comp_nm) = self.compensation(sw_angle_rad, input);
        let return_stiffness = self.return_gain
            * interp_clamped(
                &self.return_speeds_mps,
                &self.return_stiffness_nm_per_deg,
                input.speed_mps,
            );
        let return_fade = (1.0 - t_s.abs() * self.inv_return_fade_nm).max(0.0);
        let return_nm = (-return_stiffness * swa_estimate_deg * return_fade)
            .clamp(-self.return_max_nm, self.return_max_nm)
            - self.return_rate_damping * input.pinion_rate_rad_s * return_fade;

        EcuOutput {
            bst_nm,
            compensator_nm,
            damping_nm,
            return_nm,
            friction_comp_nm,
            inertia_comp_nm,
            command_nm: bst_nm
                + compensator_nm
                + damping_nm
                + return_nm
                + friction_comp_nm
                + inertia_comp_nm,
        }
    }

    /// Friction and inertia compensation from the steering-wheel estimate (see the module
    /// docs for why not from the rack): filtered first and second differences of θ_s.
    fn compensation(&mut self, sw_angle_rad: f64, input: &EcuInputs) -> (f64, f64) {
        let raw_rate = match self.previous_sw_angle_rad {
            Some(prev) => (sw_angle_rad - prev) * self.sample_rate_hz,
            None => 0.0,
        };
        self.previous_sw_angle_rad = Some(sw_angle_rad);
        self.sw_rate_rad_s = raw_rate + (self.sw_rate_rad_s - raw_rate) * self.sw_rate_decay;
        let raw_acceleration =
            (self.sw_rate_rad_s - self.previous_sw_rate_rad_s) * self.sample_rate_hz;
        self.previous_sw_rate_rad_s = self.sw_rate_rad_s;
        self.sw_acceleration_rad_s2 = raw_acceleration
            + (self.sw_acceleration_rad_s2 - raw_acceleration) * self.sw_acceleration_decay;

        let friction_comp_nm = if self.friction_comp_gain > 0.0 {
            let t0 = (self.friction_comp_gain
                * interp_clamped(
                    &self.friction_comp_speeds_mps,
                    &self.friction_comp_nm,
                    input.speed_mps,
                ))
            .min(self.friction_comp_max_nm);
            let fade = 1.0 / (1.0 + (input.torque_nm * self.inv_friction_comp_fade_nm).powi(2));
            t0 * super::exp::tanh(self.sw_rate_rad_s * self.inv_friction_comp_rate_scale) * fade
        } else {
            0.0
        };
        let inertia_comp_nm = if self.inertia_comp_gain > 0.0 {
            self.inertia_comp_gain
                * interp_clamped(
                    &self.inertia_comp_speeds_mps,
                    &self.inertia_comp_kgm2,
                    input.speed_mps,
                )
                * self.sw_acceleration_rad_s2
        } else {
            0.0
        };
        (friction_comp_nm, inertia_comp_nm)
    }
}

/// The servo motor: torque limit with linear speed derating, first-order torque response.
#[derive(Debug, Clone)]
pub struct Motor {
    torque_limit_nm: f64,
    base_speed_rad_s: f64,
    max_speed_rad_s: f64,
    decay: f64,
    /// Delivered motor torque.
    pub torque_nm: f64,
    /// Commanded (limited) motor torque the lag follows.
    pub target_nm: f64,
}

impl Motor {
    /// A motor stepped every `step_s`.
    pub fn new(p: &crate::setup::MotorParams, step_s: f64) -> Self {
        Self {
            torque_limit_nm: p.torque_limit_nm,
            base_speed_rad_s: p.base_speed_rad_s,
            max_speed_rad_s: p.max_speed_rad_s,
            decay: if p.time_constant_s > 0.0 {
                (-step_s / p.time_constant_s).exp()
            } else {
                0.0
            },
            torque_nm: 0.0,
            target_nm: 0.0,
        }
    }

    /// Torque available at rotor speed `omega` (linear derating from base to max speed).
    pub fn limit_at(&self, omega_rad_s: f64) -> f64 {
        let w = omega_rad_s.abs();
        if w <= self.base_speed_rad_s {
            self.torque_limit_nm
        } else if w >= self.max_speed_rad_s {
            0.0
        } else {
            self.torque_limit_nm * (self.max_speed_rad_s - w)
                / (self.max_speed_rad_s - self.base_speed_rad_s)
        }
    }

    /// Latches a new command (clamped to the limit at the current rotor speed).
    pub fn command(&mut self, motor_torque_nm: f64, omega_rad_s: f64) {
        let limit = self.limit_at(omega_rad_s);
        self.target_nm = motor_torque_nm.clamp(-limit, limit);
    }

    /// Advances the torque lag by one plant step.
    pub fn step(&mut self) {
        self.torque_nm = self.target_nm + (self.torque_nm - self.target_nm) * self.decay;
    }
}

#[cfg(test)]
mod tests {
    use super::pow_positive;

    /// Against libm's pow over the BST's range and beyond: torque ratios 1e-6…1e3 and
    /// exponents 0.2…10 (1/B of B = 0.1…5, and a boost's B).
    #[test]
    fn pow_positive_is_within_its_error_bound_of_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..=900 {
            let x = 10f64.powf(-6.0 + 9.0 * f64::from(i) / 900.0) * 1.000_123;
            for j in 0..=98 {
                let y = 0.2 + 0.1 * f64::from(j);
                let exact = x.powf(y);
                let rel = ((pow_positive(x, y) - exact) / exact).abs();
                let bound = ((y * x.ln()).abs() + 3.0) * f64::EPSILON;
                assert!(
                    rel < bound,
                    "{x}^{y}: {} vs {exact} ({rel:e})",
                    pow_positive(x, y)
                );
                worst = worst.max(rel);
            }
        }
        assert!(worst > 0.0, "not libm itself");
        assert_eq!(pow_positive(1.0, 3.7), 1.0);
    }
}

//! The chassis (docs/model.md §2): planar two-track with a roll degree of freedom, quasi-static
//! longitudinal load transfer, lateral load transfer through the roll DOF, compliance and roll
//! steer, aero drag. Owns the body state and its equations of motion; the tyres are outside.

use super::util::G;
use crate::setup::VehicleParams;

/// Wheel order everywhere: front-left, front-right, rear-left, rear-right.
pub const FL: usize = 0;
pub const FR: usize = 1;
pub const RL: usize = 2;
pub const RR: usize = 3;

/// Chassis constants in SI, derived once from the preset.
#[derive(Debug, Clone)]
pub struct VehicleModel {
    pub mass_kg: f64,
    pub sprung_mass_kg: f64,
    pub wheelbase_m: f64,
    pub a_m: f64,
    pub b_m: f64,
    pub cog_height_m: f64,
    pub yaw_inertia_kgm2: f64,
    pub roll_inertia_kgm2: f64,
    /// Wheel positions (x, y) in body axes.
    pub wheel_xy_m: [(f64, f64); 4],
    pub track_front_m: f64,
    pub track_rear_m: f64,
    /// Sprung CoG height above the roll axis, h'.
    pub roll_arm_m: f64,
    pub roll_stiffness_front_nm_per_rad: f64,
    pub roll_stiffness_rear_nm_per_rad: f64,
    pub roll_damping_front_nms_per_rad: f64,
    pub roll_damping_rear_nms_per_rad: f64,
    pub roll_centre_front_m: f64,
    pub roll_centre_rear_m: f64,
    pub unsprung_front_kg: f64,
    pub unsprung_rear_kg: f64,
    pub unsprung_height_m: f64,
    /// Static wheel loads.
    pub static_load_n: [f64; 4],
    /// Compliance steer [rad/N], understeer-positive.
    pub compliance_front_rad_per_n: f64,
    pub compliance_rear_rad_per_n: f64,
    /// Roll steer [rad/rad], understeer-positive.
    pub roll_steer_front_rad_per_rad: f64,
    pub roll_steer_rear_rad_per_rad: f64,
    /// ½ρ·C_dA [kg/m]: the drag force is this × v².
    pub drag_kg_per_m: f64,
}

impl VehicleModel {
    /// Derives the SI model from validated parameters.
    pub fn new(p: &VehicleParams) -> Self {
        let a = p.cog_to_front_axle_m;
        let l = p.wheelbase_m;
        let b = l - a;
        let m = p.mass_kg;
        let mu = p.unsprung_mass_front_kg + p.unsprung_mass_rear_kg;
        let ms = m - mu;
        // Sprung CoG height from the total and unsprung heights.
        let hs = (m * p.cog_height_m - mu * p.unsprung_cog_height_m) / ms;
        let h_roll_axis = p.roll_centre_height_front_m
            + (p.roll_centre_height_rear_m - p.roll_centre_height_front_m) * a / l;
        let fz_front = m * G * b / (2.0 * l);
        let fz_rear = m * G * a / (2.0 * l);
        let deg = std::f64::consts::PI / 180.0;
        Self {
            mass_kg: m,
            sprung_mass_kg: ms,
            wheelbase_m: l,
            a_m: a,
            b_m: b,
            cog_height_m: p.cog_height_m,
            yaw_inertia_kgm2: p.yaw_inertia_kgm2,
            roll_inertia_kgm2: p.roll_inertia_kgm2,
            wheel_xy_m: [
                (a, p.track_front_m / 2.0),
                (a, -p.track_front_m / 2.0),
                (-b, p.track_rear_m / 2.0),
                (-b, -p.track_rear_m / 2.0),
            ],
            track_front_m: p.track_front_m,
            track_rear_m: p.track_rear_m,
            roll_arm_m: hs - h_roll_axis,
            roll_stiffness_front_nm_per_rad: p.roll_stiffness_front_nm_per_rad,
            roll_stiffness_rear_nm_per_rad: p.roll_stiffness_rear_nm_per_rad,
            roll_damping_front_nms_per_rad: p.roll_damping_front_nms_per_rad,
            roll_damping_rear_nms_per_rad: p.roll_damping_rear_nms_per_rad,
            roll_centre_front_m: p.roll_centre_height_front_m,
            roll_centre_rear_m: p.roll_centre_height_rear_m,
            unsprung_front_kg: p.unsprung_mass_front_kg,
            unsprung_rear_kg: p.unsprung_mass_rear_kg,
            unsprung_height_m: p.unsprung_cog_height_m,
            static_load_n: [fz_front, fz_front, fz_rear, fz_rear],
            compliance_front_rad_per_n: p.compliance_steer_front_deg_per_kn * deg / 1000.0,
            compliance_rear_rad_per_n: p.compliance_steer_rear_deg_per_kn * deg / 1000.0,
            roll_steer_front_rad_per_rad: p.roll_steer_front_deg_per_deg,
            roll_steer_rear_rad_per_rad: p.roll_steer_rear_deg_per_deg,
            drag_kg_per_m: 0.5 * p.air_density_kg_per_m3 * p.drag_area_m2,
        }
    }

    /// Wheel loads from the previous step's accelerations and roll state (docs/model.md §2.4).
    pub fn normal_loads(&self, s: &BodyState, ax: f64, ay: f64) -> [f64; 4] {
        let l = self.wheelbase_m;
        let d_long = self.mass_kg * ax * self.cog_height_m / (2.0 * l);
        let ms = self.sprung_mass_kg;
        let d_front = (self.roll_stiffness_front_nm_per_rad * s.roll_rad
            + self.roll_damping_front_nms_per_rad * s.roll_rate_rad_s
            + ms * (self.b_m / l) * self.roll_centre_front_m * ay
            + self.unsprung_front_kg * self.unsprung_height_m * ay)
            / self.track_front_m;
        let d_rear = (self.roll_stiffness_rear_nm_per_rad * s.roll_rad
            + self.roll_damping_rear_nms_per_rad * s.roll_rate_rad_s
            + ms * (self.a_m / l) * self.roll_centre_rear_m * ay
            + self.unsprung_rear_kg * self.unsprung_height_m * ay)
            / self.track_rear_m;
        let f = self.static_load_n;
        [
            (f[FL] - d_front - d_long).max(0.0),
            (f[FR] + d_front - d_long).max(0.0),
            (f[RL] - d_rear + d_long).max(0.0),
            (f[RR] + d_rear + d_long).max(0.0),
        ]
    }

    /// Accelerations from the summed body forces (docs/model.md §2.5): returns (v̇x, a_y, ṙ, φ̈).
    /// With `roll` false the roll DOF is frozen and a_y = ΣFy/m (linear reference mode).
    pub fn accelerations(&self, s: &BodyState, f: &BodyForces, roll: bool) -> Accelerations {
        let m = self.mass_kg;
        let (ay, roll_acc) = if roll {
            let ms = self.sprung_mass_kg;
            let h = self.roll_arm_m;
            let k = self.roll_stiffness_front_nm_per_rad + self.roll_stiffness_rear_nm_per_rad;
            let c = self.roll_damping_front_nms_per_rad + self.roll_damping_rear_nms_per_rad;
            // [ m, −ms h ; −ms h, Ixs + ms h² ] [ay; φ̈] = [ΣFy; (ms g h − K) φ − C φ̇]
            let a11 = m;
            let a12 = -ms * h;
            let a22 = self.roll_inertia_kgm2 + ms * h * h;
            let r1 = f.fy_n;
            let r2 = (ms * G * h - k) * s.roll_rad - c * s.roll_rate_rad_s;
            let det = a11 * a22 - a12 * a12;
            ((r1 * a22 - a12 * r2) / det, (a11 * r2 - a12 * r1) / det)
        } else {
            (f.fy_n / m, 0.0)
        };
        Accelerations {
            vx_dot_mps2: f.fx_n / m + s.yaw_rate_rad_s * s.vy_mps,
            ay_mps2: ay,
            yaw_acc_rad_s2: f.mz_nm / self.yaw_inertia_kgm2,
            roll_acc_rad_s2: roll_acc,
        }
    }

    /// Semi-implicit Euler: velocities first, then positions with the new velocities.
    pub fn integrate(&self, s: &mut BodyState, acc: &Accelerations, step_s: f64) {
        let vy_dot = acc.ay_mps2 - s.vx_mps * s.yaw_rate_rad_s;
        s.vx_mps += acc.vx_dot_mps2 * step_s;
        s.vy_mps += vy_dot * step_s;
        s.yaw_rate_rad_s += acc.yaw_acc_rad_s2 * step_s;
        s.roll_rate_rad_s += acc.roll_acc_rad_s2 * step_s;
        s.heading_rad += s.yaw_rate_rad_s * step_s;
        let (sin, cos) = super::trig::sin_cos(s.heading_rad);
        s.x_m += (s.vx_mps * cos - s.vy_mps * sin) * step_s;
        s.y_m += (s.vx_mps * sin + s.vy_mps * cos) * step_s;
        s.roll_rad += s.roll_rate_rad_s * step_s;
    }
}

/// Body state: velocities in body axes, heading, position, roll.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodyState {
    pub vx_mps: f64,
    pub vy_mps: f64,
    pub yaw_rate_rad_s: f64,
    pub heading_rad: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub roll_rad: f64,
    pub roll_rate_rad_s: f64,
}

/// Summed forces on the body in body axes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodyForces {
    pub fx_n: f64,
    pub fy_n: f64,
    pub mz_nm: f64,
}

/// Accelerations of one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Accelerations {
    pub vx_dot_mps2: f64,
    /// Lateral acceleration of the CoG, a_y = v̇y + vx·r [m/s²] (the trace's ay is in g).
    pub ay_mps2: f64,
    pub yaw_acc_rad_s2: f64,
    pub roll_acc_rad_s2: f64,
}

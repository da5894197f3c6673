//! The recorded channels: one table that gives each channel's name, in CSV order, beside the
//! value it takes from a step's [`Sample`]. The trace's header ([`CHANNELS`]) and every
//! recorded row are both read from this table, so a name and its value cannot drift apart.

use super::trace::ch;
use crate::model::trig;
use crate::model::util::{DEG_PER_RAD, G};
use crate::model::vehicle::{Accelerations, BodyState};

/// What one step knows when it records: the state at t with this step's accelerations.
pub(super) struct Sample<'a> {
    pub t_s: f64,
    pub theta_in_rad: f64,
    pub rim_torque_nm: f64,
    pub body: &'a BodyState,
    pub acc: &'a Accelerations,
    pub rack_position_m: f64,
    pub motor_torque_nm: f64,
    pub motor_speed_rad_s: f64,
    /// Motor torque to pinion-equivalent torque (efficiency × motor ratio × pinion radius).
    pub motor_scale: f64,
    pub torque_constant_nm_per_a: f64,
    pub tyre_rack_force_n: f64,
    pub road_wheel_mean_rad: f64,
}

/// A recorded channel: its name (unit in the name) and its value in a step.
struct Channel {
    name: &'static str,
    value: fn(&Sample) -> f64,
}

/// Every channel a run records, in CSV order. The first ten are the CSV contract's required
/// columns ([`ch::REQUIRED`]), which a run may keep alone.
const TABLE: [Channel; 17] = [
    Channel {
        name: ch::T_S,
        value: |s| s.t_s,
    },
    Channel {
        name: ch::SWA_DEG,
        value: |s| s.theta_in_rad * DEG_PER_RAD,
    },
    Channel {
        name: ch::SWT_NM,
        value: |s| s.rim_torque_nm,
    },
    Channel {
        name: ch::AY_G,
        value: |s| s.acc.ay_mps2 / G,
    },
    Channel {
        name: ch::YAW_RATE_DPS,
        value: |s| s.body.yaw_rate_rad_s * DEG_PER_RAD,
    },
    Channel {
        name: ch::SPEED_KPH,
        value: |s| s.body.vx_mps * 3.6,
    },
    Channel {
        name: ch::ROLL_DEG,
        value: |s| s.body.roll_rad * DEG_PER_RAD,
    },
    Channel {
        name: ch::SIDESLIP_DEG,
        // atan2(vy, |vx|) with |vx| > 0 is atan(vy/|vx|); the inlined atan saves libm's
        // atan2 call a step.
        value: |s| trig::atan(s.body.vy_mps / s.body.vx_mps.abs().max(0.1)) * DEG_PER_RAD,
    },
    Channel {
        name: ch::RACK_POS_MM,
        value: |s| s.rack_position_m * 1e3,
    },
    Channel {
        name: ch::ASSIST_TORQUE_NM,
        value: |s| s.motor_torque_nm * s.motor_scale,
    },
    Channel {
        name: ch::RIM_TORQUE_NM,
        value: |s| s.rim_torque_nm,
    },
    Channel {
        name: ch::MOTOR_TORQUE_NM,
        value: |s| s.motor_torque_nm,
    },
    Channel {
        name: ch::MOTOR_SPEED_RAD_S,
        value: |s| s.motor_speed_rad_s,
    },
    Channel {
        name: ch::MOTOR_CURRENT_A,
        value: |s| s.motor_torque_nm / s.torque_constant_nm_per_a,
    },
    Channel {
        name: ch::RACK_FORCE_N,
        value: |s| s.tyre_rack_force_n,
    },
    Channel {
        name: ch::LATERAL_POSITION_M,
        value: |s| s.body.y_m,
    },
    Channel {
        name: ch::ROAD_WHEEL_ANGLE_DEG,
        value: |s| s.road_wheel_mean_rad * DEG_PER_RAD,
    },
];

/// The channels every run records, in CSV order: the names of the table.
pub const CHANNELS: [&str; TABLE.len()] = {
    let mut names = [""; TABLE.len()];
    let mut i = 0;
    while i < TABLE.len() {
        names[i] = TABLE[i].name;
        i += 1;
    }
    names
};

/// One recorded row, in [`CHANNELS`] order.
pub(super) type Row = [f64; TABLE.len()];

/// The row of a step: each channel's value, read from the table.
#[inline]
pub(super) fn row(sample: &Sample) -> Row {
    std::array::from_fn(|i| (TABLE[i].value)(sample))
}

//! The fixed-step engine (docs/model.md §6): advances chassis, tyres, steering, ECU and motor under
//! an imposed input-shaft angle, in the order of docs/model.md §6.1, and records a `Trace`. The prepared
//! `Model` is immutable and shared by all cases; each run owns its state.

use std::path::Path;

use super::cancel::Cancel;
use super::trace::{Trace, ch};
use crate::model::ecu::{Ecu, EcuInputs, Motor};
use crate::model::lanes::{F2, Pair, Real};
use crate::model::steering::{RackState, SteeringGeometry};
use crate::model::trig;
use crate::model::tyre::MfTyre;
use crate::model::util::{DEG_PER_RAD, G};
use crate::model::vehicle::{Accelerations, BodyForces, BodyState, FL, FR, RL, RR, VehicleModel};
use crate::setup::limits::{MAX_RUN_S, MAX_TRACE_BYTES, within};
use crate::setup::{
    ColumnParams, EcuParams, MfCoefficients, ModelOptions, Setup, SpeedControllerParams,
    SteeringModel, TyreForceModel, TyreOffsets, TyreSource,
};

/// Why a model could not be built from a setup.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("tyres.{axle}: {message}")]
    Tyre { axle: &'static str, message: String },
    #[error("options.step_s = {0}: must divide the 1 ms ECU period")]
    Step(f64),
}

/// Why a run stopped without a trace.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("simulation diverged at t = {t_s:.3} s: {state} = {value:.4e} ({why})")]
    Diverged {
        t_s: f64,
        state: &'static str,
        value: f64,
        why: &'static str,
    },
    #[error("simulation cancelled")]
    Cancelled,
    /// Refused before anything was allocated: the run would outlast the limit or its trace
    /// would not fit the memory cap.
    #[error(
        "run refused: {duration_s:.4e} s of simulated time ({trace_bytes:.3e} bytes of trace); \
         allowed: at most {max_s} s and {max_bytes} bytes"
    )]
    TooLong {
        duration_s: f64,
        trace_bytes: f64,
        max_s: f64,
        max_bytes: u64,
    },
}

/// The steering-wheel angle the robot imposes, possibly reacting to the car (ramp stop rule).
pub trait SteerInput {
    /// Angle [rad] and rate [rad/s] at time `t_s`, given what the car did in the last step.
    fn sample(&mut self, t_s: f64, feedback: &Feedback) -> (f64, f64);
    /// True once the manoeuvre is complete at `t_s`.
    fn finished(&self, t_s: f64) -> bool;
    /// Upper bound of the run length (for pre-allocating the trace).
    fn max_duration_s(&self) -> f64;
    /// Until when the input is straight ahead for sure: `sample` returns exactly (0, 0), and
    /// changes nothing in the input, for every t ≤ this. A run may then start from a shared
    /// settle ([`SettledStart`]) instead of sampling those steps. The default claims nothing.
    fn straight_until_s(&self) -> f64 {
        f64::NEG_INFINITY
    }
}

/// What the input may react to.
#[derive(Debug, Clone, Copy, Default)]
pub struct Feedback {
    pub ay_g: f64,
}

/// How the longitudinal speed is controlled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpeedMode {
    /// PI speed controller holding the initial speed throughout.
    Hold,
    /// Hold until `t_s`, then release the throttle (FMVSS 126: coast from the start of steer).
    CoastFrom { t_s: f64 },
}

/// What loads the rack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RackLoad {
    /// The car: kingpin moments from the front tyres.
    Vehicle,
    /// Steering bench (docs/model.md §9.3): a linear spring F = −k·x at the rack, no car.
    Spring { stiffness_n_per_m: f64 },
}

/// One run's conditions.
#[derive(Debug, Clone)]
pub struct RunSpec {
    pub speed_kph: f64,
    pub speed_mode: SpeedMode,
    pub rack_load: RackLoad,
    /// False turns the ECU off (manual steering through the same hardware).
    pub assist: bool,
    pub cancel: Option<Cancel>,
    /// Trace sample interval for this run, instead of the model's `record_interval_s`
    /// (rounded to a whole number of steps, at least one).
    pub record_interval_s: Option<f64>,
    /// Which channels the trace keeps.
    pub channels: Channels,
}

/// Which channels a run records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Channels {
    /// Every channel of [`CHANNELS`]: what the GUI plots and the exports write.
    #[default]
    All,
    /// The CSV contract's required columns, [`ch::REQUIRED`] (the first ten of [`CHANNELS`]):
    /// all that the metrics and the smoothness check read, since they run unchanged on
    /// measured data. For an evaluation whose traces nobody keeps (a study's, a batch's): ten
    /// columns instead of seventeen, so fewer pages to fault in and fewer values to store.
    Required,
}

impl Channels {
    /// The recorded names, a prefix of [`CHANNELS`].
    pub fn names(self) -> &'static [&'static str] {
        match self {
            Channels::All => &CHANNELS,
            Channels::Required => &CHANNELS[..ch::REQUIRED.len()],
        }
    }
}

impl RunSpec {
    /// Constant speed, car on the rack, ECU on.
    pub fn at_speed(speed_kph: f64) -> Self {
        Self {
            speed_kph,
            speed_mode: SpeedMode::Hold,
            rack_load: RackLoad::Vehicle,
            assist: true,
            cancel: None,
            record_interval_s: None,
            channels: Channels::All,
        }
    }
}

/// A tyre as the engine uses it.
#[derive(Debug, Clone)]
struct AxleTyre {
    mf: MfTyre,
    rolling_resistance: f64,
    vx_low_mps: f64,
}

/// Everything derived from a setup that does not change during a run.
#[derive(Debug, Clone)]
pub struct Model {
    pub vehicle: VehicleModel,
    pub steering: SteeringGeometry,
    ecu_params: EcuParams,
    column: ColumnParams,
    speed_controller: SpeedControllerParams,
    options: ModelOptions,
    tyres: [AxleTyre; 2],
    /// Linear-mode cornering stiffness per wheel at the static load (N/rad, ISO sign).
    linear_stiffness: [f64; 4],
    torque_sensor_filter_s: f64,
    ecu_substeps: usize,
}

fn axle_tyre(
    source: &TyreSource,
    offsets: TyreOffsets,
    base_dir: Option<&Path>,
    axle: &'static str,
) -> Result<AxleTyre, ModelError> {
    let mut coefficients: MfCoefficients = match source {
        TyreSource::Coefficients(c) => (**c).clone(),
        TyreSource::TirFile(path) => {
            let resolved = match base_dir {
                Some(dir) => dir.join(path),
                None => Path::new(path).to_path_buf(),
            };
            crate::setup::tir::load_tir(&resolved).map_err(|e| ModelError::Tyre {
                axle,
                message: e.to_string(),
            })?
        }
    };
    if offsets == TyreOffsets::Zeroed {
        coefficients.zero_offsets();
    }
    let mf = MfTyre::new(&coefficients).map_err(|e| ModelError::Tyre {
        axle,
        message: e.to_string(),
    })?;
    Ok(AxleTyre {
        mf,
        rolling_resistance: coefficients.qsy1,
        vx_low_mps: coefficients.vxlow.max(0.1),
    })
}

/// The ECU's sample period [s] (docs/model.md §4.5: 1 kHz, zero-order hold). The plant step must
/// divide it into whole substeps.
pub const ECU_PERIOD_S: f64 = 1e-3;

impl Model {
    /// Prepares a validated setup. `base_dir` resolves relative `.tir` paths.
    pub fn new(setup: &Setup, base_dir: Option<&Path>) -> Result<Self, ModelError> {
        let options = setup.options.clone();
        let ratio = ECU_PERIOD_S / options.step_s;
        let ecu_substeps = ratio.round() as usize;
        if !(ratio.is_finite() && ecu_substeps >= 1 && (ratio - ecu_substeps as f64).abs() < 1e-6) {
            return Err(ModelError::Step(options.step_s));
        }
        let front = axle_tyre(&setup.tyres.front, setup.tyres.offsets, base_dir, "front")?;
        let rear = axle_tyre(&setup.tyres.rear, setup.tyres.offsets, base_dir, "rear")?;
        let vehicle = VehicleModel::new(&setup.vehicle);
        let linear_stiffness = [
            front.mf.cornering_stiffness(vehicle.static_load_n[FL]),
            front.mf.cornering_stiffness(vehicle.static_load_n[FR]),
            rear.mf.cornering_stiffness(vehicle.static_load_n[RL]),
            rear.mf.cornering_stiffness(vehicle.static_load_n[RR]),
        ];
        Ok(Self {
            vehicle,
            steering: SteeringGeometry::new(&setup.steering),
            ecu_params: setup.ecu.clone(),
            column: setup.steering.column.clone(),
            speed_controller: setup.vehicle.speed_controller.clone(),
            torque_sensor_filter_s: setup.ecu.torque_sensor_filter_s,
            options,
            tyres: [front, rear],
            linear_stiffness,
            ecu_substeps,
        })
    }

    /// The model switches in force.
    pub fn options(&self) -> &ModelOptions {
        &self.options
    }

    /// Cornering stiffness of each wheel at its static load [N/rad] (ISO sign, negative).
    pub fn static_cornering_stiffness(&self) -> [f64; 4] {
        self.linear_stiffness
    }

    /// A fresh ECU for this model (for plots of the boost curves and tests).
    pub fn ecu(&self) -> Ecu {
        Ecu::new(
            &self.ecu_params,
            self.steering.pinion_radius_m,
            self.steering.torsion_bar_stiffness_nm_per_rad,
            ECU_PERIOD_S,
        )
    }
}

/// The channels every run records, in CSV order.
pub const CHANNELS: [&str; 17] = [
    ch::T_S,
    ch::SWA_DEG,
    ch::SWT_NM,
    ch::AY_G,
    ch::YAW_RATE_DPS,
    ch::SPEED_KPH,
    ch::ROLL_DEG,
    ch::SIDESLIP_DEG,
    ch::RACK_POS_MM,
    ch::ASSIST_TORQUE_NM,
    ch::RIM_TORQUE_NM,
    ch::MOTOR_TORQUE_NM,
    ch::MOTOR_SPEED_RAD_S,
    ch::MOTOR_CURRENT_A,
    ch::RACK_FORCE_N,
    ch::LATERAL_POSITION_M,
    ch::ROAD_WHEEL_ANGLE_DEG,
];

/// Largest torsion-bar torque a run may reach before it counts as diverged: far above any
/// steering robot's capability (FMVSS S6.3.5 asks for 40–60 N·m).
const MAX_SWT_NM: f64 = 200.0;
/// Rack travel beyond which the state is a runaway (real racks stop near ±80 mm).
const MAX_RACK_M: f64 = 0.25;
/// Yaw rate beyond which the state is a runaway (a spinning car stays well below 20 rad/s).
const MAX_YAW_RATE_RAD_S: f64 = 20.0;

/// One recorded row, in `CHANNELS` order.
type Row = [f64; CHANNELS.len()];

/// Everything a run carries from one step to the next.
#[derive(Debug, Clone)]
struct RunState {
    body: BodyState,
    rack: RackState,
    ecu: Ecu,
    motor: Motor,
    speed_integral: f64,
    tan_alpha: [f64; 4],
    fy_prev: [f64; 4],
    acc: Accelerations,
    sensed_torque: f64,
    delayed_command: f64,
    prev_input_rate: f64,
    feedback: Feedback,
}

/// A run advanced straight ahead through its settle: the state before step `steps` and every
/// step's row up to it. Cases at one speed share the settle (most of them start with 3 s of
/// straight driving), so the plan simulates it once per speed and each case continues from
/// here; the continued run is bit-identical to one simulated from rest, because the state at a
/// step depends only on the inputs before it, and those were all zero.
#[derive(Debug, Clone)]
pub struct SettledStart<'m> {
    /// The model it was made with: a start is only valid for that model, and the borrow keeps
    /// the model from changing (or being dropped and its address reused) while the start lives.
    model: &'m Model,
    speed_kph: f64,
    rack_load: RackLoad,
    assist: bool,
    steps: usize,
    state: RunState,
    rows: Vec<Row>,
}

impl SettledStart<'_> {
    /// Steps simulated before the continuation starts.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Whether `run` with `input` would continue from this start in [`simulate_from`] (and not
    /// run from rest).
    pub fn applies_to(&self, model: &Model, run: &RunSpec, input: &dyn SteerInput) -> bool {
        start_applies(self, model, run, input)
    }

    /// The speed it was settled at [km/h].
    pub fn speed_kph(&self) -> f64 {
        self.speed_kph
    }
}

/// The number of leading steps k (at t = k·h) during which a run is straight ahead and at
/// held speed: t ≤ `straight_until_s` and, when it coasts, t < `coast_from_s`.
pub fn settle_steps(step_s: f64, straight_until_s: f64, coast_from_s: Option<f64>) -> usize {
    if !(step_s > 0.0 && straight_until_s.is_finite()) || straight_until_s < 0.0 {
        return 0;
    }
    let fits = |k: usize| {
        let t = k as f64 * step_s;
        t <= straight_until_s && coast_from_s.is_none_or(|t_s| t < t_s)
    };
    let steps = (straight_until_s / step_s).floor();
    // A run is at most MAX_RUN_S long and a step at least 1 µs (validated), so no run has a
    // billion steps; beyond that the count is meaningless and would overflow below.
    if steps >= 1e9 {
        return 0;
    }
    // The first guess is within a step of the answer; the loops settle the rounding of k·h.
    let mut n = steps as usize + 1;
    while n > 0 && !fits(n - 1) {
        n -= 1;
    }
    while fits(n) {
        n += 1;
    }
    n
}

/// The input during a settle: straight ahead.
struct Straight;

impl SteerInput for Straight {
    fn sample(&mut self, _: f64, _: &Feedback) -> (f64, f64) {
        (0.0, 0.0)
    }
    fn finished(&self, _: f64) -> bool {
        false
    }
    fn max_duration_s(&self) -> f64 {
        0.0
    }
    fn straight_until_s(&self) -> f64 {
        f64::INFINITY
    }
}

/// A run longer than the limits is a refusal, checked before its trace is allocated.
fn check_size(duration_s: f64, trace_bytes: f64) -> Result<(), SimError> {
    if within(duration_s, 0.0, MAX_RUN_S) && within(trace_bytes, 0.0, MAX_TRACE_BYTES as f64) {
        Ok(())
    } else {
        Err(SimError::TooLong {
            duration_s,
            trace_bytes,
            max_s: MAX_RUN_S,
            max_bytes: MAX_TRACE_BYTES,
        })
    }
}

/// Simulates the first `steps` steps of `run` straight ahead at held speed, for runs of the same
/// model, speed, rack load and assist to continue from with [`simulate_from`].
pub fn settle<'m>(
    model: &'m Model,
    run: &RunSpec,
    steps: usize,
) -> Result<SettledStart<'m>, SimError> {
    let duration_s = steps as f64 * model.options.step_s;
    let trace_bytes = (steps * std::mem::size_of::<Row>()) as f64;
    check_size(duration_s, trace_bytes)?;
    let held = RunSpec {
        speed_mode: SpeedMode::Hold,
        ..run.clone()
    };
    let stepper = Stepper::new(model, &held);
    let mut state = stepper.initial_state();
    let mut rows = Vec::with_capacity(steps);
    stepper.advance(&mut state, &mut Straight, 0, Some(steps), 1, &mut |row| {
        rows.push(*row)
    })?;
    Ok(SettledStart {
        model,
        speed_kph: run.speed_kph,
        rack_load: run.rack_load,
        assist: run.assist,
        steps,
        state,
        rows,
    })
}

/// Runs one manoeuvre and records every `record_interval_s`.
pub fn simulate(
    model: &Model,
    run: &RunSpec,
    input: &mut dyn SteerInput,
) -> Result<Trace, SimError> {
    simulate_from(model, run, input, None)
}

/// [`simulate`], continuing from a settled start where it applies (same model, speed, rack load
/// and assist, and `input` straight ahead and the speed held for all of the start's steps);
/// otherwise from rest. Either way the trace is the same, bit for bit.
pub fn simulate_from(
    model: &Model,
    run: &RunSpec,
    input: &mut dyn SteerInput,
    start: Option<&SettledStart<'_>>,
) -> Result<Trace, SimError> {
    let h = model.options.step_s;
    let interval = run
        .record_interval_s
        .unwrap_or(model.options.record_interval_s);
    let record_every = ((interval / h).round() as usize).max(1);
    // Sized before allocation: a user's 1e7 s hold must be a refusal, not an allocator abort.
    let duration_s = input.max_duration_s();
    let samples = (duration_s / (h * record_every as f64)).ceil() + 4.0;
    let names = run.channels.names();
    let trace_bytes = samples * (names.len() * std::mem::size_of::<f64>()) as f64;
    check_size(duration_s, trace_bytes)?;
    let capacity = samples as usize;
    let mut trace = Trace::with_channels(names, capacity);
    // The trace keeps the first `names.len()` values of each row.
    let mut record = |row: &Row| trace.push_row(row);

    let stepper = Stepper::new(model, run);
    let start = start.filter(|s| start_applies(s, model, run, input));
    let (mut state, first_step) = match start {
        Some(s) => {
            for row in s.rows.iter().step_by(record_every) {
                record(row);
            }
            (s.state.clone(), s.steps)
        }
        None => (stepper.initial_state(), 0),
    };
    stepper.advance(
        &mut state,
        input,
        first_step,
        None,
        record_every,
        &mut record,
    )?;
    Ok(trace)
}

/// Whether `run` with `input` may continue from `start` (see [`simulate_from`]).
fn start_applies(
    start: &SettledStart<'_>,
    model: &Model,
    run: &RunSpec,
    input: &dyn SteerInput,
) -> bool {
    let h = model.options.step_s;
    let coast_from_s = match run.speed_mode {
        SpeedMode::Hold => None,
        SpeedMode::CoastFrom { t_s } => Some(t_s),
    };
    std::ptr::eq(start.model, model)
        && start.speed_kph.to_bits() == run.speed_kph.to_bits()
        && start.rack_load == run.rack_load
        && start.assist == run.assist
        && start.steps <= settle_steps(h, input.straight_until_s(), coast_from_s)
        && (0..start.steps).all(|k| !input.finished(k as f64 * h))
}

/// The constants of one run, and the step that advances its state (docs/model.md §6.1).
struct Stepper<'a> {
    model: &'a Model,
    run: &'a RunSpec,
    h: f64,
    rigid: bool,
    linear_tyres: bool,
    on_car: bool,
    target_speed: f64,
    motor_scale: f64,
    torque_constant: f64,
    sensor_decay: f64,
}

impl<'a> Stepper<'a> {
    fn new(model: &'a Model, run: &'a RunSpec) -> Self {
        let geo = &model.steering;
        Self {
            model,
            run,
            h: model.options.step_s,
            rigid: model.options.steering_model == SteeringModel::Rigid,
            linear_tyres: model.options.tyre_model == TyreForceModel::Linear,
            on_car: run.rack_load == RackLoad::Vehicle,
            target_speed: run.speed_kph / 3.6,
            motor_scale: geo.assist_efficiency * geo.motor_ratio_rad_per_m * geo.pinion_radius_m,
            torque_constant: model.ecu_params.motor.torque_constant_nm_per_a,
            sensor_decay: if model.torque_sensor_filter_s > 0.0 {
                (-model.options.step_s / model.torque_sensor_filter_s).exp()
            } else {
                0.0
            },
        }
    }

    /// The car at rest in the lateral sense: straight ahead at the target speed.
    fn initial_state(&self) -> RunState {
        let model = self.model;
        let geo = &model.steering;
        let veh = &model.vehicle;
        let target_speed = self.target_speed;
        // Speed controller: integral pre-loaded with the steady resistance at the target speed.
        let sc = &model.speed_controller;
        let resistance = veh.drag_kg_per_m * target_speed * target_speed
            + veh
                .static_load_n
                .iter()
                .enumerate()
                .map(|(i, fz)| fz * model.tyres[i / 2].rolling_resistance)
                .sum::<f64>();
        RunState {
            body: BodyState {
                vx_mps: target_speed,
                ..BodyState::default()
            },
            rack: RackState::default(),
            ecu: Ecu::new(
                &model.ecu_params,
                geo.pinion_radius_m,
                geo.torsion_bar_stiffness_nm_per_rad,
                ECU_PERIOD_S,
            ),
            motor: Motor::new(&model.ecu_params.motor, self.h),
            speed_integral: if sc.ki_n_per_m > 0.0 {
                resistance / sc.ki_n_per_m
            } else {
                0.0
            },
            tan_alpha: [0.0; 4],
            fy_prev: [0.0; 4],
            acc: Accelerations::default(),
            sensed_torque: 0.0,
            delayed_command: 0.0,
            prev_input_rate: 0.0,
            feedback: Feedback::default(),
        }
    }

    /// Advances `state` from step `first_step` until the input is finished (or before step
    /// `until`), handing every `record_every`-th step's row to `record`.
    fn advance(
        &self,
        state: &mut RunState,
        input: &mut dyn SteerInput,
        first_step: usize,
        until: Option<usize>,
        record_every: usize,
        record: &mut dyn FnMut(&Row),
    ) -> Result<(), SimError> {
        let model = self.model;
        let run = self.run;
        let h = self.h;
        let geo = &model.steering;
        let veh = &model.vehicle;
        let sc = &model.speed_controller;
        let (rigid, linear_tyres, on_car) = (self.rigid, self.linear_tyres, self.on_car);
        let (target_speed, motor_scale) = (self.target_speed, self.motor_scale);
        let (torque_constant, sensor_decay) = (self.torque_constant, self.sensor_decay);
        let RunState {
            body,
            rack,
            ecu,
            motor,
            speed_integral,
            tan_alpha,
            fy_prev,
            acc,
            sensed_torque,
            delayed_command,
            prev_input_rate,
            feedback,
        } = state;

        let mut step = first_step;
        loop {
            let t = step as f64 * h;
            if until.is_some_and(|n| step >= n) || input.finished(t) {
                break;
            }
            if step.is_multiple_of(1000) && run.cancel.as_ref().is_some_and(Cancel::is_cancelled) {
                return Err(SimError::Cancelled);
            }
            let (theta_in, theta_in_rate) = input.sample(t, feedback);
            let theta_in_acc = if step == 0 {
                0.0
            } else {
                (theta_in_rate - *prev_input_rate) / h
            };
            *prev_input_rate = theta_in_rate;
            // 1. Torsion bar and torque sensor.
            let torsion_bar_nm = if rigid {
                0.0
            } else {
                geo.torsion_bar_torque(theta_in, theta_in_rate, rack)
            };
            *sensed_torque = torsion_bar_nm + (*sensed_torque - torsion_bar_nm) * sensor_decay;

            // 2. ECU tick: the motor receives the previous tick's command (one-sample delay).
            let motor_speed = rack.velocity_mps * geo.motor_ratio_rad_per_m;
            if !rigid && run.assist && step.is_multiple_of(model.ecu_substeps) {
                motor.command(*delayed_command, motor_speed);
                let out = ecu.tick(&EcuInputs {
                    torque_nm: *sensed_torque,
                    pinion_angle_rad: geo.pinion_angle_rad(rack),
                    pinion_rate_rad_s: geo.pinion_rate_rad_s(rack),
                    speed_mps: body.vx_mps,
                });
                *delayed_command = out.command_nm / motor_scale;
            }
            motor.step();
            let assist_force = geo.assist_efficiency * geo.motor_ratio_rad_per_m * motor.torque_nm;

            // 3–4. Loads, wheel steer, tyres.
            let rack_steer = if rigid {
                theta_in / geo.overall_ratio
            } else {
                geo.rack_steer_rad(rack)
            };
            let mut tyre_rack_force = 0.0;
            let mut road_wheel_mean = rack_steer;
            if on_car {
                let loads = if model.options.load_transfer {
                    veh.normal_loads(body, acc.vx_dot_mps2, acc.ay_mps2)
                } else {
                    veh.static_load_n
                };
                let (comp_f, comp_r, roll_f, roll_r) = if model.options.compliance_steer {
                    (
                        veh.compliance_front_rad_per_n,
                        veh.compliance_rear_rad_per_n,
                        veh.roll_steer_front_rad_per_rad,
                        veh.roll_steer_rear_rad_per_rad,
                    )
                } else {
                    (0.0, 0.0, 0.0, 0.0)
                };
                let steer = [
                    rack_steer - comp_f * fy_prev[FL] - roll_f * body.roll_rad,
                    rack_steer - comp_f * fy_prev[FR] - roll_f * body.roll_rad,
                    comp_r * fy_prev[RL] + roll_r * body.roll_rad,
                    comp_r * fy_prev[RR] + roll_r * body.roll_rad,
                ];
                road_wheel_mean = 0.5 * (steer[FL] + steer[FR]);

                // Drive force on the front axle (FWD); none while coasting.
                let coasting = matches!(run.speed_mode, SpeedMode::CoastFrom { t_s } if t >= t_s);
                let drive = if coasting {
                    0.0
                } else {
                    let err = target_speed - body.vx_mps;
                    *speed_integral += err * h;
                    (sc.kp_n_per_mps * err + sc.ki_n_per_m * *speed_integral)
                        .clamp(-sc.max_force_n, sc.max_force_n)
                };

                // Three passes over the wheels. The first two take an axle's two wheels in the
                // two lanes of one instruction (`model::lanes`, bit for bit the single-wheel
                // arithmetic): kinematics and slip lag; the four tyres' forces, the axles side
                // by side (`tyre::forces_pairs`: their serial chains overlap). The third sums
                // the forces one wheel at a time, in wheel order, so the sums are the scalar
                // code's.
                let mut cd = [0.0; 4];
                let mut sd = [0.0; 4];
                let mut vcx = [0.0; 4];
                let mut slip = [0.0; 4];
                for (axle_index, axle) in model.tyres.iter().enumerate() {
                    let wheels = [2 * axle_index, 2 * axle_index + 1];
                    let lanes = |per_wheel: &[f64; 4]| F2::new(wheels.map(|i| per_wheel[i]));
                    let x_i = F2::new(wheels.map(|i| veh.wheel_xy_m[i].0));
                    let y_i = F2::new(wheels.map(|i| veh.wheel_xy_m[i].1));
                    let vx_i = F2::splat(body.vx_mps) - y_i * body.yaw_rate_rad_s;
                    let vy_i = F2::splat(body.vy_mps) + x_i * body.yaw_rate_rad_s;
                    let steer_i = lanes(&steer);
                    let (sd_i, cd_i) = (trig::sin_lanes(steer_i), trig::cos_lanes(steer_i));
                    let vcx_i = vx_i * cd_i + vy_i * sd_i;
                    let vcy = -vx_i * sd_i + vy_i * cd_i;
                    let tan_kin = vcy / vcx_i.abs().max_const(axle.vx_low_mps);
                    // The force at t comes from the relaxed slip at t; the lag then advances it
                    // with the exact exponential for the step's kinematic slip. Using the state
                    // before its update keeps the scheme consistent with the rest of the
                    // semi-implicit step, and it converges (the on-centre torque moves 0.15 %
                    // from h = 1 to 0.5 ms, against 1 % when the updated slip was used).
                    // The slip the forces use, and tan α′ for the next step (unchanged without
                    // relaxation).
                    let (slip_i, tan_alpha_next) = if model.options.relaxation {
                        let sigma = axle
                            .mf
                            .relaxation_length_lanes(lanes(&loads))
                            .max_const(1e-3);
                        let relaxed = lanes(tan_alpha);
                        let next = crate::model::tyre::relax_tan_alpha_lanes(
                            relaxed,
                            tan_kin,
                            vcx_i.abs(),
                            sigma,
                            h,
                        );
                        (relaxed, next)
                    } else {
                        (tan_kin, lanes(tan_alpha))
                    };
                    let per_lane = [sd_i, cd_i, vcx_i, slip_i, tan_alpha_next].map(F2::to_array);
                    for (lane, &i) in wheels.iter().enumerate() {
                        [sd[i], cd[i], vcx[i], slip[i], tan_alpha[i]] = per_lane.map(|v| v[lane]);
                    }
                }
                let forces: [(f64, f64); 4] = if linear_tyres {
                    std::array::from_fn(|i| (model.linear_stiffness[i] * slip[i], 0.0))
                } else {
                    // Each axle's two wheels in the two lanes of one instruction.
                    let (front, rear) = (&model.tyres[0].mf, &model.tyres[1].mf);
                    let [[fl, fr], [rl, rr]] = crate::model::tyre::forces_pairs(
                        [front, rear],
                        [[loads[FL], loads[FR]], [loads[RL], loads[RR]]],
                        [[slip[FL], slip[FR]], [slip[RL], slip[RR]]],
                    );
                    [fl, fr, rl, rr].map(|f| (f.fy_n, f.mz_nm))
                };

                let mut sum_fx = -veh.drag_kg_per_m * body.vx_mps * body.vx_mps.abs();
                let mut sum_fy = 0.0;
                let mut sum_mz = 0.0;
                for i in 0..4 {
                    let axle = &model.tyres[i / 2];
                    let (x_i, y_i) = veh.wheel_xy_m[i];
                    let fz = loads[i];
                    let (fy, mz) = forces[i];
                    let fx = if i < 2 { 0.5 * drive } else { 0.0 }
                        - axle.rolling_resistance * fz * vcx[i].signum();
                    fy_prev[i] = fy;
                    let fxb = fx * cd[i] - fy * sd[i];
                    let fyb = fx * sd[i] + fy * cd[i];
                    sum_fx += fxb;
                    sum_fy += fyb;
                    sum_mz += x_i * fyb - y_i * fxb + mz;
                    if i < 2 {
                        let side = if i == FL { 1.0 } else { -1.0 };
                        tyre_rack_force += geo.kingpin_moment(side, fy, mz, fx, fz, steer[i]);
                    }
                }
                tyre_rack_force = geo.rack_force_of_kingpin_moment_n(tyre_rack_force);
                let body_forces = BodyForces {
                    fx_n: sum_fx,
                    fy_n: sum_fy,
                    mz_nm: sum_mz,
                };
                *acc = veh.accelerations(body, &body_forces, model.options.load_transfer);
            } else if let RackLoad::Spring { stiffness_n_per_m } = run.rack_load {
                tyre_rack_force = -stiffness_n_per_m * rack.position_m;
            }

            // Record the state at t with this step's accelerations.
            if step.is_multiple_of(record_every) {
                let column = &model.column;
                let rim_nm = if column.enabled {
                    torsion_bar_nm
                        + column.steering_wheel_inertia_kgm2 * theta_in_acc
                        + column.friction_nm
                            * crate::model::exp::tanh(
                                theta_in_rate / column.friction_velocity_rad_s,
                            )
                        + column.damping_nms_per_rad * theta_in_rate
                } else {
                    torsion_bar_nm
                };
                let values = [
                    t,
                    theta_in * DEG_PER_RAD,
                    rim_nm,
                    acc.ay_mps2 / G,
                    body.yaw_rate_rad_s * DEG_PER_RAD,
                    body.vx_mps * 3.6,
                    body.roll_rad * DEG_PER_RAD,
                    // atan2(vy, |vx|) with |vx| > 0 is atan(vy/|vx|); the inlined atan saves
                    // libm's atan2 call a step.
                    trig::atan(body.vy_mps / body.vx_mps.abs().max(0.1)) * DEG_PER_RAD,
                    rack.position_m * 1e3,
                    motor.torque_nm * motor_scale,
                    rim_nm,
                    motor.torque_nm,
                    motor_speed,
                    motor.torque_nm / torque_constant,
                    tyre_rack_force,
                    body.y_m,
                    road_wheel_mean * DEG_PER_RAD,
                ];
                record(&values);
            }
            feedback.ay_g = acc.ay_mps2 / G;

            // 5–6. Rack and body, semi-implicit Euler.
            if !rigid {
                geo.step_rack(rack, torsion_bar_nm, assist_force, tyre_rack_force, h);
            }
            if on_car {
                veh.integrate(body, acc, h);
            }

            check_state(t, body, rack, torsion_bar_nm)?;
            step += 1;
        }
        Ok(())
    }
}

fn check_state(t_s: f64, body: &BodyState, rack: &RackState, swt_nm: f64) -> Result<(), SimError> {
    let checks: [(&'static str, f64, f64); 6] = [
        ("swt_nm", swt_nm, MAX_SWT_NM),
        ("rack_position_m", rack.position_m, MAX_RACK_M),
        ("rack_velocity_mps", rack.velocity_mps, 10.0),
        ("yaw_rate_rad_s", body.yaw_rate_rad_s, MAX_YAW_RATE_RAD_S),
        ("vx_mps", body.vx_mps, 150.0),
        ("roll_rad", body.roll_rad, 0.5),
    ];
    for (state, value, limit) in checks {
        if !value.is_finite() {
            return Err(SimError::Diverged {
                t_s,
                state,
                value,
                why: "not a finite number",
            });
        }
        if value.abs() > limit {
            return Err(SimError::Diverged {
                t_s,
                state,
                value,
                why: "runaway beyond the physical range",
            });
        }
    }
    Ok(())
}

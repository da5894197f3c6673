//! Steering-wheel-angle generators with analytic rates: hold (smoothed step), ramp steer with
//! its stop rule, on-centre weave with fade-in, log frequency sweep with Tukey taper, and sine
//! with dwell (FMVSS 126 S7.9). Angles are in radians inside, sign per ISO 8855 (left > 0).

use std::f64::consts::PI;

use crate::model::{exp, trig};
use crate::sim::engine::{Feedback, SteerInput};

const DEG: f64 = PI / 180.0;

/// Step to an angle and hold it. The step is a 0.2 s smooth (cosine) transition after 1 s
/// straight ahead, because a true step would need infinite steering rate.
#[derive(Debug, Clone)]
pub struct Hold {
    pub amplitude_deg: f64,
    pub start_s: f64,
    pub transition_s: f64,
    pub duration_s: f64,
}

impl Hold {
    /// Straight for 1 s, then to `amplitude_deg` in 0.2 s, run for `duration_s` in all.
    pub fn new(amplitude_deg: f64, duration_s: f64) -> Self {
        Self {
            amplitude_deg,
            start_s: 1.0,
            transition_s: 0.2,
            duration_s,
        }
    }
}

impl SteerInput for Hold {
    fn sample(&mut self, t: f64, _: &Feedback) -> (f64, f64) {
        let a = self.amplitude_deg * DEG;
        let tau = (t - self.start_s) / self.transition_s;
        if tau <= 0.0 {
            (0.0, 0.0)
        } else if tau >= 1.0 {
            (a, 0.0)
        } else {
            let angle = a * 0.5 * (1.0 - (PI * tau).cos());
            let rate = a * 0.5 * PI * (PI * tau).sin() / self.transition_s;
            (angle, rate)
        }
    }
    fn finished(&self, t: f64) -> bool {
        t >= self.duration_s
    }
    fn max_duration_s(&self) -> f64 {
        self.duration_s
    }
    fn straight_until_s(&self) -> f64 {
        // A zero or negative transition would not give (0, 0) up to the start.
        if self.transition_s > 0.0 {
            self.start_s
        } else {
            f64::NEG_INFINITY
        }
    }
}

/// Ramp steer (docs/metrics.md §3.1): straight for `settle_s`, then SWA grows at `rate_dps` until
/// |ay| reaches `stop_ay_g` or |SWA| reaches `max_swa_deg`; the angle is then held `hold_s`.
#[derive(Debug, Clone)]
pub struct Ramp {
    pub sign: f64,
    pub rate_dps: f64,
    pub settle_s: f64,
    pub stop_ay_g: f64,
    pub max_swa_deg: f64,
    pub hold_s: f64,
    stopped_at: Option<(f64, f64)>,
}

impl Ramp {
    /// A ramp in direction `sign` (+1 left, −1 right).
    pub fn new(
        sign: f64,
        rate_dps: f64,
        settle_s: f64,
        stop_ay_g: f64,
        max_swa_deg: f64,
        hold_s: f64,
    ) -> Self {
        Self {
            sign,
            rate_dps,
            settle_s,
            stop_ay_g,
            max_swa_deg,
            hold_s,
            stopped_at: None,
        }
    }

    /// Time and angle [rad] at which the ramp stopped, once it has.
    pub fn stopped_at(&self) -> Option<(f64, f64)> {
        self.stopped_at
    }
}

impl SteerInput for Ramp {
    fn sample(&mut self, t: f64, feedback: &Feedback) -> (f64, f64) {
        if let Some((_, angle)) = self.stopped_at {
            return (angle, 0.0);
        }
        if t <= self.settle_s {
            return (0.0, 0.0);
        }
        let rate = self.sign * self.rate_dps * DEG;
        let angle = rate * (t - self.settle_s);
        if feedback.ay_g.abs() >= self.stop_ay_g || angle.abs() >= self.max_swa_deg * DEG {
            self.stopped_at = Some((t, angle));
            return (angle, 0.0);
        }
        (angle, rate)
    }
    fn finished(&self, t: f64) -> bool {
        match self.stopped_at {
            Some((t_stop, _)) => t >= t_stop + self.hold_s,
            None => t >= self.max_duration_s(),
        }
    }
    fn max_duration_s(&self) -> f64 {
        self.settle_s + self.max_swa_deg / self.rate_dps.max(1e-6) + self.hold_s + 0.01
    }
    fn straight_until_s(&self) -> f64 {
        // A ramp that has not stopped returns (0, 0) until the settle ends; one that has
        // stopped holds its angle.
        if self.stopped_at.is_some() {
            f64::NEG_INFINITY
        } else {
            self.settle_s
        }
    }
}

/// On-centre weave (docs/metrics.md §3.3): a sine of `freq_hz` after `settle_s`, with a linear
/// fade-in over `fade_in_cycles`, `cycles` cycles in all, then 0.5 s at rest.
#[derive(Debug, Clone)]
pub struct Weave {
    pub amplitude_deg: f64,
    pub freq_hz: f64,
    pub cycles: u32,
    pub fade_in_cycles: u32,
    pub settle_s: f64,
}

impl Weave {
    fn end_of_sine_s(&self) -> f64 {
        self.settle_s + f64::from(self.cycles) / self.freq_hz
    }
}

impl SteerInput for Weave {
    fn sample(&mut self, t: f64, _: &Feedback) -> (f64, f64) {
        let tau = t - self.settle_s;
        if tau <= 0.0 || t >= self.end_of_sine_s() {
            return (0.0, 0.0);
        }
        let a = self.amplitude_deg * DEG;
        let w = 2.0 * PI * self.freq_hz;
        let fade_s = f64::from(self.fade_in_cycles) / self.freq_hz;
        let (gain, gain_rate) = if fade_s > 0.0 && tau < fade_s {
            (tau / fade_s, 1.0 / fade_s)
        } else {
            (1.0, 0.0)
        };
        let (s, c) = trig::sin_cos(w * tau);
        (a * gain * s, a * (gain_rate * s + gain * w * c))
    }
    fn finished(&self, t: f64) -> bool {
        t >= self.max_duration_s()
    }
    fn max_duration_s(&self) -> f64 {
        self.end_of_sine_s() + 0.5
    }
    fn straight_until_s(&self) -> f64 {
        self.settle_s
    }
}

/// Log frequency sweep (docs/metrics.md §3.2): φ(t) = 2π f0 T / ln(f1/f0)·((f1/f0)^(t/T) − 1),
/// Tukey taper with cosine ramps of `taper_s`, then `rest_s` at zero.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub amplitude_deg: f64,
    pub start_hz: f64,
    pub end_hz: f64,
    pub sweep_s: f64,
    pub taper_s: f64,
    pub settle_s: f64,
    pub rest_s: f64,
}

impl Sweep {
    /// The input that steers this sweep, with the constants of its phase worked out once (the
    /// ln of the frequency ratio was a libm call every step).
    pub fn input(&self) -> SweepInput {
        let ln_k = (self.end_hz / self.start_hz).ln();
        SweepInput {
            amplitude_rad: self.amplitude_deg * DEG,
            ln_k,
            phase_scale: 2.0 * PI * self.start_hz * self.sweep_s / ln_k,
            rate_scale: 2.0 * PI * self.start_hz,
            shape: self.clone(),
        }
    }
}

/// A [`Sweep`] as it is sampled: the shape and its phase constants.
#[derive(Debug, Clone)]
pub struct SweepInput {
    shape: Sweep,
    amplitude_rad: f64,
    ln_k: f64,
    /// 2π f0 T / ln(f1/f0): the phase per unit of (f1/f0)^(t/T) − 1.
    phase_scale: f64,
    /// 2π f0: the phase rate per unit of (f1/f0)^(t/T).
    rate_scale: f64,
}

impl SteerInput for SweepInput {
    fn sample(&mut self, t: f64, _: &Feedback) -> (f64, f64) {
        let shape = &self.shape;
        let tau = t - shape.settle_s;
        if tau <= 0.0 || tau >= shape.sweep_s {
            return (0.0, 0.0);
        }
        let a = self.amplitude_rad;
        let growth = exp::exp(self.ln_k * tau / shape.sweep_s);
        let phase = self.phase_scale * (growth - 1.0);
        let phase_rate = self.rate_scale * growth;
        let (w, w_rate) = tukey(tau, shape.sweep_s, shape.taper_s);
        let (s, c) = trig::sin_cos(phase);
        (a * w * s, a * (w_rate * s + w * phase_rate * c))
    }
    fn finished(&self, t: f64) -> bool {
        t >= self.max_duration_s()
    }
    fn max_duration_s(&self) -> f64 {
        self.shape.settle_s + self.shape.sweep_s + self.shape.rest_s
    }
    fn straight_until_s(&self) -> f64 {
        self.shape.settle_s
    }
}

/// Tukey window value and derivative at `tau` in [0, length] with cosine ramps of `ramp_s`.
fn tukey(tau: f64, length: f64, ramp_s: f64) -> (f64, f64) {
    if ramp_s <= 0.0 {
        return (1.0, 0.0);
    }
    let edge = if tau < ramp_s {
        tau
    } else if tau > length - ramp_s {
        length - tau
    } else {
        return (1.0, 0.0);
    };
    let direction = if tau < ramp_s { 1.0 } else { -1.0 };
    let x = PI * edge / ramp_s;
    (
        0.5 * (1.0 - x.cos()),
        direction * 0.5 * PI / ramp_s * x.sin(),
    )
}

/// Sine with dwell (FMVSS 126 S7.9.1): after `settle_s`, a 0.7 Hz sine to the first peak and on
/// to the second, a dwell there, the last quarter back to zero, then `after_s` at zero.
#[derive(Debug, Clone)]
pub struct SineWithDwell {
    pub amplitude_deg: f64,
    /// +1: first half to the left (counter-clockwise).
    pub sign: f64,
    pub freq_hz: f64,
    pub dwell_s: f64,
    pub settle_s: f64,
    pub after_s: f64,
}

impl SineWithDwell {
    /// Time from the start of steer to the completion of steer: 3/(4f) + dwell + 1/(4f).
    pub fn steer_duration_s(&self) -> f64 {
        1.0 / self.freq_hz + self.dwell_s
    }
    /// Angle [deg] and rate [deg/s] at time `tau` after the start of steer.
    pub fn profile_deg(&self, tau: f64) -> (f64, f64) {
        let a = self.sign * self.amplitude_deg;
        let w = 2.0 * PI * self.freq_hz;
        let first = 0.75 / self.freq_hz;
        if tau <= 0.0 || tau >= self.steer_duration_s() {
            (0.0, 0.0)
        } else if tau < first {
            (a * (w * tau).sin(), a * w * (w * tau).cos())
        } else if tau < first + self.dwell_s {
            (-a, 0.0)
        } else {
            let t2 = tau - self.dwell_s;
            (a * (w * t2).sin(), a * w * (w * t2).cos())
        }
    }
}

impl SteerInput for SineWithDwell {
    fn sample(&mut self, t: f64, _: &Feedback) -> (f64, f64) {
        let (angle, rate) = self.profile_deg(t - self.settle_s);
        (angle * DEG, rate * DEG)
    }
    fn finished(&self, t: f64) -> bool {
        t >= self.max_duration_s()
    }
    fn max_duration_s(&self) -> f64 {
        self.settle_s + self.steer_duration_s() + self.after_s
    }
    fn straight_until_s(&self) -> f64 {
        self.settle_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rate_matches_angle(input: &mut dyn SteerInput, t0: f64, t1: f64) {
        let fb = Feedback::default();
        let h = 1e-5;
        let mut t = t0;
        while t < t1 {
            let (a0, r) = input.sample(t, &fb);
            let (a1, _) = input.sample(t + h, &fb);
            let numeric = (a1 - a0) / h;
            assert!(
                (numeric - r).abs() < 1e-3 * (1.0 + r.abs()),
                "t={t}: {numeric} vs {r}"
            );
            t += 0.0371;
        }
    }

    #[test]
    fn analytic_rates_match_the_angles() {
        rate_matches_angle(
            &mut Weave {
                amplitude_deg: 14.0,
                freq_hz: 0.2,
                cycles: 6,
                fade_in_cycles: 1,
                settle_s: 3.0,
            },
            3.01,
            32.0,
        );
        rate_matches_angle(
            &mut Sweep {
                amplitude_deg: 10.0,
                start_hz: 0.2,
                end_hz: 4.0,
                sweep_s: 90.0,
                taper_s: 2.0,
                settle_s: 3.0,
                rest_s: 5.0,
            }
            .input(),
            3.01,
            92.0,
        );
    }

    #[test]
    fn sine_with_dwell_timing_matches_fmvss() {
        let swd = SineWithDwell {
            amplitude_deg: 100.0,
            sign: 1.0,
            freq_hz: 0.7,
            dwell_s: 0.5,
            settle_s: 0.0,
            after_s: 0.0,
        };
        assert!((swd.steer_duration_s() - 1.928_571).abs() < 1e-6);
        assert!(
            (swd.profile_deg(1.3).0 + 100.0).abs() < 1e-12,
            "dwell at the second peak"
        );
        assert!(
            (swd.profile_deg(0.75 / 0.7 / 3.0).0 - 100.0).abs() < 1e-9,
            "first peak"
        );
    }
}

//! Steering-wheel-angle inputs (ramp, sweep, weave, sine with dwell) and the test plan.

pub mod inputs;
pub mod plan;

//! # epas-core
//!
//! The headless core of epas-tuner: everything one evaluation of a steering setup needs, and
//! nothing that draws, prints or blocks on I/O (docs/architecture.md §2).
//!
//! The data flow of one evaluation:
//!
//! ```text
//! preset (JSON) ──load+validate──▶ Setup { vehicle, tyres, steering, ecu, test_plan, targets }
//!       │
//!       ▼
//! test plan ── pre-events first (ramp → SWA for a target ay, FMVSS "A") ──▶ 46 cases
//!       │   (independent cases run in parallel with rayon; results reduced in case order)
//!       ▼
//! manoeuvre (SWA θ_in(t)) ──▶ sim::simulate ──▶ Trace (named channels, units in the names)
//!       │                      vehicle + 4 MF tyres + rack/torsion bar + ECU, 1 ms step
//!       ▼
//! metrics::extract ──▶ 32 × (value | refusal with reason) ──▶ Evaluation { metrics, cost J }
//! ```
//!
//! The modules, lowest first: [`setup`] (the preset's types, validation, files) ← [`model`]
//! (vehicle, tyres, steering, ECU) ← [`sim`] (the fixed-step engine and its `Trace`) ←
//! [`metrics`] (blocks that work on traces only, so they run unchanged on measured data) ←
//! [`manoeuvre`] (inputs and the test plan) ← [`evaluation`] (one setup's metrics and cost) ←
//! [`plot_data`] (the curves the GUI and the HTML report draw).

pub mod evaluation;
pub mod manoeuvre;
pub mod metrics;
pub mod model;
pub mod plot_data;
pub mod setup;
pub mod sim;

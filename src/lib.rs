//! # epas-tuner
//!
//! Tunes the ECU parameters of an electric power-assisted steering (EPAS) system purely in
//! simulation, after the SAE paper *EPAS System Parameterization and Optimisation Employing CAE*.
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
//! Dependency direction: `gui`, `main` → `optimise` → `correlation`, `batch` (many evaluations
//! in flight) → `evaluation` →
//! `manoeuvre` → `metrics` → `sim` → `model` → `setup`; `measured` (files into traces) →
//! `sim`; `main` → `check` (the CI gate) → `evaluation`; `gui`, `main` → `report` (HTML) →
//! `plot_data` → `evaluation`; and `main` → `calibration` (DCM
//! files for INCA/CANape) → `model` → `setup` (checked by `tests/layers.rs`). The core never prints and never blocks on I/O.

pub mod batch;
pub mod calibration;
pub mod check;
pub mod correlation;
pub mod evaluation;
#[cfg(feature = "gui")]
pub mod gui;
pub mod manoeuvre;
pub mod measured;
pub mod metrics;
pub mod model;
pub mod optimise;
pub mod plot_data;
pub mod report;
pub mod setup;
pub mod sim;

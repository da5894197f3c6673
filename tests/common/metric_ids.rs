//! The metric ids the integration tests expect, written out so a reordered or renamed
//! catalogue fails the tests rather than moving with it.

// Each test binary that includes this uses a part of it.
#![allow(dead_code)]

/// The 32 metric ids in report order (docs/metrics.md §5.1).
pub const METRIC_IDS: [&str; 32] = [
    "T1", "T2", "T3", "T4", "T5", "T6", "T7", "T8", "T9", "T10", "T11", "T12", "R1", "R2", "R3",
    "R4", "R5", "R6", "R7", "R8", "R9", "R10", "R11", "S1", "S2", "S3", "S4", "S5", "E1", "E2",
    "E3", "E4",
];

/// The on-centre metrics read from the nominal weave OC-100-ay3, which `measure --manoeuvre
/// weave` extracts too.
pub const WEAVE_METRICS: [&str; 14] = [
    "T1", "T2", "T3", "T4", "T5", "T6", "T7", "T8", "R1", "R2", "R3", "R4", "R6", "R7",
];

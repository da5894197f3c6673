//! The catalogue table: the 32 metrics' ids, names, units and source cases, in report order.
//! A pure data table (docs/metrics.md §5), long by nature; the extraction is in the sibling
//! modules.

/// Static description of one metric.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricDef {
    pub id: &'static str,
    pub name: &'static str,
    pub unit: &'static str,
    /// The nominal test case(s) it is read from.
    pub source: &'static str,
}

/// All 32 metrics in report order.
pub const CATALOGUE: [MetricDef; 32] = [
    MetricDef {
        id: "T1",
        name: "Friction feel (SWT at 0 g)",
        unit: "N·m",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T2",
        name: "SWT gradient at 0 g",
        unit: "N·m/g",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T3",
        name: "SWT gradient at 0.1 g",
        unit: "N·m/g",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T4",
        name: "SWT at 0.1 g (effort level)",
        unit: "N·m",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T5",
        name: "Lateral acceleration at 0 N·m",
        unit: "g",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T6",
        name: "Steering stiffness at 0° SWA",
        unit: "N·m/deg",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T7",
        name: "Torque hysteresis at 0° SWA",
        unit: "N·m",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T8",
        name: "On-centre torque deadband (SWA width at 0 N·m)",
        unit: "deg",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T9",
        name: "Torque deadband (ramp)",
        unit: "deg",
        source: "RS-100-L/R",
    },
    MetricDef {
        id: "T10",
        name: "Torque build-up (ramp)",
        unit: "N·m/deg",
        source: "RS-100-L/R",
    },
    MetricDef {
        id: "T11",
        name: "Off-centre SWT gradient vs ay",
        unit: "N·m/g",
        source: "RS-100-L/R",
    },
    MetricDef {
        id: "T12",
        name: "Dynamic torque phase (SWT vs SWA at 1 Hz)",
        unit: "deg",
        source: "FS-100-ay3",
    },
    MetricDef {
        id: "R1",
        name: "Window (SWA hysteresis at 0 g)",
        unit: "deg",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "R2",
        name: "Lateral-acceleration response gain (at 0.1 g)",
        unit: "g/100deg",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "R3",
        name: "Yaw-rate response gain at 0.2 Hz",
        unit: "(deg/s)/deg",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "R4",
        name: "On-centre sensitivity ratio",
        unit: "-",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "R5",
        name: "Gain linearity",
        unit: "-",
        source: "OC-100-ay4 / OC-100-ay2",
    },
    MetricDef {
        id: "R6",
        name: "Yaw-rate time lag at 0.2 Hz",
        unit: "s",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "R7",
        name: "Lateral-acceleration time lag at 0.2 Hz",
        unit: "s",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "R8",
        name: "Response time delay (yaw rate at 1 Hz)",
        unit: "s",
        source: "FS-100-ay3",
    },
    MetricDef {
        id: "R9",
        name: "Lateral-acceleration time delay at 1 Hz",
        unit: "s",
        source: "FS-100-ay3",
    },
    MetricDef {
        id: "R10",
        name: "Yaw-rate bandwidth (-3 dB)",
        unit: "Hz",
        source: "FS-100-ay3",
    },
    MetricDef {
        id: "R11",
        name: "Yaw-rate gain resonance ratio",
        unit: "-",
        source: "FS-100-ay3",
    },
    MetricDef {
        id: "S1",
        name: "Steering-wheel-angle gradient",
        unit: "deg/g",
        source: "RS-100-L/R",
    },
    MetricDef {
        id: "S2",
        name: "Sideslip-angle gradient",
        unit: "deg/g",
        source: "RS-100-L/R",
    },
    MetricDef {
        id: "S3",
        name: "Roll gradient (roll control)",
        unit: "deg/g",
        source: "RS-100-L/R",
    },
    MetricDef {
        id: "S4",
        name: "Roll time delay vs ay at 1 Hz",
        unit: "s",
        source: "FS-100-ay3",
    },
    MetricDef {
        id: "S5",
        name: "Roll gain resonance ratio",
        unit: "-",
        source: "FS-100-ay3",
    },
    MetricDef {
        id: "E1",
        name: "SIS reference angle A (SWA at 0.3 g, 80 km/h)",
        unit: "deg",
        source: "RS-080-L/R",
    },
    MetricDef {
        id: "E2",
        name: "Yaw-rate ratio 1.0 s after COS (worst run)",
        unit: "%",
        source: "SWD series",
    },
    MetricDef {
        id: "E3",
        name: "Yaw-rate ratio 1.75 s after COS (worst run)",
        unit: "%",
        source: "SWD series",
    },
    MetricDef {
        id: "E4",
        name: "Lateral displacement 1.07 s after BOS (worst run >= 5A)",
        unit: "m",
        source: "SWD series",
    },
];

/// The definition of a metric id.
pub fn definition(id: &str) -> Option<&'static MetricDef> {
    CATALOGUE.iter().find(|d| d.id == id)
}

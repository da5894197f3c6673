//! Calibration files for the ECU tool chain (INCA, CANape): the DCM 2.0 writer
//! ("KONSERVIERUNG_FORMAT 2.0"), the lenient DCM parser, and the mapping between a [`Setup`]
//! and named characteristics — the BST map, the four speed curves and five gains, under the
//! names of the preset's `calibration` section.
//!
//! * [`dcm`] owns the file syntax only: blocks, values, units as text, line numbers. It knows
//!   nothing about steering.
//! * [`mapping`] owns what the characteristics mean: which preset table each name fills, in
//!   which units, how a power-law BST becomes a map (sampled with the ECU's own curve function,
//!   `model::ecu::curve_assist_nm`), and how an imported file is applied and validated.
//!
//! Layering: this module reads `setup` and `model` (for the BST curve law and the pinion
//! radius), never `sim` or anything above it (`tests/layers.rs`). It never prints, never
//! panics on a file's contents, and reports every problem as a [`CalibrationError`] that names
//! the file and, for a problem in the file, its line.
//!
//! [`Setup`]: epas_core::setup::Setup

pub mod dcm;
pub mod mapping;

pub use dcm::{Block, BlockKind, DcmFile, Function, Note, Values, parse_dcm, write_dcm};
pub use mapping::{Applied, Import, Unknown, export_setup, import_into};

use epas_core::setup::load::{Problem, SetupError};

/// Everything that can go wrong writing or reading a calibration file.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// The file breaks the DCM syntax or disagrees with itself or with what the preset's names
    /// mean (sizes, numbers, units, block types); `message` says what was expected and found.
    #[error("{file}: line {line}: {message}")]
    Syntax {
        file: String,
        line: usize,
        message: String,
    },
    /// The file parsed, but the setup it gives does not validate; `what` names the
    /// characteristic (and its line) that wrote the first offending field, when one did.
    #[error("{file}: {what} gives an invalid setup: {}", mapping::problems_text(.problems))]
    Invalid {
        file: String,
        /// "EPAS_ActRet_CUR (line 40)", or "the file" when no one characteristic is to blame.
        what: String,
        problems: Vec<Problem>,
    },
    /// The file holds no characteristic the preset's `calibration` names know.
    #[error(
        "{file}: no characteristic matches the preset's calibration names (the file has: {found}); \
         set the names in the preset's `calibration` section"
    )]
    NothingKnown { file: String, found: String },
    /// The setup to export does not validate, so its tables cannot be written.
    #[error("cannot export an invalid setup: {0}")]
    InvalidSetup(#[source] SetupError),
    /// The setup validates but a table cannot be written (a power law that overflows).
    #[error("cannot export: {0}")]
    Export(String),
}

//! TEMPORARY stand-in until the .tir reader lands from the tyre branch.
use crate::setup::MfCoefficients;
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct TirError(String);
pub fn load_tir(path: &std::path::Path) -> Result<MfCoefficients, TirError> {
    Err(TirError(format!(
        "{}: .tir reader not merged yet",
        path.display()
    )))
}

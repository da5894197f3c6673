//! The refusal type every extraction block returns instead of a silent zero (docs/metrics.md §2.4 A8),
//! and the input checks the blocks share (finite samples, equal lengths, uniform sampling).

/// Why a block could not produce a value. The reason is meant for a human reading a report.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{reason}")]
pub struct Refusal {
    /// Human-readable reason, e.g. "fewer than 3 crossings on the falling branch (found 1)".
    pub reason: String,
}

impl Refusal {
    /// A refusal with the given reason.
    pub fn new(reason: impl Into<String>) -> Self {
        Self {
            reason: reason.into(),
        }
    }

    /// Prefixes the reason with where it happened, e.g. `"SWD yaw rate: "`.
    #[must_use]
    pub fn context(self, prefix: &str) -> Self {
        Self {
            reason: format!("{prefix}: {}", self.reason),
        }
    }
}

/// Shorthand for the result of an extraction block.
pub type BlockResult<T> = Result<T, Refusal>;

/// Refuses when `x` holds a NaN or an infinity (names the channel and the first bad index).
pub fn require_finite(name: &str, x: &[f64]) -> BlockResult<()> {
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Refusal::new(format!(
            "`{name}` has a non-finite sample ({}) at index {i}",
            x[i]
        ))),
    }
}

/// Refuses when `x` has fewer than `min` samples.
pub fn require_len(name: &str, x: &[f64], min: usize) -> BlockResult<()> {
    if x.len() < min {
        Err(Refusal::new(format!(
            "`{name}` has {} samples; at least {min} are needed",
            x.len()
        )))
    } else {
        Ok(())
    }
}

/// Refuses when two channels that are sampled together have different lengths.
pub fn require_same_len(name_a: &str, a: &[f64], name_b: &str, b: &[f64]) -> BlockResult<()> {
    if a.len() == b.len() {
        Ok(())
    } else {
        Err(Refusal::new(format!(
            "`{name_a}` has {} samples but `{name_b}` has {}",
            a.len(),
            b.len()
        )))
    }
}

/// The sample interval of a uniformly sampled, strictly increasing time vector.
///
/// Refuses on fewer than two samples, non-finite times, or steps that deviate from the mean step
/// by more than 1 % (the blocks assume uniform sampling; resample measured data first, docs/metrics.md §2.3).
pub fn sample_interval_s(t_s: &[f64]) -> BlockResult<f64> {
    require_len("t_s", t_s, 2)?;
    require_finite("t_s", t_s)?;
    let n = t_s.len();
    let dt = (t_s[n - 1] - t_s[0]) / (n - 1) as f64;
    if dt <= 0.0 {
        return Err(Refusal::new("`t_s` does not increase"));
    }
    for i in 1..n {
        let step = t_s[i] - t_s[i - 1];
        if (step - dt).abs() > 0.01 * dt {
            return Err(Refusal::new(format!(
                "`t_s` is not uniformly sampled: step {step:.6} s at index {i} vs mean {dt:.6} s \
                 (resample to a uniform grid first)"
            )));
        }
    }
    Ok(dt)
}

//! The surrogate handle the optimiser hands out for predictions in real units and cost units
//! (the GUI's heat map), and the cost transform it models.

use super::ego_types::EgoError;
use super::gp::Gp;

// ---------------------------------------------------------------------------------------------
// The surrogate handle

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum YTransform {
    Identity,
    /// `t = ln(y − offset)`
    Log {
        offset: f64,
    },
}

impl YTransform {
    /// `ln(y − y_min + δ)` for the observed costs `ys`. δ is the median gap to the best among the
    /// best quarter of the costs: it follows the scale of the costs near the incumbent (a fraction of
    /// the whole range would flatten the basin's last digits once the range spans decades).
    pub(crate) fn log_of(ys: &[f64]) -> YTransform {
        let y_min = ys.iter().copied().fold(f64::INFINITY, f64::min);
        let floor = 1e-12 * y_min.abs().max(1.0);
        let mut gaps: Vec<f64> = ys.iter().map(|y| y - y_min).collect();
        gaps.sort_by(f64::total_cmp);
        let q = gaps.len().div_ceil(4).max(2).min(gaps.len());
        let delta = gaps[q / 2].max(floor);
        YTransform::Log {
            offset: y_min - delta,
        }
    }

    pub(crate) fn forward(self, y: f64) -> f64 {
        match self {
            YTransform::Identity => y,
            YTransform::Log { offset } => (y - offset).ln(),
        }
    }
}

/// Read-only view of the current surrogate in real units, e.g. for a heat map.
#[derive(Debug, Clone, Copy)]
pub struct Surrogate<'a> {
    pub(crate) gp: &'a Gp,
    pub(crate) bounds: &'a [(f64, f64)],
    pub(crate) transform: YTransform,
}

impl Surrogate<'_> {
    /// Mean and standard deviation at a real-unit point in original cost units. With the log
    /// transform the mean is the back-transformed mean (the median of the log-normal) and sigma
    /// the delta-method sd `exp(m)·s`.
    pub fn predict(&self, x: &[f64]) -> Result<(f64, f64), EgoError> {
        if x.len() != self.bounds.len() {
            return Err(EgoError::Dimension {
                expected: self.bounds.len(),
                got: x.len(),
            });
        }
        let u: Vec<f64> = x
            .iter()
            .zip(self.bounds)
            .map(|(v, (lo, hi))| (v - lo) / (hi - lo))
            .collect();
        let (m, s) = self.gp.predict(&u)?;
        Ok(match self.transform {
            YTransform::Identity => (m, s),
            YTransform::Log { offset } => {
                let e = m.exp();
                (e + offset, e * s)
            }
        })
    }

    /// The kriging model in unit-cube / surrogate units.
    pub fn gp(&self) -> &Gp {
        self.gp
    }
}

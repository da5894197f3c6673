//! TEMPORARY stand-in until the Magic Formula lands from the tyre branch (same API).
use crate::setup::MfCoefficients;

#[derive(Debug, thiserror::Error)]
pub enum TyreError {
    #[error("{0}")]
    Invalid(String),
}

#[derive(Debug, Clone, Copy, Default)]
pub struct TyreForces {
    pub fy_n: f64,
    pub mz_nm: f64,
}

#[derive(Debug, Clone)]
pub struct MfTyre {
    c: MfCoefficients,
}

impl MfTyre {
    pub fn new(c: &MfCoefficients) -> Result<Self, TyreError> {
        Ok(Self { c: c.clone() })
    }
    pub fn cornering_stiffness_n_per_rad(&self, fz: f64) -> f64 {
        let fz0 = self.c.fnomin * self.c.lfzo;
        let x = fz / (self.c.pky2 * fz0);
        self.c.pky1 * fz0 * 2.0 * x / (1.0 + x * x)
    }
    pub fn relaxation_length_m(&self, fz: f64) -> f64 {
        let fz0 = self.c.fnomin * self.c.lfzo;
        let x = fz / (self.c.pty2 * fz0);
        self.c.pty1 * 2.0 * x / (1.0 + x * x) * self.c.unloaded_radius
    }
    pub fn forces(&self, fz: f64, tan_alpha: f64) -> TyreForces {
        let k = self.cornering_stiffness_n_per_rad(fz);
        let d = self.c.pdy1 * fz;
        let fy = d * (k * tan_alpha / d).tanh();
        TyreForces {
            fy_n: fy,
            mz_nm: -0.03 * fy,
        }
    }
}
pub fn zero_offsets(_c: &mut MfCoefficients) {}
pub fn relax_tan_alpha(prev: f64, kin: f64, v: f64, sigma: f64, dt: f64) -> f64 {
    let c = v * dt / sigma;
    (prev + c * kin) / (1.0 + c)
}

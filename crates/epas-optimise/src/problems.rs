//! Standard global-optimisation test functions of the EGO benchmark protocol (docs/optimiser.md):
//! Branin, Goldstein–Price, Hartmann-3 and Hartmann-6, with bounds, known minima, tolerances
//! and iteration budgets.

use std::f64::consts::PI;

/// One benchmark problem.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Name as used in design file names (`PROBLEM_seedNN.csv`).
    pub name: &'static str,
    pub bounds: Vec<(f64, f64)>,
    /// Known global minimum value.
    pub f_star: f64,
    /// Solved when the best value is ≤ `f_star + tolerance`.
    pub tolerance: f64,
    /// EGO iterations after the initial design.
    pub budget: usize,
    f: fn(&[f64]) -> f64,
}

impl Problem {
    pub fn dim(&self) -> usize {
        self.bounds.len()
    }

    /// Evaluate at a point in real units.
    pub fn eval(&self, x: &[f64]) -> f64 {
        (self.f)(x)
    }

    /// Map a unit-cube point to real units.
    pub fn from_unit(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(&self.bounds)
            .map(|(v, (lo, hi))| lo + v * (hi - lo))
            .collect()
    }

    pub fn solved(&self, y: f64) -> bool {
        y <= self.f_star + self.tolerance
    }

    /// All four problems.
    pub fn all() -> Vec<Problem> {
        ["branin", "goldstein_price", "hartmann3", "hartmann6"]
            .iter()
            .filter_map(|n| Self::by_name(n))
            .collect()
    }

    pub fn by_name(name: &str) -> Option<Problem> {
        Some(match name {
            "branin" => Problem {
                name: "branin",
                bounds: vec![(-5.0, 10.0), (0.0, 15.0)],
                f_star: 0.397_887,
                tolerance: 1e-3,
                budget: 60,
                f: branin,
            },
            "goldstein_price" => Problem {
                name: "goldstein_price",
                bounds: vec![(-2.0, 2.0), (-2.0, 2.0)],
                f_star: 3.0,
                tolerance: 1e-2,
                budget: 60,
                f: goldstein_price,
            },
            "hartmann3" => Problem {
                name: "hartmann3",
                bounds: vec![(0.0, 1.0); 3],
                f_star: -3.862_78,
                tolerance: 1e-3,
                budget: 60,
                f: hartmann3,
            },
            "hartmann6" => Problem {
                name: "hartmann6",
                bounds: vec![(0.0, 1.0); 6],
                f_star: -3.322_37,
                tolerance: 1e-2,
                budget: 100,
                f: hartmann6,
            },
            _ => return None,
        })
    }
}

/// Branin–Hoo on [−5, 10] × [0, 15]; minimum 0.397887 at (−π, 12.275), (π, 2.275), (9.42478, 2.475).
pub fn branin(x: &[f64]) -> f64 {
    let b = 5.1 / (4.0 * PI * PI);
    let c = 5.0 / PI;
    let t = 1.0 / (8.0 * PI);
    let u = x[1] - b * x[0] * x[0] + c * x[0] - 6.0;
    u * u + 10.0 * (1.0 - t) * x[0].cos() + 10.0
}

/// Goldstein–Price on [−2, 2]²; minimum 3 at (0, −1).
pub fn goldstein_price(x: &[f64]) -> f64 {
    let (a, b) = (x[0], x[1]);
    let p = 1.0
        + (a + b + 1.0).powi(2)
            * (19.0 - 14.0 * a + 3.0 * a * a - 14.0 * b + 6.0 * a * b + 3.0 * b * b);
    let q = 30.0
        + (2.0 * a - 3.0 * b).powi(2)
            * (18.0 - 32.0 * a + 12.0 * a * a + 48.0 * b - 36.0 * a * b + 27.0 * b * b);
    p * q
}

const H_ALPHA: [f64; 4] = [1.0, 1.2, 3.0, 3.2];

/// Hartmann-3 on [0, 1]³; minimum −3.86278 at (0.114614, 0.555649, 0.852547).
pub fn hartmann3(x: &[f64]) -> f64 {
    const A: [[f64; 3]; 4] = [
        [3.0, 10.0, 30.0],
        [0.1, 10.0, 35.0],
        [3.0, 10.0, 30.0],
        [0.1, 10.0, 35.0],
    ];
    const P: [[f64; 3]; 4] = [
        [0.3689, 0.1170, 0.2673],
        [0.4699, 0.4387, 0.7470],
        [0.1091, 0.8732, 0.5547],
        [0.0381, 0.5743, 0.8828],
    ];
    -(0..4)
        .map(|i| {
            let s: f64 = (0..3).map(|j| A[i][j] * (x[j] - P[i][j]).powi(2)).sum();
            H_ALPHA[i] * (-s).exp()
        })
        .sum::<f64>()
}

/// Hartmann-6 on [0, 1]⁶; minimum −3.32237 at (0.20169, 0.150011, 0.476874, 0.275332, 0.311652, 0.6573).
pub fn hartmann6(x: &[f64]) -> f64 {
    const A: [[f64; 6]; 4] = [
        [10.0, 3.0, 17.0, 3.5, 1.7, 8.0],
        [0.05, 10.0, 17.0, 0.1, 8.0, 14.0],
        [3.0, 3.5, 1.7, 10.0, 17.0, 8.0],
        [17.0, 8.0, 0.05, 10.0, 0.1, 14.0],
    ];
    const P: [[f64; 6]; 4] = [
        [0.1312, 0.1696, 0.5569, 0.0124, 0.8283, 0.5886],
        [0.2329, 0.4135, 0.8307, 0.3736, 0.1004, 0.9991],
        [0.2348, 0.1451, 0.3522, 0.2883, 0.3047, 0.6650],
        [0.4047, 0.8828, 0.8732, 0.5743, 0.1091, 0.0381],
    ];
    -(0..4)
        .map(|i| {
            let s: f64 = (0..6).map(|j| A[i][j] * (x[j] - P[i][j]).powi(2)).sum();
            H_ALPHA[i] * (-s).exp()
        })
        .sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_minima() {
        assert!((branin(&[PI, 2.275]) - 0.397887).abs() < 1e-6);
        assert!((branin(&[-PI, 12.275]) - 0.397887).abs() < 1e-6);
        assert!((goldstein_price(&[0.0, -1.0]) - 3.0).abs() < 1e-12);
        assert!((hartmann3(&[0.114614, 0.555649, 0.852547]) + 3.86278).abs() < 1e-5);
        let h6 = hartmann6(&[0.20169, 0.150011, 0.476874, 0.275332, 0.311652, 0.6573]);
        assert!((h6 + 3.32237).abs() < 1e-5, "{h6}");
    }
}

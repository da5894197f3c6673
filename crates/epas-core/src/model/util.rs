//! Small numeric helpers shared by the model: table interpolation and unit factors.

/// Degrees per radian.
pub const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;
/// Standard gravity [m/s²].
pub const G: f64 = 9.80665;

/// Linear interpolation in a table with strictly increasing `xs`, clamped at both ends.
pub fn interp_clamped(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len().min(ys.len());
    if n == 0 {
        return 0.0;
    }
    if n == 1 || x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    // Tables are short (≤ a dozen points): a linear scan beats a binary search here.
    let mut i = 1;
    while i < n - 1 && xs[i] < x {
        i += 1;
    }
    let (x0, x1, y0, y1) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

/// Index `i` and weight `w` such that x lies between xs[i] and xs[i+1] with
/// value = (1−w)·f(i) + w·f(i+1); clamped at both ends.
pub fn bracket(xs: &[f64], x: f64) -> (usize, f64) {
    let n = xs.len();
    if n < 2 || x <= xs[0] {
        return (0, 0.0);
    }
    if x >= xs[n - 1] {
        return (n - 2, 1.0);
    }
    let mut i = 0;
    while i < n - 2 && xs[i + 1] < x {
        i += 1;
    }
    (i, (x - xs[i]) / (xs[i + 1] - xs[i]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_hits_nodes_midpoints_and_clamps() {
        let xs = [0.0, 10.0, 40.0];
        let ys = [1.0, 3.0, 0.0];
        assert_eq!(interp_clamped(&xs, &ys, -5.0), 1.0);
        assert_eq!(interp_clamped(&xs, &ys, 5.0), 2.0);
        assert_eq!(interp_clamped(&xs, &ys, 10.0), 3.0);
        assert_eq!(interp_clamped(&xs, &ys, 25.0), 1.5);
        assert_eq!(interp_clamped(&xs, &ys, 99.0), 0.0);
        assert_eq!(bracket(&xs, 25.0), (1, 0.5));
        assert_eq!(bracket(&xs, 100.0), (1, 1.0));
    }
}

//! The field-path error helpers of validation: [`Checker`] collects [`Problem`]s, each with
//! the JSON path of its field, what was expected and what was found; its checks (finite,
//! positive, a range, a speed axis, ...) return whether the value passed, so a section can skip
//! the checks that build on a refused field. A found number is written by [`number_text`].

use super::super::Setup;
use super::super::limits;
use super::super::load::Problem;
use super::super::param_table::{self, Lower};

/// A found value as a message shows it: plain decimals, but an exponent far from 1, where the
/// plain form of 1e-310 would be 300 digits.
pub(super) fn number_text(v: f64) -> String {
    let a = v.abs();
    if a.is_finite() && a != 0.0 && !(1e-6..1e15).contains(&a) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// Collects problems; each check returns whether the value passed.
#[derive(Default)]
pub(super) struct Checker {
    pub(super) problems: Vec<Problem>,
}

impl Checker {
    pub(super) fn push(
        &mut self,
        path: &str,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) {
        self.problems.push(Problem {
            path: path.to_owned(),
            expected: expected.into(),
            found: found.into(),
        });
    }

    pub(super) fn require(
        &mut self,
        ok: bool,
        path: &str,
        expected: impl Into<String>,
        v: f64,
    ) -> bool {
        if !ok {
            self.push(path, expected, number_text(v));
        }
        ok
    }

    /// A parameter of the table ([`param_table`]) at `path`: its value, checked against the
    /// table's lower bound and its ± bound. A path without a row (or with a rule of its own) is
    /// a defect of the validation itself, reported as a problem so tests see it.
    pub(super) fn param(&mut self, setup: &Setup, path: &str) -> bool {
        let row = param_table::param(path).and_then(|p| Some((p.lower, p.field?)));
        let Some((lower, field)) = row else {
            self.push(
                path,
                "a parameter of the parameter table",
                "no table row with a field",
            );
            return false;
        };
        let v = (field.get)(setup);
        match lower {
            Lower::Finite => self.finite(path, v),
            Lower::NonNegative => self.non_negative(path, v),
            Lower::Positive => self.positive(path, v),
            Lower::OwnRule => {
                self.push(
                    path,
                    "a parameter without a rule of its own",
                    "an own-rule row",
                );
                false
            }
        }
    }

    /// A finite number, within ± its [`limits::param_max`] where the field has one.
    pub(super) fn finite(&mut self, path: &str, v: f64) -> bool {
        match limits::param_max(path) {
            Some((hi, unit)) => self.range(path, v, -hi, false, hi, unit),
            None => self.finite_unbounded(path, v),
        }
    }

    /// A finite number with no upper bound (the numbers of a BST form not in use, which only
    /// need to load).
    pub(super) fn finite_unbounded(&mut self, path: &str, v: f64) -> bool {
        self.require(v.is_finite(), path, "a finite number", v)
    }

    /// A number > 0, at most its [`limits::param_max`] where the field has one. Not a
    /// subnormal: the model multiplies by the reciprocals of such fields (fade torques, the
    /// Stribeck velocity, ...), and 1/x of a subnormal overflows to ∞, so the sim would meet
    /// 0·∞ where the quotient was 0.
    pub(super) fn positive(&mut self, path: &str, v: f64) -> bool {
        if v > 0.0 && v < f64::MIN_POSITIVE {
            return self.require(
                false,
                path,
                "a number > 0 of at least 2.2250738585072014e-308 (the smallest normal double)",
                v,
            );
        }
        match limits::param_max(path) {
            Some((hi, unit)) => self.range(path, v, 0.0, true, hi, unit),
            None => self.require(v.is_finite() && v > 0.0, path, "a finite number > 0", v),
        }
    }

    /// A number ≥ 0, at most its [`limits::param_max`] where the field has one.
    pub(super) fn non_negative(&mut self, path: &str, v: f64) -> bool {
        match limits::param_max(path) {
            Some((hi, unit)) => self.range(path, v, 0.0, false, hi, unit),
            None => self.require(v.is_finite() && v >= 0.0, path, "a finite number >= 0", v),
        }
    }

    /// `lo ≤ v ≤ hi` (or `lo < v` when `lo_open`) for a finite `v`, with the unit in the message.
    pub(super) fn range(
        &mut self,
        path: &str,
        v: f64,
        lo: f64,
        lo_open: bool,
        hi: f64,
        unit: &str,
    ) -> bool {
        self.require(
            limits::in_range(v, lo, lo_open, hi),
            path,
            limits::range_text(lo, lo_open, hi, unit),
            v,
        )
    }

    /// A vehicle speed of a test: above 0, at most [`limits::MAX_SPEED_KPH`].
    pub(super) fn speed(&mut self, path: &str, v: f64) -> bool {
        self.range(path, v, 0.0, true, limits::MAX_SPEED_KPH, "km/h")
    }

    /// A drive frequency within [`limits::MIN_FREQ_HZ`]..=[`limits::MAX_FREQ_HZ`].
    pub(super) fn freq(&mut self, path: &str, v: f64) -> bool {
        self.range(
            path,
            v,
            limits::MIN_FREQ_HZ,
            false,
            limits::MAX_FREQ_HZ,
            "Hz",
        )
    }

    /// A duration field: 0 to [`limits::MAX_RUN_S`].
    pub(super) fn duration(&mut self, path: &str, v: f64) -> bool {
        self.range(path, v, 0.0, false, limits::MAX_RUN_S, "s")
    }

    /// The whole run a group asks for, `run_s` by `how`, within [`limits::MAX_RUN_S`].
    pub(super) fn run_length(&mut self, path: &str, run_s: f64, how: &str) {
        // Written so that a NaN run length is refused too.
        if !limits::within(run_s, 0.0, limits::MAX_RUN_S) {
            self.push(
                path,
                format!("a run of at most {} s", limits::MAX_RUN_S),
                format!("{run_s:.0} s ({how})"),
            );
        }
    }

    /// A speed/breakpoint axis: at least one point, finite, >= 0, strictly increasing.
    pub(super) fn axis(&mut self, path: &str, xs: &[f64]) -> bool {
        if xs.is_empty() {
            self.push(path, "at least one value", "an empty list");
            return false;
        }
        let mut ok = true;
        for (i, &x) in xs.iter().enumerate() {
            ok &= self.non_negative(&format!("{path}[{i}]"), x);
            if i > 0 && x.is_finite() && xs[i - 1].is_finite() && x <= xs[i - 1] {
                self.push(
                    &format!("{path}[{i}]"),
                    format!("strictly increasing values (greater than {})", xs[i - 1]),
                    x.to_string(),
                );
                ok = false;
            }
        }
        ok
    }

    /// A table column that must have as many entries as its axis.
    pub(super) fn same_len(
        &mut self,
        path: &str,
        len: usize,
        axis_name: &str,
        axis_len: usize,
    ) -> bool {
        if len != axis_len {
            self.push(
                path,
                format!("as many values as `{axis_name}` ({axis_len})"),
                format!("{len} values"),
            );
        }
        len == axis_len
    }
}

pub(super) fn at(prefix: &str, key: &str) -> String {
    format!("{prefix}.{key}")
}

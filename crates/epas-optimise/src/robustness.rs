//! Robustness over vehicle variants: one calibration evaluated on the cars that leave the line,
//! whose rack friction, tyres, mass and loading scatter. Each parameter (one or more paths that
//! move together) gets a distribution, uniform or a normal truncated to bounds; the variants are
//! a seeded Latin hypercube over them. Owns the spec, the sampling, the per-metric spread
//! (min / p5 / median / p95 / max, share within target) and the p95 of J that robust tuning
//! minimises. The evaluations run through [`crate::batch::for_each_concurrent`].

use serde::{Deserialize, Serialize};

use super::acquisition::norm_cdf;
use super::design::{SplitMix64, latin_hypercube};
use crate::batch::for_each_concurrent;
use epas_core::evaluation::{EvalError, EvalOptions, Evaluation, Evaluator};
use epas_core::metrics::catalogue::CATALOGUE;
use epas_core::setup::limits::MAX_COUNT;
use epas_core::setup::load::{get_param, require_used_by_model, set_params};
use epas_core::setup::{Setup, Target};

/// How a parameter scatters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// Uniform on `[min, max]`.
    Uniform,
    /// Normal with `mean` and `sd`, truncated to `[min, max]` (no variant lies outside).
    Normal,
}

/// One scattering parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantParam {
    /// What a table calls it, e.g. "rack friction"; default: the first path.
    #[serde(default)]
    pub label: Option<String>,
    /// The preset paths it sets; several move together (static and Coulomb friction).
    pub paths: Vec<String>,
    pub distribution: Distribution,
    /// With `factor`, the sample multiplies each path's preset value (×0.9…×1.1); without, it
    /// is the value itself, in the path's unit.
    #[serde(default)]
    pub factor: bool,
    pub min: f64,
    pub max: f64,
    /// For `normal`: the mean and standard deviation (in the sample's terms).
    #[serde(default)]
    pub mean: Option<f64>,
    #[serde(default)]
    pub sd: Option<f64>,
}

impl VariantParam {
    pub fn label(&self) -> &str {
        self.label
            .as_deref()
            .unwrap_or_else(|| self.paths.first().map_or("", String::as_str))
    }

    /// The sample at the unit-interval coordinate `u` of the Latin hypercube.
    fn sample(&self, u: f64) -> f64 {
        match self.distribution {
            Distribution::Uniform => self.min + u * (self.max - self.min),
            Distribution::Normal => {
                let (mean, sd) = (self.mean.unwrap_or(0.0), self.sd.unwrap_or(1.0));
                let lo = norm_cdf((self.min - mean) / sd);
                let hi = norm_cdf((self.max - mean) / sd);
                let x = mean + sd * norm_quantile(lo + u * (hi - lo));
                // The quantile's last bits may step outside a bound the truncation promises.
                x.clamp(self.min, self.max)
            }
        }
    }
}

/// The variants of a robustness study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustnessSpec {
    pub params: Vec<VariantParam>,
    /// How many variants.
    #[serde(default = "default_samples")]
    pub samples: usize,
    /// The Latin hypercube's seed: the same seed gives the same variants.
    #[serde(default = "default_seed")]
    pub seed: u64,
}

fn default_samples() -> usize {
    100
}

fn default_seed() -> u64 {
    1
}

/// The production scatter the tool ships (`presets/variants.json`).
pub const DEFAULT_VARIANTS_JSON: &str = include_str!("../../../presets/variants.json");

/// Why a robustness study cannot run.
#[derive(Debug, thiserror::Error)]
pub enum RobustnessError {
    /// The spec is wrong; the message names the field, the value and what is allowed.
    #[error("{0}")]
    Invalid(String),
    #[error("robustness study cancelled")]
    Cancelled,
}

impl RobustnessSpec {
    /// The shipped production scatter.
    pub fn production() -> Result<Self, RobustnessError> {
        serde_json::from_str(DEFAULT_VARIANTS_JSON)
            .map_err(|e| RobustnessError::Invalid(format!("presets/variants.json: {e}")))
    }

    /// Every field in range and every path one the model uses, before anything runs.
    pub fn check(&self, setup: &Setup) -> Result<(), RobustnessError> {
        let bad = |s: String| Err(RobustnessError::Invalid(s));
        if !(1..=MAX_COUNT).contains(&self.samples) {
            return bad(format!(
                "samples = {}: expected 1 ≤ value ≤ {MAX_COUNT}",
                self.samples
            ));
        }
        if self.params.is_empty() {
            return bad("params: expected at least one parameter".to_owned());
        }
        for (k, p) in self.params.iter().enumerate() {
            let at = format!("params[{k}]");
            if p.paths.is_empty() {
                return bad(format!("{at}.paths: expected at least one path"));
            }
            if !(p.min.is_finite() && p.max.is_finite() && p.min <= p.max) {
                return bad(format!(
                    "{at}: min = {}, max = {}: expected finite numbers with min ≤ max",
                    p.min, p.max
                ));
            }
            if p.factor && p.min <= 0.0 {
                return bad(format!(
                    "{at}.min = {}: a factor must be > 0 (it multiplies the preset's value)",
                    p.min
                ));
            }
            match p.distribution {
                Distribution::Normal => {
                    let (Some(mean), Some(sd)) = (p.mean, p.sd) else {
                        return bad(format!("{at}: a normal distribution needs `mean` and `sd`"));
                    };
                    if !(mean.is_finite() && sd.is_finite() && sd > 0.0) {
                        return bad(format!(
                            "{at}: mean = {mean}, sd = {sd}: expected a finite mean and sd > 0"
                        ));
                    }
                }
                Distribution::Uniform => {
                    if p.mean.is_some() || p.sd.is_some() {
                        return bad(format!(
                            "{at}: `mean`/`sd` belong to a normal distribution, not a uniform one"
                        ));
                    }
                }
            }
            for path in &p.paths {
                require_used_by_model(setup, path)
                    .map_err(|e| RobustnessError::Invalid(format!("{at}.paths: {e}")))?;
            }
        }
        Ok(())
    }

    /// The variants' samples, one row per variant, one column per parameter (factors or values).
    pub fn samples(&self) -> Vec<Vec<f64>> {
        let mut rng = SplitMix64::new(self.seed);
        latin_hypercube(&mut rng, self.samples, self.params.len())
            .into_iter()
            .map(|u| {
                self.params
                    .iter()
                    .zip(u)
                    .map(|(p, u)| p.sample(u))
                    .collect()
            })
            .collect()
    }

    /// The setup of one variant: `setup` with each parameter's sample applied, validated
    /// together.
    pub fn variant(&self, setup: &Setup, sample: &[f64]) -> Result<Setup, String> {
        let mut edits: Vec<(&str, f64)> = Vec::new();
        for (p, &v) in self.params.iter().zip(sample) {
            for path in &p.paths {
                let value = if p.factor {
                    get_param(setup, path).map_err(|e| e.to_string())? * v
                } else {
                    v
                };
                edits.push((path.as_str(), value));
            }
        }
        set_params(setup, &edits).map_err(|e| e.to_string())
    }
}

/// The standard normal quantile Φ⁻¹(p) for 0 < p < 1 (±∞ at the ends): Acklam's rational
/// approximation (relative error 1.2e-9) refined by one Halley step on Φ, which brings it to
/// about machine precision.
pub fn norm_quantile(p: f64) -> f64 {
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const P_LOW: f64 = 0.024_25;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    let x = if p < P_LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p <= 1.0 - P_LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    };
    // Halley: e = Φ(x) − p, u = e·√(2π)·exp(x²/2).
    let e = norm_cdf(x) - p;
    let u = e * (std::f64::consts::TAU).sqrt() * (0.5 * x * x).exp();
    x - u / (1.0 + 0.5 * x * u)
}

/// The `q` quantile (0…1) of sorted values by linear interpolation between order statistics
/// (Hyndman & Fan type 7, the default of R and NumPy). `None` for no values.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// The spread of one figure over the variants that gave it a value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spread {
    /// How many variants gave a value.
    pub values: usize,
    pub min: Option<f64>,
    pub p5: Option<f64>,
    pub median: Option<f64>,
    pub p95: Option<f64>,
    pub max: Option<f64>,
}

impl Spread {
    pub fn of(values: impl Iterator<Item = f64>) -> Self {
        let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        Self {
            values: v.len(),
            min: v.first().copied(),
            p5: quantile(&v, 0.05),
            median: quantile(&v, 0.5),
            p95: quantile(&v, 0.95),
            max: v.last().copied(),
        }
    }
}

/// One metric over the variants.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricSpread {
    pub id: String,
    pub name: String,
    pub unit: String,
    #[serde(flatten)]
    pub spread: Spread,
    /// Variants whose metric was refused (or whose evaluation failed).
    pub refused: usize,
    /// The share of all variants within the target (refused and undecided ones are not
    /// within); `None` for a metric without a target.
    pub within_share: Option<f64>,
    pub target_min: Option<f64>,
    pub target_max: Option<f64>,
}

/// One variant's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantOutcome {
    /// Its sample per parameter (factor or value, as the spec says).
    pub sample: Vec<f64>,
    pub cost: Option<f64>,
    /// Per catalogue metric, in catalogue order.
    pub metrics: Vec<Option<f64>>,
    #[serde(skip)]
    pub within: Vec<Option<bool>>,
    pub error: Option<String>,
}

/// The result of a robustness study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustnessReport {
    pub samples: usize,
    pub seed: u64,
    /// The parameters' labels, in sample order.
    pub params: Vec<String>,
    /// Variants whose evaluation did not run (invalid setup, model error).
    pub failed: usize,
    /// The cost J over the variants; `p95` is what robust tuning minimises.
    pub cost: Spread,
    pub metrics: Vec<MetricSpread>,
    pub variants: Vec<VariantOutcome>,
}

/// Runs every variant of `spec` on `setup`, `workers` evaluations at a time. `on_variant(done,
/// total)` is called as each finishes. The report does not depend on `workers` or on the order
/// the variants finish in.
pub fn run_robustness(
    setup: &Setup,
    spec: &RobustnessSpec,
    evaluator: Evaluator,
    options: &EvalOptions,
    workers: usize,
    on_variant: &mut dyn FnMut(usize, usize),
) -> Result<RobustnessReport, RobustnessError> {
    spec.check(setup)?;
    let samples = spec.samples();
    let total = samples.len();
    let work = |(k, sample): (usize, Vec<f64>)| -> (usize, Result<VariantOutcome, EvalError>) {
        let outcome = match spec.variant(setup, &sample) {
            Err(why) => Ok(failed(sample, why)),
            Ok(variant) => match evaluator(&variant, options, &|_| {}) {
                Ok(eval) => Ok(outcome_of(sample, &eval)),
                Err(EvalError::Cancelled) => Err(EvalError::Cancelled),
                Err(e) => Ok(failed(sample, e.to_string())),
            },
        };
        (k, outcome)
    };
    let mut slots: Vec<Option<VariantOutcome>> = vec![None; total];
    let mut done = 0;
    let mut cancelled = false;
    for_each_concurrent(
        samples.into_iter().enumerate(),
        workers,
        &work,
        &mut |(k, outcome)| match outcome {
            Ok(o) => {
                slots[k] = Some(o);
                done += 1;
                on_variant(done, total);
            }
            Err(_) => cancelled = true,
        },
    );
    if cancelled || options.cancel.is_cancelled() {
        return Err(RobustnessError::Cancelled);
    }
    let variants: Vec<VariantOutcome> = slots.into_iter().flatten().collect();
    Ok(report(spec, &setup.targets, variants))
}

fn failed(sample: Vec<f64>, why: String) -> VariantOutcome {
    VariantOutcome {
        sample,
        cost: None,
        metrics: vec![None; CATALOGUE.len()],
        within: vec![None; CATALOGUE.len()],
        error: Some(why),
    }
}

fn outcome_of(sample: Vec<f64>, eval: &Evaluation) -> VariantOutcome {
    let find = |id: &str| eval.metrics.iter().find(|m| m.id == id);
    VariantOutcome {
        sample,
        cost: eval.cost,
        metrics: CATALOGUE
            .iter()
            .map(|d| find(d.id).and_then(|m| m.value))
            .collect(),
        within: CATALOGUE
            .iter()
            .map(|d| find(d.id).and_then(|m| m.within))
            .collect(),
        error: None,
    }
}

/// The spreads of the variants' outcomes (in variant order, so the result is deterministic).
fn report(
    spec: &RobustnessSpec,
    targets: &std::collections::BTreeMap<String, Target>,
    variants: Vec<VariantOutcome>,
) -> RobustnessReport {
    let n = variants.len();
    let metrics = CATALOGUE
        .iter()
        .enumerate()
        .map(|(k, def)| {
            let target = targets.get(def.id);
            let within = variants
                .iter()
                .filter(|v| v.within[k] == Some(true))
                .count();
            let spread = Spread::of(variants.iter().filter_map(|v| v.metrics[k]));
            MetricSpread {
                id: def.id.to_owned(),
                name: def.name.to_owned(),
                unit: def.unit.to_owned(),
                refused: n - spread.values,
                spread,
                within_share: target.map(|_| within as f64 / n.max(1) as f64),
                target_min: target.and_then(Target::lower),
                target_max: target.and_then(Target::upper),
            }
        })
        .collect();
    RobustnessReport {
        samples: n,
        seed: spec.seed,
        params: spec.params.iter().map(|p| p.label().to_owned()).collect(),
        failed: variants.iter().filter(|v| v.error.is_some()).count(),
        cost: Spread::of(variants.iter().filter_map(|v| v.cost)),
        metrics,
        variants,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use epas_core::setup::load::default_setup;

    #[test]
    fn the_normal_quantile_inverts_the_cdf() {
        for k in 1..2000 {
            let p = k as f64 / 2000.0;
            let x = norm_quantile(p);
            assert!(
                (norm_cdf(x) - p).abs() < 1e-14,
                "p = {p}: Φ({x}) = {}",
                norm_cdf(x)
            );
        }
        assert_eq!(norm_quantile(0.5), 0.0);
        assert!((norm_quantile(0.975) - 1.959_963_984_540_054).abs() < 1e-12);
        assert!((norm_quantile(1e-10) + 6.361_340_902_404_056).abs() < 1e-9);
        assert_eq!(norm_quantile(0.0), f64::NEG_INFINITY);
    }

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), Some(3.0));
        assert_eq!(quantile(&v, 0.0), Some(1.0));
        assert_eq!(quantile(&v, 1.0), Some(5.0));
        // h = 4 × 0.95 = 3.8: 4 + 0.8 × (5 − 4).
        assert!((quantile(&v, 0.95).unwrap() - 4.8).abs() < 1e-15);
        assert_eq!(quantile(&[], 0.5), None);
        let s = Spread::of([3.0, f64::NAN, 1.0, 2.0].into_iter());
        assert_eq!(
            (s.values, s.min, s.median, s.max),
            (3, Some(1.0), Some(2.0), Some(3.0))
        );
    }

    fn spec(distribution: Distribution, samples: usize) -> RobustnessSpec {
        RobustnessSpec {
            params: vec![VariantParam {
                label: None,
                paths: vec!["vehicle.mass_kg".to_owned()],
                distribution,
                factor: true,
                min: 0.9,
                max: 1.2,
                mean: (distribution == Distribution::Normal).then_some(1.0),
                sd: (distribution == Distribution::Normal).then_some(0.1),
            }],
            samples,
            seed: 7,
        }
    }

    #[test]
    fn latin_hypercube_samples_fill_each_stratum_once() {
        let n = 200;
        let s = spec(Distribution::Uniform, n).samples();
        let mut strata = vec![0; n];
        for row in &s {
            let u = (row[0] - 0.9) / 0.3;
            strata[((u * n as f64) as usize).min(n - 1)] += 1;
        }
        assert!(strata.iter().all(|&c| c == 1), "{strata:?}");
        // The same seed, the same variants.
        assert_eq!(s, spec(Distribution::Uniform, n).samples());
    }

    #[test]
    fn a_truncated_normal_stays_in_bounds_with_its_mean_and_spread() {
        let n = 20_000;
        let s: Vec<f64> = spec(Distribution::Normal, n)
            .samples()
            .into_iter()
            .map(|r| r[0])
            .collect();
        assert!(s.iter().all(|&x| (0.9..=1.2).contains(&x)));
        // N(1, 0.1) truncated to [0.9, 1.2] (a = −1, b = 2): mean 1 + 0.1·(φ(a) − φ(b))/Z,
        // Z = Φ(2) − Φ(−1) = 0.818595.
        let phi = |z: f64| (-0.5 * z * z).exp() / std::f64::consts::TAU.sqrt();
        let z = norm_cdf(2.0) - norm_cdf(-1.0);
        let mean_expected = 1.0 + 0.1 * (phi(-1.0) - phi(2.0)) / z;
        let mean = s.iter().sum::<f64>() / n as f64;
        assert!(
            (mean - mean_expected).abs() < 1e-4,
            "{mean} vs {mean_expected}"
        );
        let median = quantile(
            &{
                let mut v = s.clone();
                v.sort_by(f64::total_cmp);
                v
            },
            0.5,
        )
        .unwrap();
        // The median of the truncated law: Φ⁻¹(Φ(a) + Z/2).
        let median_expected = 1.0 + 0.1 * norm_quantile(norm_cdf(-1.0) + 0.5 * z);
        assert!(
            (median - median_expected).abs() < 1e-4,
            "{median} vs {median_expected}"
        );
    }

    #[test]
    fn a_variant_multiplies_every_path_of_a_factor() {
        let setup = default_setup().unwrap();
        let spec = RobustnessSpec {
            params: vec![VariantParam {
                label: Some("rack friction".to_owned()),
                paths: vec![
                    "steering.friction.coulomb_n".to_owned(),
                    "steering.friction.static_n".to_owned(),
                ],
                distribution: Distribution::Uniform,
                factor: true,
                min: 0.8,
                max: 1.2,
                mean: None,
                sd: None,
            }],
            samples: 3,
            seed: 1,
        };
        spec.check(&setup).unwrap();
        let v = spec.variant(&setup, &[1.1]).unwrap();
        assert_eq!(
            v.steering.friction.coulomb_n,
            setup.steering.friction.coulomb_n * 1.1
        );
        assert_eq!(
            v.steering.friction.static_n,
            setup.steering.friction.static_n * 1.1
        );
    }

    #[test]
    fn bad_specs_name_the_field_and_the_allowed_range() {
        let setup = default_setup().unwrap();
        let check = |f: &dyn Fn(&mut RobustnessSpec)| {
            let mut s = spec(Distribution::Normal, 10);
            f(&mut s);
            s.check(&setup).unwrap_err().to_string()
        };
        assert!(check(&|s| s.samples = 0).contains("samples = 0: expected 1 ≤ value ≤ 1000000"));
        assert!(check(&|s| s.params[0].sd = Some(0.0)).contains("params[0]: mean = 1, sd = 0"));
        assert!(check(&|s| s.params[0].mean = None).contains("needs `mean` and `sd`"));
        assert!(check(&|s| s.params[0].min = 2.0).contains("params[0]: min = 2, max = 1.2"));
        assert!(
            check(&|s| s.params[0].min = -1.0).contains("params[0].min = -1: a factor must be > 0")
        );
        assert!(
            check(&|s| s.params[0].paths = vec!["vehicle.nope".into()]).contains("params[0].paths")
        );
        assert!(check(&|s| s.params.clear()).contains("at least one parameter"));
        RobustnessSpec::production()
            .expect("the shipped spec reads")
            .check(&setup)
            .expect("and fits the default preset");
    }
}

//! EGO benchmark of docs/optimiser.md: runs `optimise::Ego` from every `PROBLEM_seedNN.csv` design in a
//! directory and reports success rate, median evaluations to tolerance, optimiser CPU time per
//! iteration and a bit-for-bit determinism check (1-thread run vs 2-thread run of every seed).
//!
//! Conventions: evaluations to tolerance count the design; an unsolved run counts as
//! design + budget + 1 (one more than the evaluations it was allowed). The time of an iteration
//! is the optimiser's own work for it, objective excluded: the `tell` that refitted the
//! surrogate it uses plus the `ask` that searched the infill; timed on a one-thread rayon pool.
//!
//! With `--batch Q` the optimiser proposes Q points per round ([`Ego::ask_batch`]), told in
//! order; evaluations to tolerance still count single evaluations, and the rounds to tolerance
//! (what a parallel evaluator waits for) are reported beside them. The time of a round is its
//! `ask_batch` plus the `tell` that refitted the surrogate before it.
//!
//! `cargo run --release --no-default-features --example ego_bench -- --problem branin --designs ../shared/data/ego-designs [--batch 2] [--json]`

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Parser, ValueEnum};
use epas_tuner::optimise::{BatchFantasy, Ego, EgoConfig, InitialDesign, Kernel, Problem};

#[derive(Debug, Clone, Copy, ValueEnum)]
enum KernelArg {
    Se,
    Matern52,
}

#[derive(Parser, Debug)]
#[command(about = "EGO benchmark (EGO.md protocol)")]
struct Args {
    /// branin | goldstein_price | hartmann3 | hartmann6
    #[arg(long)]
    problem: String,
    /// Directory holding PROBLEM_seedNN.csv designs (unit-cube rows).
    #[arg(long)]
    designs: PathBuf,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Correlation kernel.
    #[arg(long, value_enum, default_value = "se")]
    kernel: KernelArg,
    /// Model the log of the cost.
    #[arg(long)]
    log_transform: bool,
    /// Only the first N seeds (all when omitted).
    #[arg(long)]
    seeds: Option<usize>,
    /// Every N-th infill is local around the incumbent (0 = never).
    #[arg(long, default_value_t = 2)]
    local_every: usize,
    /// Half-width (unit cube) of the local box.
    #[arg(long, default_value_t = 0.1)]
    local_radius: f64,
    /// Space-filling infill candidates per dimension.
    #[arg(long, default_value_t = 200)]
    candidates_per_dim: usize,
    /// Gradient refinements of the infill from the best candidates.
    #[arg(long, default_value_t = 4)]
    refine_starts: usize,
    /// Full multistart hyper-parameter refit every N refits.
    #[arg(long, default_value_t = 5)]
    full_refit_every: usize,
    /// Do not bar global steps from the incumbent's basin when stalled.
    #[arg(long)]
    no_escape: bool,
    /// Scaled squared distance Σθ(x−c)² per dimension that bounds the incumbent's basin.
    #[arg(long, default_value_t = 0.5)]
    basin_extent_per_dim: f64,
    /// Evaluations without improvement after which the search counts as stalled.
    #[arg(long, default_value_t = 3)]
    stall_window: usize,
    /// Plain maximum-likelihood θ (no ln θ prior).
    #[arg(long)]
    no_prior: bool,
    /// Skip the 2-thread rerun (tuning only; `deterministic` is then not checked).
    #[arg(long)]
    no_check: bool,
    /// Print one line per seed.
    #[arg(long)]
    verbose: bool,
    /// Points proposed per round (constant-liar / Kriging-believer batch).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=8))]
    batch: u64,
    /// Constant liar (min) fantasies for the batch instead of the Kriging believer.
    #[arg(long)]
    constant_liar: bool,
}

struct RunResult {
    evals_to_tol: Option<usize>,
    /// Rounds (batches) until the one that reached tolerance, design rounds included.
    rounds_to_tol: Option<usize>,
    best: f64,
    iter_ms: Vec<f64>,
    ask_ms: Vec<f64>,
    /// Evaluations to reach gaps 1, 1e-1, 1e-2 (diagnostics).
    milestones: [Option<usize>; 3],
    trace: Vec<u64>,
}

fn read_design(path: &Path, d: usize) -> Result<Vec<Vec<f64>>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {path:?}"))?;
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let parsed: Result<Vec<f64>, _> = line.split(',').map(|s| s.trim().parse()).collect();
        match parsed {
            Ok(r) if r.len() == d => rows.push(r),
            // A header row is allowed on the first line only.
            Err(_) if i == 0 => continue,
            _ => bail!("{path:?} line {}: expected {d} numbers", i + 1),
        }
    }
    if rows.is_empty() {
        bail!("{path:?}: no design rows");
    }
    Ok(rows)
}

fn run(problem: &Problem, args: &Args, seed: u64, design_unit: &[Vec<f64>]) -> Result<RunResult> {
    let mut config = EgoConfig::new(problem.bounds.clone(), seed);
    config.initial_design =
        InitialDesign::Given(design_unit.iter().map(|u| problem.from_unit(u)).collect());
    config.kernel = match args.kernel {
        KernelArg::Se => Kernel::SquaredExponential,
        KernelArg::Matern52 => Kernel::Matern52,
    };
    config.log_transform = args.log_transform;
    config.local_every = args.local_every;
    config.escape_stall = !args.no_escape;
    if args.no_prior {
        config.theta_prior = None;
    }
    config.candidates_per_dim = args.candidates_per_dim;
    config.refine_starts = args.refine_starts;
    config.full_refit_every = args.full_refit_every;
    config.local_radius = args.local_radius;
    config.basin_extent_per_dim = args.basin_extent_per_dim;
    config.stall_window = args.stall_window;
    if args.constant_liar {
        config.batch_fantasy = BatchFantasy::ConstantLiarMin;
    }
    let total = design_unit.len() + problem.budget;
    let mut ego = Ego::new(config)?;
    let mut evals_to_tol = None;
    let mut rounds_to_tol = None;
    let mut best = f64::INFINITY;
    let mut iter_ms = Vec::new();
    let mut ask_times = Vec::new();
    let mut milestones = [None; 3];
    let mut trace = Vec::new();
    let mut last_tell_ms = 0.0;
    let mut k = 0;
    let mut round = 0;
    while k < total {
        let q = (args.batch as usize).min(total - k);
        let t0 = Instant::now();
        let batch = ego.ask_batch(q)?;
        let ask_ms = t0.elapsed().as_secs_f64() * 1e3;
        round += 1;
        if batch
            .iter()
            .any(|s| s.kind == epas_tuner::optimise::SuggestionKind::Infill)
        {
            iter_ms.push(last_tell_ms + ask_ms);
            ask_times.push(ask_ms);
        }
        for s in &batch {
            let y = problem.eval(&s.x);
            let t1 = Instant::now();
            let report = ego.tell(&s.x, y)?;
            last_tell_ms = t1.elapsed().as_secs_f64() * 1e3;
            best = best.min(y);
            if args.verbose && std::env::var_os("EGO_BENCH_THETA").is_some() && k % 10 == 0 {
                eprintln!(
                    "  eval {k}: y {y:.4} best {best:.4} theta {:.3?} ll {:?}",
                    report.theta, report.log_likelihood
                );
            }
            for (m, g) in milestones.iter_mut().zip([1.0, 1e-1, 1e-2]) {
                if m.is_none() && y - problem.f_star <= g {
                    *m = Some(k + 1);
                }
            }
            if evals_to_tol.is_none() && problem.solved(y) {
                evals_to_tol = Some(k + 1);
                rounds_to_tol = Some(round);
            }
            trace.extend(s.x.iter().map(|v| v.to_bits()));
            trace.push(y.to_bits());
            trace.extend(report.theta.iter().map(|v| v.to_bits()));
            k += 1;
        }
    }
    Ok(RunResult {
        evals_to_tol,
        rounds_to_tol,
        best,
        iter_ms,
        ask_ms: ask_times,
        milestones,
        trace,
    })
}

fn median_of(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len();
    if m == 0 {
        f64::NAN
    } else if m % 2 == 1 {
        v[m / 2]
    } else {
        0.5 * (v[m / 2 - 1] + v[m / 2])
    }
}

fn mean_p95(times: &mut [f64]) -> (f64, f64) {
    times.sort_by(f64::total_cmp);
    let mean = times.iter().sum::<f64>() / times.len().max(1) as f64;
    let p95 = if times.is_empty() {
        0.0
    } else {
        times[((0.95 * times.len() as f64).ceil() as usize).clamp(1, times.len()) - 1]
    };
    (mean, p95)
}

fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    Ok(rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?)
}

fn main() -> Result<()> {
    let args = Args::parse();
    let Some(problem) = Problem::by_name(&args.problem) else {
        bail!(
            "unknown problem {:?} (branin, goldstein_price, hartmann3, hartmann6)",
            args.problem
        );
    };
    let prefix = format!("{}_seed", problem.name);
    let mut files: Vec<(u64, PathBuf)> = Vec::new();
    for entry in std::fs::read_dir(&args.designs)
        .with_context(|| format!("reading directory {:?}", args.designs))?
    {
        let path = entry?.path();
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        if let Some(rest) = name.strip_prefix(&prefix)
            && let Some(num) = rest.strip_suffix(".csv")
            && let Ok(seed) = num.parse::<u64>()
        {
            files.push((seed, path));
        }
    }
    files.sort();
    if let Some(n) = args.seeds {
        files.truncate(n);
    }
    if files.is_empty() {
        bail!("no {prefix}NN.csv files in {:?}", args.designs);
    }
    let one = pool(1)?;
    let two = pool(2)?;
    let mut evals = Vec::new();
    let mut rounds = Vec::new();
    let mut solved = 0usize;
    let mut times = Vec::new();
    // The overhead targets are stated for ≤ 2d+1+60 points: the first 60 iterations.
    let mut times_first60 = Vec::new();
    let mut deterministic = true;
    let design_len = read_design(&files[0].1, problem.dim())?.len();
    let unsolved = design_len + problem.budget + 1;
    let q = args.batch as usize;
    let unsolved_rounds = (design_len + problem.budget).div_ceil(q) + 1;
    for (seed, path) in &files {
        let design = read_design(path, problem.dim())?;
        let a = one.install(|| run(&problem, &args, *seed, &design))?;
        let same = if args.no_check {
            false
        } else {
            let b = two.install(|| run(&problem, &args, *seed, &design))?;
            a.trace == b.trace
        };
        deterministic &= same;
        if let Some(e) = a.evals_to_tol {
            solved += 1;
            evals.push(e as f64);
        } else {
            evals.push((design.len() + problem.budget + 1) as f64);
        }
        rounds.push(a.rounds_to_tol.unwrap_or(unsolved_rounds) as f64);
        if args.verbose {
            eprintln!(
                "seed {seed:02}: evals {:>4} rounds {:>4} best {:.6} (gap {:.2e}) mean {:.2} ms (ask {:.2}) identical {same} gaps 1/.1/.01 at {:?}",
                a.evals_to_tol.map_or("-".to_string(), |e| e.to_string()),
                a.rounds_to_tol.map_or("-".to_string(), |e| e.to_string()),
                a.best,
                a.best - problem.f_star,
                a.iter_ms.iter().sum::<f64>() / a.iter_ms.len().max(1) as f64,
                a.ask_ms.iter().sum::<f64>() / a.ask_ms.len().max(1) as f64,
                a.milestones
            );
        }
        times_first60.extend(a.iter_ms.iter().take(60).copied());
        times.extend(a.iter_ms);
    }
    let m = evals.len();
    let median = median_of(&mut evals);
    let median_rounds = median_of(&mut rounds);
    let (cpu_mean, p95) = mean_p95(&mut times);
    let (cpu_mean_60, p95_60) = mean_p95(&mut times_first60);
    let success_rate = solved as f64 / m as f64;
    if args.json {
        let obj = serde_json::json!({
            "problem": problem.name,
            "seeds": m,
            "success_rate": success_rate,
            "median_evaluations": median,
            "batch": q,
            "median_rounds": median_rounds,
            "cpu_ms_mean": cpu_mean,
            "cpu_ms_p95": p95,
            "deterministic": deterministic,
            "cpu_ms_mean_first60": cpu_mean_60,
            "cpu_ms_p95_first60": p95_60,
        });
        println!("{obj}");
    } else {
        println!(
            "problem {} ({} seeds, design {} + budget {}, unsolved counts {unsolved})",
            problem.name, m, design_len, problem.budget
        );
        println!(
            "success rate        {:.0} % ({solved}/{m})",
            100.0 * success_rate
        );
        println!("median evaluations  {median}");
        println!(
            "median rounds       {median_rounds} (batch {q}, unsolved counts {unsolved_rounds})"
        );
        println!("cpu ms / round      mean {cpu_mean:.2}  p95 {p95:.2}");
        println!(
            "  first 60 (≤ {} points)  mean {cpu_mean_60:.2}  p95 {p95_60:.2}",
            design_len + 60
        );
        println!("deterministic       {deterministic} (1 vs 2 rayon threads, full traces)");
    }
    Ok(())
}

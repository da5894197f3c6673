//! What the benchmark examples share: the median they print and their `--name N` options.

/// The median of `v` (the upper one of an even count); `v` must not be empty.
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The count after `name` (e.g. `--runs`) on the command line, `None` if the option is absent;
/// an error naming the option if what follows it is not a whole number of at least 1.
pub fn count_arg(name: &str) -> anyhow::Result<Option<usize>> {
    match std::env::args().skip_while(|a| a != name).nth(1) {
        None => Ok(None),
        Some(text) => match text.parse::<usize>() {
            Ok(n) if n >= 1 => Ok(Some(n)),
            _ => anyhow::bail!("{name}: expected a whole number of at least 1, found `{text}`"),
        },
    }
}

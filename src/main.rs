//! The `epas-tuner` binary: the GUI by default, and the headless CLI of docs/architecture.md §3.
//! Exit codes: 0 success, 1 runtime failure, 2 bad input (with a message naming the file,
//! the field path and what was expected).

mod cli;

fn main() {
    std::process::exit(cli::run());
}

//! `frontier-nav`: every job of the project behind one binary (one module per subcommand).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod bench;
mod compare;
mod conformance;
mod demo;
mod eval;
mod eval_global;
mod eval_local;
mod explore;
mod figure;
mod generate;
mod global_figures;
mod plot;
mod render;
mod train;
mod util;

/// mimalloc keeps big tensor buffers cached instead of returning them to the OS each step.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Learned frontier selection for exploring unseen gridworlds (MiniGrid-compatible, in Rust).
#[derive(Parser)]
#[command(name = "frontier-nav", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Explore a FourRooms layout with the best explorer available and write demo.gif.
    Demo(demo::Args),
    /// Replay MiniGrid reference traces and report the first mismatch of each failing case.
    Conformance(conformance::Args),
    /// Render an environment (or a text map) to PNG.
    Render(render::Args),
    /// Measure throughput (`bench env`, `bench explore`).
    Bench(bench::Args),
    /// Run an explorer over many layouts and report steps to coverage.
    Explore(explore::Args),
    /// Compare two explorers on the same seeds (`explore --episodes-out` files), paired.
    Compare(compare::Args),
    /// Generate datasets (`generate expert`).
    Generate(generate::Args),
    /// Train a policy (`train global`, `train local`, `train frontier`).
    #[command(subcommand)]
    Train(train::What),
    /// Evaluate a policy (`eval global`, `eval local`).
    #[command(subcommand)]
    Eval(eval::What),
    /// Plot exploration curves (`plot explore`) and training curves (`plot run`) to PNG.
    #[command(subcommand)]
    Plot(plot::What),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Demo(a) => demo::run(a),
        Command::Conformance(a) => conformance::run(a),
        Command::Render(a) => render::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Explore(a) => explore::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Generate(a) => generate::run(a),
        Command::Train(a) => train::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Plot(a) => plot::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", error_chain(&e));
            ExitCode::from(2)
        }
    }
}

/// The error and its causes joined by `: `, skipping a cause whose text the message already ends
/// with (library errors that print their source *and* expose it would otherwise say it twice).
fn error_chain(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.ends_with(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

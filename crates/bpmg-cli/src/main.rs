//! `bpmg`: inspect motion data, build body part motion graphs, synthesise and evaluate
//! transitions. Results go to stdout; progress and logs to stderr.

mod cmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Body part motion graphs: fast-response transitions between locomotion behaviours.
#[derive(Debug, Parser)]
#[command(name = "bpmg", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Show the skeleton (joints and body parts) and clips of motion files or folders, or the
    /// statistics of a saved graph file (.bpmg).
    Info(cmd::info::InfoArgs),
    /// Write the procedural locomotion data set (walk, run, long_step_walk, slow_walk) as BVH.
    Generate(cmd::generate::GenerateArgs),
    /// Build body part motion graphs (and/or the standard motion graph) and save them.
    Build(cmd::build::BuildArgs),
    /// Render a scripted sequence of behaviour requests at 60 fps into a .bvh or .glb file.
    Synth(cmd::synth::SynthArgs),
    /// Reproduce the paper's Table 1 and Table 2 (TBF, response, LM) and measure smoothness.
    Eval(cmd::eval::EvalArgs),
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_target(false)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .without_time()
        .init();
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Info(args) => cmd::info::run(args),
        Command::Generate(args) => cmd::generate::run(args),
        Command::Build(args) => cmd::build::run(args),
        Command::Synth(args) => cmd::synth::run(args),
        Command::Eval(args) => cmd::eval::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line: the whole context chain, file and line included.
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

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
    /// Join the partial files of a sharded build (`bpmg build --shard K/N`) into the graph
    /// file(s) a single build writes, byte for byte.
    Merge(cmd::build::MergeArgs),
    /// Render a scripted sequence of behaviour requests at 60 fps into a .bvh or .glb file.
    Synth(cmd::synth::SynthArgs),
    /// Convert motion files (.bvh, .gltf/.glb, .amc with its .asf, .fbx) to .bvh or .glb.
    Convert(cmd::convert::ConvertArgs),
    /// Reproduce the paper's Table 1 and Table 2 (TBF, response, LM) and measure smoothness.
    Eval(cmd::eval::EvalArgs),
}

fn main() -> ExitCode {
    exit_quietly_on_broken_pipe();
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
        Command::Merge(args) => cmd::build::run_merge(args),
        Command::Synth(args) => cmd::synth::run(args),
        Command::Eval(args) => cmd::eval::run(args),
        Command::Convert(args) => cmd::convert::run(args),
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

/// Makes a closed stdout (`bpmg info DIR | head`) end the process quietly, as it ends `cat`:
/// Rust ignores SIGPIPE, so a write to a closed pipe fails with EPIPE, and `println!` panics on
/// it. The hook turns exactly that panic into a successful exit; every other panic goes to the
/// default hook as before.
fn exit_quietly_on_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied());
        if message.is_some_and(|m| m.starts_with("failed printing to stdout") && m.contains("Broken pipe")) {
            std::process::exit(0);
        }
        default(info);
    }));
}

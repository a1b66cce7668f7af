//! `blindgrasp`: the command line.
//!
//! Exit status: 0 on success, 2 for bad input (arguments, scene files), 1 when the work
//! itself fails.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use blindgrasp_model::scene::Scene;
use blindgrasp_sim::SimConfig;
use blindgrasp_sim::bench::run_bench;

#[derive(Parser)]
#[command(
    name = "blindgrasp",
    version,
    about = "Find, grasp and clear objects by touch alone"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Scene files.
    Scene {
        #[command(subcommand)]
        command: SceneCommand,
    },
    /// Simulator throughput on a fixed scenario (60 simulated seconds).
    Bench {
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Subcommand)]
enum SceneCommand {
    /// Validate a scene file and summarize it.
    Check { scene: PathBuf },
}

/// A failure and the exit status it deserves.
enum Failure {
    Input(String),
    Run(anyhow::Error),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Scene {
            command: SceneCommand::Check { scene },
        } => check_scene(&scene),
        Command::Bench { json } => bench(json),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(2)
        }
        Err(Failure::Run(error)) => {
            eprintln!("error: {error:#}");
            ExitCode::from(1)
        }
    }
}

fn load_scene(path: &Path) -> Result<Scene, Failure> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
    Scene::from_toml(&text).map_err(|e| Failure::Input(format!("{}: {e}", path.display())))
}

fn check_scene(path: &Path) -> Result<(), Failure> {
    let scene = load_scene(path)?;
    println!(
        "{}: valid; seed {}, time limit {} s, {} object(s)",
        path.display(),
        scene.seed,
        scene.time_limit_s,
        scene.objects.len()
    );
    for (i, object) in scene.objects.iter().enumerate() {
        println!(
            "  object[{i}] {:<16} at ({:+.3}, {:+.3}) m, yaw {:+.1}°, {:.3} kg, {:.2} m tall, friction {:.2}",
            object.model.kind.name(),
            object.x_m,
            object.y_m,
            object.yaw_rad.to_degrees(),
            object.model.mass_kg,
            object.model.height_m,
            object.model.friction
        );
    }
    let s = scene.sensors;
    println!(
        "  sensors: skin noise ±{}, skin dropout {}, F/T noise σ {} N",
        s.skin_noise, s.skin_dropout, s.ft_noise_n
    );
    Ok(())
}

fn bench(json: bool) -> Result<(), Failure> {
    let report = run_bench(SimConfig::default()).map_err(|e| Failure::Run(e.into()))?;
    if json {
        let text = serde_json::to_string_pretty(&report).map_err(|e| Failure::Run(e.into()))?;
        println!("{text}");
    } else {
        println!(
            "{:.1} simulated s in {:.2} wall s: {:.0}× real time; {} solver steps ({:.0}/s), {:.0} % of the time in free space",
            report.sim_time_s,
            report.wall_time_s,
            report.real_time_factor,
            report.physics_steps,
            report.steps_per_s,
            100.0 * report.free_space_fraction
        );
        println!(
            "the same script over an empty table: {:.0}× real time",
            report.empty_table_real_time_factor
        );
    }
    Ok(())
}

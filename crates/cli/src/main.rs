//! `blindgrasp`: the command line.
//!
//! Exit status: 0 on success, 2 for bad input (arguments, scene files), 1 when the work
//! itself fails.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use clap::{Parser, Subcommand};

use blindgrasp_experiments::campaign::{Campaign, CampaignError, Sensors};
use blindgrasp_experiments::figures::draw_figures;
use blindgrasp_experiments::identity::Identity;
use blindgrasp_experiments::planned;
use blindgrasp_experiments::protocol::Experiment;
use blindgrasp_experiments::random_tables;
use blindgrasp_experiments::records::{BadLine, RecordsError, RunRecord, Runs, lock_runs, merge};
use blindgrasp_experiments::report::{render, render_comparison};
use blindgrasp_experiments::summary::summarize;
use blindgrasp_experiments::{RunResult, Simulation, draw_trace, run_scene};
use blindgrasp_method::{Method, RunEnd, Search};
use blindgrasp_model::scene::Scene;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::{WORLD_NAMES, World};
use blindgrasp_sim::Engine;
use blindgrasp_sim::bench::run_bench;
use indicatif::{ProgressBar, ProgressStyle};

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
    /// Clear a table: the default scene is one chips can at (0, 0.6).
    Run {
        /// Scene file (TOML); the default scene when absent.
        scene: Option<PathBuf>,
        #[command(flatten)]
        method: MethodArgs,
        #[command(flatten)]
        world: WorldArg,
        #[command(flatten)]
        engine: EngineArg,
        /// Replaces the scene's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Write result.json, trace.png and method.toml (the parameters) into this folder.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print the run result as JSON instead of the summary.
        #[arg(long)]
        json: bool,
        /// Record the whole run as MCAP (open it in Foxglove, Lichtblick or Rerun).
        #[arg(long, value_name = "FILE.mcap")]
        record: Option<PathBuf>,
        /// Run on the cell this file describes (`cell check`), not in the simulator: the
        /// cell's own table, so no SCENE, --world, --seed or --record; --out gets the
        /// timeline as it happens, the method's log, method.toml and cell.toml.
        #[arg(long, value_name = "CELL.toml")]
        cell: Option<PathBuf>,
        /// With --cell: move without asking.
        #[arg(long)]
        yes: bool,
        /// With --cell: rehearse the method on the cell's model from where the arm stands
        /// (the empty table's whole scan, every motion checked for reach and clearance), and
        /// move nothing.
        #[arg(long)]
        dry_run: bool,
    },
    /// Run the paper's experiments as campaigns, resumable, into DIR/runs.jsonl; or
    /// `experiment merge OUT DIR...` to combine the runs of shards.
    Experiment {
        /// table1 | position | shape | pairs | triples | all | real (the real robot's runs) |
        /// random (random tables, ours) | merge
        name: String,
        /// For merge: OUT, then the DIRs to combine.
        paths: Vec<PathBuf>,
        #[command(flatten)]
        method: MethodArgs,
        #[command(flatten)]
        world: WorldArg,
        #[command(flatten)]
        engine: EngineArg,
        #[command(flatten)]
        options: CampaignOptions,
    },
    /// Rebuild DIR/summary.json and DIR/report.md from DIR/runs.jsonl alone.
    Report { dir: PathBuf },
    /// Campaigns side by side (Table I, Table II, lost objects by cause) into OUT.md, each
    /// column named by its folder.
    Compare {
        out: PathBuf,
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
    },
    /// Campaigns beside the paper's simulation and real-robot columns, and the trends it
    /// reports, into OUT.md (results/fidelity.md).
    Fidelity {
        out: PathBuf,
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
    },
    /// Table II with each uncertain value of the world at either end of its range, one at a
    /// time (the Table II protocols at `--reps` each, into OUT/METHOD/VARIANT, resumable),
    /// then OUT/sensitivity.md and the tornado chart OUT/tornado.png and .svg.
    Sensitivity {
        #[arg(long = "method", value_enum, required = true)]
        methods: Vec<MethodName>,
        /// Repetitions per setting.
        #[arg(long, default_value_t = 1)]
        reps: usize,
        /// Runs in parallel (default: the number of cores).
        #[arg(long)]
        jobs: Option<usize>,
        #[arg(long, default_value = "results/sensitivity")]
        out: PathBuf,
        /// A few settings of each protocol only.
        #[arg(long)]
        quick: bool,
    },
    /// Scene files.
    Scene {
        #[command(subcommand)]
        command: SceneCommand,
    },
    /// The methods' parameters.
    Method {
        #[command(subcommand)]
        command: MethodCommand,
    },
    /// The physical worlds: every value of the objects' and surfaces' physics.
    World {
        #[command(subcommand)]
        command: WorldCommand,
    },
    /// Simulator throughput on a fixed scenario (60 simulated seconds).
    Bench {
        #[command(flatten)]
        world: WorldArg,
        #[command(flatten)]
        engine: EngineArg,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// The real cell: a virtual one served, a cell file checked.
    Cell {
        #[command(subcommand)]
        command: CellCommand,
    },
}

#[derive(Subcommand)]
enum CellCommand {
    /// Serve the scene (default: one chips can) as a cell's devices until killed: a UR
    /// controller (RTDE on HOST:30004, the dashboard on 29999) taking our program's orders,
    /// the RG6's Compute Box (Modbus TCP on 5020) and the skin's topic (TCPROS on 30010).
    Serve {
        scene: Option<PathBuf>,
        #[command(flatten)]
        world: WorldArg,
        #[arg(long, default_value = "127.0.0.1")]
        host: String,
        /// Controller seconds a wall second, at most (1: a real controller's pace).
        #[arg(long, default_value_t = 1.0)]
        time_scale: f64,
        /// The controller's clock moves only as its host reads, each run through it the same
        /// every time (the host's cell file says so: --write-cell).
        #[arg(long)]
        lock_step: bool,
        /// Write the cell file that reaches this virtual cell.
        #[arg(long, value_name = "CELL.toml")]
        write_cell: Option<PathBuf>,
        /// Serve on ports the system picks (printed, and in --write-cell's file), not the
        /// standard ones: for more than one cell on a machine.
        #[arg(long, conflicts_with = "port_base")]
        any_ports: bool,
        /// Serve on five ports in a row from this one (RTDE, dashboard, script, RG6, skin),
        /// not the standard ones.
        #[arg(long, value_name = "PORT")]
        port_base: Option<u16>,
        /// Register the skin's topic with this ROS master (`http://host:11311`).
        #[arg(long, value_name = "URI")]
        ros_master: Option<String>,
        /// Keep the simulator's truth (each object's end) in this JSON file: after each
        /// client's run and every second, so a run through the network is judged too.
        #[arg(long, value_name = "FILE.json")]
        truth: Option<PathBuf>,
    },
    /// Check a cell file; with --connect, link every device (moving nothing) and print what
    /// each reads.
    Check {
        cell: PathBuf,
        #[arg(long)]
        connect: bool,
    },
    /// Move the cell's gripper alone to WIDTH_MM with at most --force-n (the arm is not
    /// linked); nothing moves without --yes or an answer on a terminal.
    Grip {
        cell: PathBuf,
        #[arg(value_name = "WIDTH_MM", allow_negative_numbers = true)]
        width_mm: f64,
        /// The most each finger pushes with, N (the RG6: up to 120).
        #[arg(long)]
        force_n: f64,
        #[arg(long)]
        yes: bool,
    },
}

#[derive(clap::Args)]
struct WorldArg {
    /// The physical world: physical (ours, the default), pyur (the paper's simulator's
    /// values), or a TOML file of `world show`'s shape (`preset = "pyur"` to start from
    /// another preset than physical).
    #[arg(long, value_name = "NAME|FILE.toml", default_value = "physical")]
    world: String,
}

#[derive(clap::Args)]
struct EngineArg {
    /// The physics engine: rapier (the default), or mujoco (a binary built with
    /// `--features mujoco` after scripts/fetch-mujoco).
    #[arg(long, value_name = "rapier|mujoco", default_value = "rapier")]
    engine: String,
}

#[derive(Subcommand)]
enum WorldCommand {
    /// Print every value of a world as TOML (a file of that shape overrides any of them).
    Show {
        #[arg(value_name = "NAME|FILE.toml")]
        world: String,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum MethodName {
    /// The paper's method as published: skin scan, then Algorithm 1 with the wrist force.
    Paper,
    /// Ours: the paper's pipeline with measured departures (`method show tuned`).
    Tuned,
    /// Ours, going past the paper: one low pan of the skin, a map of the table, noise-aware
    /// detection, a weighed lift, a fresh localization after a failed grasp (`method show
    /// map`).
    Map,
    /// The paper's baseline: Algorithm 1 over the whole table, no skin.
    Baseline,
}

impl MethodName {
    fn as_str(self) -> &'static str {
        match self {
            MethodName::Paper => "paper",
            MethodName::Tuned => "tuned",
            MethodName::Map => "map",
            MethodName::Baseline => "baseline",
        }
    }
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum SensorsArg {
    Lab,
    Paper,
    NoisyFt,
    SkinDropout,
}

/// How a campaign runs, and where to.
#[derive(clap::Args)]
struct CampaignOptions {
    /// Repetitions per setting (default: the paper's).
    #[arg(long)]
    reps: Option<usize>,
    /// Runs in parallel (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    #[arg(long, default_value = "results/campaign")]
    out: PathBuf,
    /// A small but complete version: a few settings of each, one repetition.
    #[arg(long)]
    quick: bool,
    /// Only slice I of N of the settings (1-based), e.g. for a Slurm job array.
    #[arg(long)]
    shard: Option<String>,
    /// The sensors every scene runs with: lab (a UR's wrist force noise, 3.6 N, as measured
    /// on a UR5's internal estimate), paper (the paper's simulator: a noise-free wrist
    /// sensor), noisy-ft (the lab's with the wrist noise doubled) or skin-dropout (the
    /// lab's losing one skin reading in ten).
    #[arg(long, value_enum, default_value_t = SensorsArg::Lab)]
    sensors: SensorsArg,
    /// Keep MCAP recordings of the runs that lost an object (failures) or of all, in DIR,
    /// named EXPERIMENT-SETTING-repN-METHOD.mcap.
    #[arg(long, num_args = 2, value_names = ["failures|all", "DIR"])]
    record: Option<Vec<String>>,
    /// Objects on each of `random`'s tables, 1 to 8 (default 5).
    #[arg(long)]
    objects: Option<usize>,
    /// Each object of `random`'s tables lying on its side with this chance, 0 to 1 in whole
    /// percent (default 0).
    #[arg(long, value_name = "P")]
    lying: Option<f64>,
    /// `random`'s objects all beside the base: centres 0.25 to 0.32 m from its axis.
    #[arg(long)]
    near_base: bool,
}

#[derive(clap::Args)]
struct MethodArgs {
    #[arg(long, value_enum, default_value_t = MethodName::Tuned)]
    method: MethodName,
    /// TOML overriding any of the method's parameters (`blindgrasp method show NAME` prints
    /// them all in that shape).
    #[arg(long)]
    config: Option<PathBuf>,
}

#[derive(Subcommand)]
enum MethodCommand {
    /// Print every parameter of a method as TOML (with `--config`, as overridden).
    Show {
        #[arg(value_enum)]
        name: MethodName,
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum SceneCommand {
    /// Validate a scene file and summarize it.
    Check {
        scene: PathBuf,
        /// The world whose masses and frictions the summary shows.
        #[command(flatten)]
        world: WorldArg,
    },
}

mod recording;

/// `println!` that ends the program quietly when stdout is gone (`run --json | head -1`)
/// instead of panicking.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(error) = writeln!(std::io::stdout(), $($arg)*) {
            stdout_failed(error);
        }
    }};
}

mod cell;

fn stdout_failed(error: std::io::Error) -> ! {
    if error.kind() == std::io::ErrorKind::BrokenPipe {
        std::process::exit(0);
    }
    eprintln!("error: stdout: {error}");
    std::process::exit(1);
}

/// `text` on one line: newlines and other control characters (from a user's own strings)
/// escaped.
fn one_line(text: &str) -> String {
    text.chars()
        .map(|c| match c {
            c if c.is_control() => c.escape_default().collect(),
            c => c.to_string(),
        })
        .collect()
}

/// A failure and the exit status it deserves.
enum Failure {
    Input(String),
    Run(anyhow::Error),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // The one description of the workcell every command below works in.
    let workcell = Arc::new(Workcell::default());
    let result = match cli.command {
        Command::Run {
            cell: Some(cell),
            scene,
            method,
            world,
            engine,
            seed,
            out,
            json,
            record,
            yes,
            dry_run,
        } => on_cell_only(
            scene.is_none()
                && world.world == "physical"
                && engine.engine == "rapier"
                && seed.is_none()
                && record.is_none(),
        )
        .and_then(|()| load_method(&workcell, &method))
        .and_then(|method| {
            let options = cell::RunOptions {
                yes,
                json,
                out: out.as_deref(),
            };
            if dry_run {
                cell::rehearse(&workcell, &cell, &method)
            } else {
                cell::run_on_cell(&workcell, &cell, &method, &options)
            }
        }),
        Command::Run { yes: true, .. } => Err(Failure::Input("--yes: only with --cell".into())),
        Command::Run { dry_run: true, .. } => {
            Err(Failure::Input("--dry-run: only with --cell".into()))
        }
        Command::Run {
            scene,
            method,
            world,
            engine,
            seed,
            out,
            json,
            record,
            ..
        } => load_simulation(&workcell, &world, &engine).and_then(|simulation| {
            run(
                &simulation,
                scene.as_deref(),
                &method,
                seed,
                out.as_deref(),
                json,
                record.as_deref(),
            )
        }),
        Command::Scene {
            command: SceneCommand::Check { scene, world },
        } => load_world(&world.world).and_then(|world| check_scene(&workcell, &world, &scene)),
        Command::Bench {
            world,
            engine,
            json,
        } => load_simulation(&workcell, &world, &engine)
            .and_then(|simulation| bench(&simulation, json)),
        Command::Cell {
            command:
                CellCommand::Serve {
                    scene,
                    world,
                    host,
                    time_scale,
                    lock_step,
                    write_cell,
                    any_ports,
                    port_base,
                    ros_master,
                    truth,
                },
        } => load_world(&world.world).and_then(|world| {
            let args = cell::ServeArgs {
                host: &host,
                time_scale,
                lock_step,
                write_cell: write_cell.as_deref(),
                any_ports,
                port_base,
                ros_master: ros_master.as_deref(),
                truth: truth.as_deref(),
            };
            cell::serve(&workcell, &world, scene.as_deref(), &args)
        }),
        Command::Cell {
            command: CellCommand::Check { cell, connect },
        } => cell::check(&workcell, &cell, connect),
        Command::Cell {
            command:
                CellCommand::Grip {
                    cell,
                    width_mm,
                    force_n,
                    yes,
                },
        } => cell::grip(&workcell, &cell, width_mm, force_n, yes),
        Command::World {
            command: WorldCommand::Show { world },
        } => show_world(&world),
        Command::Method {
            command: MethodCommand::Show { name, config },
        } => show_method(
            &workcell,
            &MethodArgs {
                method: name,
                config,
            },
        ),
        Command::Report { dir } => report(&dir),
        Command::Compare { out, dirs } => compare(&out, &dirs),
        Command::Fidelity { out, dirs } => fidelity(&out, &dirs),
        Command::Sensitivity {
            methods,
            reps,
            jobs,
            out,
            quick,
        } => sensitivity(&workcell, &methods, reps, jobs, &out, quick),
        Command::Experiment { name, paths, .. } if name == "merge" => merge_runs(&paths),
        Command::Experiment { name, paths, .. } if !paths.is_empty() => {
            Err(Failure::Input(format!(
                "unexpected argument `{}` after `experiment {name}` (only merge takes folders; the output folder is --out)",
                paths[0].display()
            )))
        }
        Command::Experiment {
            name,
            paths: _,
            method,
            world,
            engine,
            options,
        } => load_simulation(&workcell, &world, &engine)
            .and_then(|simulation| experiment(&simulation, &name, &method, options)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(message)) => {
            eprintln!("error: {}", one_line(&message));
            ExitCode::from(2)
        }
        // The errors carry their cause in their own message; `{:#}` would print it twice.
        Err(Failure::Run(error)) => {
            eprintln!("error: {}", one_line(&error.to_string()));
            ExitCode::from(1)
        }
    }
}

/// The named method with the `--config` file's overrides.
/// `run --cell` runs on the cell's own table: the simulator's options are refused.
fn on_cell_only(simulator_options_absent: bool) -> Result<(), Failure> {
    if simulator_options_absent {
        return Ok(());
    }
    Err(Failure::Input(
        "--cell: runs on the cell's own table; SCENE, --world, --seed and --record are the \
         simulator's"
            .into(),
    ))
}

fn load_method(workcell: &Workcell, args: &MethodArgs) -> Result<Method, Failure> {
    let method = Method::named(args.method.as_str()).expect("every MethodName is a preset");
    let Some(path) = &args.config else {
        return Ok(method);
    };
    let text = read_text(path).map_err(|e| Failure::Input(format!("--config {e}")))?;
    method
        .with_overrides(&text, workcell)
        .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))
}

/// The workcell in the world `--world` names, simulated by the engine `--engine` names.
fn load_simulation(
    workcell: &Arc<Workcell>,
    world: &WorldArg,
    engine: &EngineArg,
) -> Result<Simulation, Failure> {
    let world = load_world(&world.world)?;
    let names = || Engine::ALL.map(Engine::name).join(", ");
    let engine = Engine::named(&engine.engine).ok_or_else(|| {
        Failure::Input(format!(
            "--engine {}: not an engine ({})",
            engine.engine,
            names()
        ))
    })?;
    if !engine.built_in() {
        return Err(Failure::Input(format!(
            "--engine {}: this binary was built without it (scripts/fetch-mujoco, then \
             cargo build --release --features mujoco)",
            engine.name()
        )));
    }
    let mut simulation = Simulation::new(workcell, world);
    simulation.config.engine = engine;
    Ok(simulation)
}

/// A preset's name, or a world file.
fn load_world(arg: &str) -> Result<World, Failure> {
    if let Some(world) = World::named(arg) {
        return Ok(world);
    }
    let path = Path::new(arg);
    if !path.is_file() {
        return Err(Failure::Input(format!(
            "--world {arg}: neither a world ({}) nor a file",
            WORLD_NAMES.join(", ")
        )));
    }
    let text = read_text(path).map_err(|e| Failure::Input(format!("--world {e}")))?;
    let stem = path
        .file_stem()
        .map_or("file".into(), |s| s.to_string_lossy().into_owned());
    World::from_toml(&text, &stem).map_err(|e| Failure::Input(format!("{arg}: {e}")))
}

fn show_world(arg: &str) -> Result<(), Failure> {
    let world = load_world(arg)?;
    say!(
        "# world {}, parameters hash {}\n{}",
        world.name,
        world.parameters_hash(),
        world.to_toml()
    );
    Ok(())
}

fn show_method(workcell: &Workcell, args: &MethodArgs) -> Result<(), Failure> {
    let method = load_method(workcell, args)?;
    say!(
        "# method {}, parameters hash {}\n{}",
        method.name,
        method.parameters_hash(),
        method.to_toml()
    );
    Ok(())
}

/// A file's text, or why not as `PATH: problem` (a byte that is not UTF-8 by its line).
fn read_text(path: &Path) -> Result<String, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let byte = e.as_bytes()[at];
        let line =
            blindgrasp_model::params::line_of(&String::from_utf8_lossy(&e.as_bytes()[..at]), at);
        format!(
            "{}: line {line}: not UTF-8 text (byte 0x{byte:02x})",
            path.display()
        )
    })
}

fn load_scene(workcell: &Workcell, path: &Path) -> Result<Scene, Failure> {
    let text = read_text(path).map_err(Failure::Input)?;
    Scene::from_toml(&text, &workcell.cell)
        .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))
}

fn run(
    simulation: &Simulation,
    scene: Option<&Path>,
    method: &MethodArgs,
    seed: Option<u64>,
    out: Option<&Path>,
    json: bool,
    record: Option<&Path>,
) -> Result<(), Failure> {
    let workcell = &simulation.workcell;
    let mut scene = match scene {
        Some(path) => load_scene(workcell, path)?,
        None => Scene::default(),
    };
    if let Some(seed) = seed {
        scene.seed = seed;
    }
    let method = load_method(workcell, method)?;
    if let Some(dir) = out {
        std::fs::create_dir_all(dir)
            .map_err(|e| Failure::Input(format!("--out {}: {e}", dir.display())))?;
    }
    let (result, recorded) = match record {
        Some(path) => recording::run_recorded(simulation, &scene, &method, path)?,
        None => (run_scene(&scene, simulation, &method), Ok(None)),
    };
    if let Some(dir) = out {
        let text = serde_json::to_string_pretty(&result).map_err(|e| Failure::Run(e.into()))?;
        let path = dir.join("result.json");
        std::fs::write(&path, text)
            .map_err(|e| Failure::Run(anyhow::anyhow!("{}: {e}", path.display())))?;
        let path = dir.join("method.toml");
        std::fs::write(&path, method.to_toml())
            .map_err(|e| Failure::Run(anyhow::anyhow!("{}: {e}", path.display())))?;
        draw_trace(&result, workcell, &dir.join("trace.png"))
            .map_err(|e| Failure::Run(e.into()))?;
    }
    let wrote = out.map(|dir| {
        format!(
            "wrote {} (result.json, method.toml, trace.png)",
            dir.display()
        )
    });
    if json {
        let text = serde_json::to_string_pretty(&result).map_err(|e| Failure::Run(e.into()))?;
        say!("{text}");
    } else {
        print_summary(&result);
    }
    let recorded = recorded.map_err(Failure::Run)?;
    // Beside JSON on stdout, the notes go to stderr.
    for note in wrote.into_iter().chain(recorded) {
        if json {
            eprintln!("{note}");
        } else {
            say!("{note}");
        }
    }
    match &result.failure {
        Some(reason) => Err(Failure::Run(anyhow::anyhow!("the run failed: {reason}"))),
        None => Ok(()),
    }
}

fn experiment(
    simulation: &Simulation,
    name: &str,
    method: &MethodArgs,
    options: CampaignOptions,
) -> Result<(), Failure> {
    let CampaignOptions {
        reps,
        jobs,
        out,
        quick,
        shard,
        sensors,
        record,
        objects,
        lying,
        near_base,
    } = options;
    let record = recording::parse_campaign_request(record.as_deref())?;
    let experiments = match name {
        "all" => Experiment::ALL.to_vec(),
        one => vec![Experiment::from_name(one).ok_or_else(|| {
            Failure::Input(format!(
                "unknown experiment `{one}`, expected one of table1, position, shape, pairs, triples, all, real, random"
            ))
        })?],
    };
    let random_objects = match (objects, name) {
        (None, _) => random_tables::DEFAULT_OBJECTS,
        (Some(n), "random") if (1..=random_tables::MAX_OBJECTS).contains(&n) => n,
        (Some(n), "random") => {
            return Err(Failure::Input(format!(
                "--objects {n}: 1 to {} objects on a random table",
                random_tables::MAX_OBJECTS
            )));
        }
        (Some(_), other) => {
            return Err(Failure::Input(format!(
                "--objects is for `experiment random`, not `{other}`"
            )));
        }
    };
    let lying_percent = match (lying, name) {
        (None, _) => 0,
        (Some(p), "random")
            if (0.0..=1.0).contains(&p) && ((p * 100.0).round() - p * 100.0).abs() < 1e-9 =>
        {
            (p * 100.0).round() as u32
        }
        (Some(p), "random") => {
            return Err(Failure::Input(format!(
                "--lying {p}: a chance from 0 to 1 in whole percent (0.3, not 0.333)"
            )));
        }
        (Some(_), other) => {
            return Err(Failure::Input(format!(
                "--lying is for `experiment random`, not `{other}`"
            )));
        }
    };
    if near_base && name != "random" {
        return Err(Failure::Input(format!(
            "--near-base is for `experiment random`, not `{name}`"
        )));
    }
    let random_tables = random_tables::Tables {
        objects: random_objects,
        lying_percent,
        near_base,
    };
    let shard = shard.as_deref().map(parse_shard).transpose()?;
    if reps == Some(0) || jobs == Some(0) {
        return Err(Failure::Input(
            "--reps and --jobs must be at least 1".into(),
        ));
    }
    if let Some(reps) = reps.filter(|&r| r > MAX_REPETITIONS) {
        return Err(Failure::Input(format!(
            "--reps {reps}: at most {MAX_REPETITIONS} (the paper's are 5 and 10)"
        )));
    }
    output_folder("--out", &out)?;
    let method = load_method(&simulation.workcell, method)?;
    // A customized baseline is Table I's baseline too.
    let baseline = match method.config.search {
        Search::WholeTable { .. } => method.clone(),
        Search::Skin => Method::named("baseline").expect("a preset"),
    };
    let campaign = Campaign {
        experiments,
        method,
        baseline,
        sensors: Sensors::preset(match sensors {
            SensorsArg::Lab => "lab",
            SensorsArg::Paper => "paper",
            SensorsArg::NoisyFt => "noisy-ft",
            SensorsArg::SkinDropout => "skin-dropout",
        })
        .map_err(|e| Failure::Input(e.to_string()))?,
        repetitions: reps,
        quick,
        shard,
        jobs: jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        out,
        max_runs: None,
        random_tables,
        simulation: simulation.clone(),
    };
    let planned = campaign.plan().len() as u64;
    let bar = ProgressBar::new(planned);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {per_sec}, ETA {eta} ({msg})")
            .map_err(|e| Failure::Run(e.into()))?,
    );
    let on_run = |record: &RunRecord| {
        bar.inc(1);
        bar.set_message(format!("{} {}", record.experiment, record.setting));
    };
    let (progress, recordings) = match record {
        Some(request) => recording::run_campaign(&campaign, request, &on_run)?,
        None => (campaign.run(&on_run).map_err(campaign_failure)?, None),
    };
    bar.finish_and_clear();
    if let Some(note) = recordings {
        say!("{note}");
    }
    // The damaged lines are said once, by the report's reading of the runs below.
    say!(
        "{} runs planned: {} already in {}, {} run now",
        progress.planned,
        progress.already_done,
        campaign.runs_path().display(),
        progress.ran
    );
    report(&campaign.out)
}

/// A folder in use or of another campaign is the user's choice of `--out` (exit 2, as for
/// `merge`); anything else went wrong while running.
fn campaign_failure(error: CampaignError) -> Failure {
    match error {
        CampaignError::Records(RecordsError::Busy { .. })
        | CampaignError::OtherCampaign { .. }
        | CampaignError::Mixed { .. } => Failure::Input(error.to_string()),
        other => Failure::Run(other.into()),
    }
}

fn fidelity(out: &Path, dirs: &[PathBuf]) -> Result<(), Failure> {
    use blindgrasp_experiments::fidelity::{Column, render};
    let mut columns = Vec::new();
    let mut identities = String::new();
    for dir in dirs {
        let (records, identity) = campaign_records(dir)?;
        let name = dir.display().to_string();
        let identity = identity.map_or("no runs".to_string(), |id| id.to_string());
        identities += &format!("\n- {name}: {identity}");
        columns.push(Column::of(&name, records));
    }
    let provenance = format!(
        "Made by `blindgrasp fidelity {} {}` from the runs in those folders.\n{identities}",
        out.display(),
        dirs.iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
            .join(" ")
    );
    std::fs::write(out, render(&columns, &provenance))
        .map_err(|e| Failure::Input(format!("{}: {e}", out.display())))?;
    say!("wrote {}", out.display());
    Ok(())
}

fn sensitivity(
    workcell: &Arc<Workcell>,
    methods: &[MethodName],
    reps: usize,
    jobs: Option<usize>,
    out: &Path,
    quick: bool,
) -> Result<(), Failure> {
    use blindgrasp_experiments::sensitivity::{
        MethodSensitivity, PROTOCOLS, draw, render, table2, variants,
    };
    if reps == 0 || reps > MAX_REPETITIONS || jobs == Some(0) {
        return Err(Failure::Input(format!(
            "--reps must be 1..{MAX_REPETITIONS} and --jobs at least 1"
        )));
    }
    output_folder("--out", out)?;
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mut campaigns = Vec::new();
    for name in methods {
        let method = Method::named(name.as_str()).expect("every MethodName is a preset");
        for variant in variants() {
            let campaign = Campaign {
                experiments: PROTOCOLS.to_vec(),
                method: method.clone(),
                baseline: Method::named("baseline").expect("a preset"),
                sensors: variant.sensors.clone(),
                repetitions: Some(reps),
                quick,
                shard: None,
                jobs,
                out: out.join(name.as_str()).join(variant.folder()),
                max_runs: None,
                random_tables: random_tables::Tables::DEFAULT,
                simulation: Simulation::new(workcell, variant.world.clone()),
            };
            campaigns.push((name.as_str(), variant, campaign));
        }
    }
    let planned: u64 = campaigns
        .iter()
        .map(|(_, _, c)| c.plan().len() as u64)
        .sum();
    let bar = ProgressBar::new(planned);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {per_sec}, ETA {eta} ({msg})")
            .map_err(|e| Failure::Run(e.into()))?,
    );
    let mut results: Vec<MethodSensitivity> = Vec::new();
    let mut commits = std::collections::BTreeSet::new();
    for (method, variant, campaign) in &campaigns {
        bar.set_message(format!("{method} {}", variant.folder()));
        let progress = campaign.run(&|_| bar.inc(1)).map_err(campaign_failure)?;
        bar.inc(progress.already_done as u64);
        // Said by `campaign_records`, once.
        let (records, _) = campaign_records(&campaign.out)?;
        commits.extend(records.iter().filter_map(|r| r.result.view.commit.clone()));
        let table = table2(&summarize(&records));
        if results.last().is_none_or(|r| r.method != *method) {
            results.push(MethodSensitivity {
                method: method.to_string(),
                nominal: Default::default(),
                moved: Default::default(),
            });
        }
        let entry = results.last_mut().expect("pushed above");
        match variant.moved {
            None => entry.nominal = table,
            Some(moved) => {
                entry.moved.insert(moved, table);
            }
        }
    }
    bar.finish_and_clear();
    let provenance = format!(
        "Made by `blindgrasp sensitivity{} --reps {reps}{} --out {}` from the runs in its \
         folders (commits {}).",
        methods
            .iter()
            .map(|m| format!(" --method {}", m.as_str()))
            .collect::<String>(),
        if quick { " --quick" } else { "" },
        out.display(),
        commits.into_iter().collect::<Vec<_>>().join(", ")
    );
    let md = out.join("sensitivity.md");
    std::fs::write(&md, render(&results, &provenance))
        .map_err(|e| Failure::Run(anyhow::anyhow!("{}: {e}", md.display())))?;
    let (png, svg) = (out.join("tornado.png"), out.join("tornado.svg"));
    draw(&results, &png, &svg).map_err(|e| Failure::Run(anyhow::anyhow!(e)))?;
    say!(
        "wrote {}, {} and {}",
        md.display(),
        png.display(),
        svg.display()
    );
    Ok(())
}

/// `dir` made ready to write into, or the input error naming `flag`.
fn output_folder(flag: &str, dir: &Path) -> Result<(), Failure> {
    if dir.exists() && !dir.is_dir() {
        return Err(Failure::Input(format!(
            "{flag} {}: not a folder",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| Failure::Input(format!("{flag} {}: {e}", dir.display())))
}

/// Repetitions per setting a campaign may ask for: more is a typo that would plan billions of
/// runs.
const MAX_REPETITIONS: usize = 1000;

/// Summarizes DIR/runs.jsonl into DIR/summary.json and prints a line per experiment.
fn report(dir: &Path) -> Result<(), Failure> {
    let _writing = lock_runs(&runs_in(dir)?).map_err(|e| match e {
        RecordsError::Busy { .. } => Failure::Input(e.to_string()),
        other => Failure::Run(other.into()),
    })?;
    let (records, identity) = campaign_records(dir)?;
    let summary = summarize(&records);
    let text = serde_json::to_string_pretty(&summary).map_err(|e| Failure::Run(e.into()))?;
    let path = dir.join("summary.json");
    std::fs::write(&path, text)
        .map_err(|e| Failure::Run(anyhow::anyhow!("{}: {e}", path.display())))?;
    // Nothing about where or when it ran: the report rebuilds byte for byte from the runs.
    let commits: std::collections::BTreeSet<&str> = records
        .iter()
        .filter_map(|r| r.result.view.commit.as_deref())
        .collect();
    let provenance = format!(
        "From `runs.jsonl` ({} runs{}; commits {}).",
        records.len(),
        identity.map_or(String::new(), |id| format!(" of {id}")),
        if commits.is_empty() {
            "not recorded".to_string()
        } else {
            commits.into_iter().collect::<Vec<_>>().join(", ")
        }
    );
    let figures: Vec<String> = draw_figures(&summary, dir)
        .map_err(|e| Failure::Run(e.into()))?
        .iter()
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    let report_path = dir.join("report.md");
    std::fs::write(&report_path, render(&summary, &provenance, &figures))
        .map_err(|e| Failure::Run(anyhow::anyhow!("{}: {e}", report_path.display())))?;
    for (name, experiment) in &summary {
        let overall = &experiment.overall;
        say!(
            "{name}: {} runs, success {:.1} % (95 %: {:.1}–{:.1} %), {} failed runs",
            overall.runs,
            100.0 * overall.success.rate,
            100.0 * overall.success.low_95,
            100.0 * overall.success.high_95,
            overall.failed_runs
        );
    }
    say!("wrote {} and {}", path.display(), report_path.display());
    Ok(())
}

fn merge_runs(paths: &[PathBuf]) -> Result<(), Failure> {
    let [out, dirs @ ..] = paths else {
        return Err(Failure::Input(
            "usage: blindgrasp experiment merge OUT DIR...".into(),
        ));
    };
    if dirs.is_empty() {
        return Err(Failure::Input(
            "usage: blindgrasp experiment merge OUT DIR...".into(),
        ));
    }
    let (runs, bad) = merge(out, dirs).map_err(|e| Failure::Input(e.to_string()))?;
    for (path, line) in &bad {
        warn_bad_lines(path, std::slice::from_ref(line));
    }
    say!(
        "{runs} runs merged into {}",
        out.join("runs.jsonl").display()
    );
    report(out)
}

/// DIR's run records (from runs.jsonl or its .gz copy), sorted by key; bad lines said.
/// `dir`'s `runs.jsonl`, which must exist (or its .gz copy).
fn runs_in(dir: &Path) -> Result<PathBuf, Failure> {
    if !dir.is_dir() {
        return Err(Failure::Input(format!(
            "{}: not a campaign folder",
            dir.display()
        )));
    }
    let runs = dir.join("runs.jsonl");
    if Runs::exist(&runs) {
        Ok(runs)
    } else {
        Err(Failure::Input(format!(
            "{}: no such file (nor a .gz copy)",
            runs.display()
        )))
    }
}

fn stored_records(dir: &Path) -> Result<Vec<RunRecord>, Failure> {
    let runs = runs_in(dir)?;
    let stored =
        Runs::read(&runs).map_err(|e| Failure::Input(format!("{}: {e}", runs.display())))?;
    warn_bad_lines(&runs, &stored.bad_lines);
    Ok(stored.sorted_records())
}

/// A folder's records of its plan (the others said, once) and the one campaign they are runs
/// of; a folder of two is refused.
fn campaign_records(dir: &Path) -> Result<(Vec<RunRecord>, Option<Identity>), Failure> {
    let stored = stored_records(dir)?;
    let plan = planned::read(dir).map_err(|e| Failure::Input(e.to_string()))?;
    let (records, left_out) = planned::of_the_plan(stored, plan.as_ref());
    if left_out > 0 {
        eprintln!(
            "warning: {}: {left_out} runs of no plan of the folder ({}), not counted",
            dir.join("runs.jsonl").display(),
            planned::PLAN_FILE
        );
    }
    let identity = Identity::of_records(&records).map_err(|mixed| {
        Failure::Input(format!(
            "{} {mixed}: report each campaign from its own folder",
            dir.display()
        ))
    })?;
    Ok((records, identity))
}

fn compare(out: &Path, dirs: &[PathBuf]) -> Result<(), Failure> {
    let mut names = Vec::new();
    let mut summaries = Vec::new();
    let mut identities = Vec::new();
    for dir in dirs {
        let (records, identity) = campaign_records(dir)?;
        summaries.push(summarize(&records));
        identities.push(identity.map_or("no runs".to_string(), |id| id.to_string()));
        names.push(dir.file_name().map_or(dir.display().to_string(), |n| {
            n.to_string_lossy().into_owned()
        }));
    }
    std::fs::write(out, render_comparison(&names, &identities, &summaries))
        .map_err(|e| Failure::Input(format!("{}: {e}", out.display())))?;
    say!("wrote {}", out.display());
    Ok(())
}

/// Lines of a runs file that are not records: said, one line each, and left alone.
fn warn_bad_lines(path: &Path, bad: &[BadLine]) {
    for line in bad {
        eprintln!("warning: {}: {line}", path.display());
    }
}

/// `I/N`, 1 ≤ I ≤ N, as a 0-based slice index and a count.
fn parse_shard(text: &str) -> Result<(usize, usize), Failure> {
    let bad = || Failure::Input(format!("--shard {text}: expected I/N with 1 ≤ I ≤ N"));
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if i == 0 || i > n {
        return Err(bad());
    }
    Ok((i - 1, n))
}

fn print_summary(result: &RunResult) {
    say!(
        "{} method, seed {}: {} of {} object(s) in the basket after {:.1} simulated s ({:.1} s wall), {}",
        result.method,
        result.seed,
        result.objects_in_basket,
        result.objects_total,
        result.sim_time_s,
        result.wall_time_s,
        match &result.end {
            RunEnd::Completed => "scan completed".to_string(),
            RunEnd::TimeLimit => "time limit reached".to_string(),
            RunEnd::Failed { reason } => format!("failed: {reason}"),
        }
    );
    for object in &result.objects {
        let found = match object.localization_error_m {
            Some(error) => format!("found ({:.0} mm off)", error * 1e3),
            None => "not found".to_string(),
        };
        let fate = match object.time_in_basket_s {
            Some(t) if object.pushed_in => {
                format!("in the basket at {t:.1} s (pushed off the table, not placed)")
            }
            Some(t) => format!("in the basket at {t:.1} s"),
            None if object.off_table => format!(
                "off the table, on the floor at ({:+.3}, {:+.3})",
                object.final_x, object.final_y
            ),
            None => format!(
                "left at ({:+.3}, {:+.3}, {:+.3})",
                object.final_x, object.final_y, object.final_z
            ),
        };
        let judged = match &object.problem {
            None => format!("outcome {}", record_name(&object.outcome)),
            Some(problem) => format!(
                "outcome {}; first problem {} at {:.1} s ({})",
                record_name(&object.outcome),
                problem.cause.name(),
                problem.time_s,
                record_name(&problem.phase)
            ),
        };
        say!(
            "  {:<16} at ({:+.3}, {:+.3}) yaw {:+.0}°: {found}, {} grasp attempt(s), {fate}; {judged}",
            object.kind,
            object.x,
            object.y,
            object.yaw_deg,
            object.grasp_attempts
        );
    }
}

/// A value's name as the run records write it (`standing_on_table`).
fn record_name(value: &impl serde::Serialize) -> String {
    serde_json::to_value(value)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

fn check_scene(workcell: &Workcell, world: &World, path: &Path) -> Result<(), Failure> {
    let scene = load_scene(workcell, path)?;
    say!(
        "{}: valid; seed {}, time limit {} s, {} object(s)",
        path.display(),
        scene.seed,
        scene.time_limit_s,
        scene.objects.len()
    );
    for (i, object) in scene.objects.iter().enumerate() {
        let physics = world.object(object);
        let stance = if object.lying { "long, lying" } else { "tall" };
        say!(
            "  object[{i}] {:<16} at ({:+.3}, {:+.3}) m, yaw {:+.1}°, {:.3} kg, {:.2} m {stance}, friction {:.2}",
            object.model.kind.name(),
            object.x_m,
            object.y_m,
            object.yaw_rad.to_degrees(),
            physics.mass_kg,
            object.model.height_m,
            physics.surface.friction
        );
    }
    let s = scene.sensors;
    say!(
        "  sensors: skin noise ±{}, dropout {}, false positives {}; F/T noise σ {} N, drift {} N/√s, saturates: {}",
        s.skin_noise,
        s.skin_dropout,
        s.skin_false_positive,
        s.ft_noise_n,
        s.ft_drift_n_per_sqrt_s,
        s.ft_saturates
    );
    Ok(())
}

fn bench(simulation: &Simulation, json: bool) -> Result<(), Failure> {
    let report = run_bench(&simulation.workcell, &simulation.world, simulation.config)
        .map_err(|e| Failure::Run(e.into()))?;
    if json {
        let text = serde_json::to_string_pretty(&report).map_err(|e| Failure::Run(e.into()))?;
        say!("{text}");
    } else {
        say!(
            "{:.1} simulated s in {:.2} wall s: {:.0}× real time; {} solver steps ({:.0}/s), {:.0} % of the time in free space",
            report.sim_time_s,
            report.wall_time_s,
            report.real_time_factor,
            report.physics_steps,
            report.steps_per_s,
            100.0 * report.free_space_fraction
        );
        say!(
            "the same script over an empty table: {:.0}× real time",
            report.empty_table_real_time_factor
        );
    }
    Ok(())
}

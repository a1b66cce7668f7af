//! `blindgrasp cell serve | check` and `run --cell`: the real cell's commands, and the virtual
//! cell that stands in for one.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use blindgrasp_hardware::Robot;
use blindgrasp_hardware::tap::Tap;
use blindgrasp_method::{Method, Observer, RunEnd, RunLog, TimedEvent};
use blindgrasp_model::scene::Scene;
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::World;
use blindgrasp_real::cell::CellFile;
use blindgrasp_real::dashboard::{Command, Reply};
use blindgrasp_real::dashboard_client::DashboardLink;
use blindgrasp_real::dry_run::DryRun;
use blindgrasp_real::rg6::Rg6Error;
use blindgrasp_real::robot::{RealRobot, SkinStop};
use blindgrasp_real::rtde_server::Pace;
use blindgrasp_real::skin::SkinLog;
use blindgrasp_sim::{SimConfig, SimRobot};
use blindgrasp_vcell::{Served, Serving, SharedCell, VirtualCell, serve_cell, truth};

use crate::recording::CellRecording;
use crate::{Failure, load_scene, one_line, read_text, stdout_failed};

/// The fastest a virtual cell's clock may run against the wall's.
const MAX_TIME_SCALE: f64 = 1000.0;

/// How a virtual cell is served: where, how fast, and the cell file that reaches it.
pub struct ServeArgs<'a> {
    pub host: &'a str,
    pub time_scale: f64,
    pub lock_step: bool,
    pub write_cell: Option<&'a Path>,
    pub any_ports: bool,
    pub port_base: Option<u16>,
    pub ros_master: Option<&'a str>,
    pub truth: Option<&'a Path>,
}

/// Serves `scene` (the default one when absent) as a cell until the process ends.
pub fn serve(
    workcell: &Arc<Workcell>,
    world: &World,
    scene: Option<&Path>,
    args: &ServeArgs,
) -> Result<(), Failure> {
    if !(args.time_scale > 0.0 && args.time_scale <= MAX_TIME_SCALE) {
        return Err(Failure::Input(format!(
            "--time-scale {}: must be more than 0 and at most {MAX_TIME_SCALE}",
            args.time_scale
        )));
    }
    let scene = match scene {
        Some(path) => load_scene(workcell, path)?,
        None => Scene::default(),
    };
    let robot = SimRobot::new(&scene, workcell, world, SimConfig::default(), Ur10e::HOME)
        .map_err(|e| Failure::Run(e.into()))?;
    let ports = match args.port_base {
        _ if args.any_ports => Serving {
            host: args.host.into(),
            ..Serving::loopback(args.time_scale)
        },
        Some(base) if (1024..=u16::MAX - 4).contains(&base) => Serving::from_base(args.host, base),
        Some(base) => {
            return Err(Failure::Input(format!(
                "--port-base {base}: must be from 1024 to {}, five ports in a row",
                u16::MAX - 4
            )));
        }
        None => Serving::standard(args.host),
    };
    let serving = Serving {
        pace: Pace {
            time_scale: args.time_scale,
            lock_step: args.lock_step,
        },
        ros_master: args.ros_master.map(str::to_owned),
        truth: args.truth.map(Path::to_path_buf),
        ..ports
    };
    if let Some(path) = args.truth {
        truth::write(&truth::of(&robot), path)
            .map_err(|e| Failure::Input(format!("--truth {}: {e}", path.display())))?;
    }
    let cell = VirtualCell::shared(robot);
    if let Some(path) = args.truth {
        write_truth_when_stopped(&cell, path)?;
    }
    serve_cell(cell, &serving, |served| {
        if let Some(path) = args.write_cell
            && let Err(e) = write_cell_file(path, &served, workcell, args.ros_master)
        {
            // Before anything is served: nothing to lose.
            eprintln!("error: --write-cell {}: {e}", path.display());
            std::process::exit(2);
        }
        say!(
            "virtual cell: RTDE on {}, dashboard on {}, RG6 on {}, skin (TCPROS) on {}",
            served.rtde,
            served.dashboard,
            served.rg6,
            served.skin
        );
    })
    .map_err(|e| {
        Failure::Input(format!(
            "--host {}: {}",
            args.host,
            one_line(&e.to_string())
        ))
    })
}

/// On SIGINT or SIGTERM, the truth written once more (the periodic one may be a second old),
/// then the process ends.
fn write_truth_when_stopped(cell: &SharedCell, path: &Path) -> Result<(), Failure> {
    let (cell, path) = (Arc::clone(cell), path.to_path_buf());
    ctrlc::set_handler(move || {
        let truth = truth::of(cell.lock().unwrap_or_else(|p| p.into_inner()).robot());
        let code = match truth::write(&truth, &path) {
            Ok(()) => 0,
            Err(e) => {
                eprintln!("error: --truth {}: {e}", path.display());
                1
            }
        };
        std::process::exit(code);
    })
    .map_err(|e| Failure::Run(anyhow::anyhow!("--truth: the stop signals: {e}")))
}

/// The cell file that reaches the devices `served` listens on.
fn write_cell_file(
    path: &Path,
    served: &Served,
    workcell: &Workcell,
    master: Option<&str>,
) -> std::io::Result<()> {
    let cell = match master {
        Some(master) => served.cell_file_with_master(workcell, master),
        None => served.cell_file(workcell),
    };
    let text = format!(
        "# The virtual cell of `blindgrasp cell serve`.\n{}",
        cell.to_toml()
    );
    std::fs::write(path, text)
}

fn load_cell(path: &Path, workcell: &Workcell) -> Result<CellFile, Failure> {
    let text = read_text(path).map_err(Failure::Input)?;
    CellFile::from_toml(&text, workcell)
        .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))
}

/// The cell of `path`, and the workcell with its calibrated geometry, in which the method
/// plans.
fn load_calibrated(path: &Path, workcell: &Workcell) -> Result<(CellFile, Arc<Workcell>), Failure> {
    let cell = load_cell(path, workcell)?;
    let calibrated = Arc::new(cell.workcell(workcell));
    Ok((cell, calibrated))
}

/// `method` checked against the cell's calibrated geometry (its drop point over the basket).
fn check_method(method: &Method, calibrated: &Workcell, path: &Path) -> Result<(), Failure> {
    method.config.validate(calibrated).map_err(|e| {
        Failure::Input(format!(
            "method {} on the cell of {}: {e}",
            method.name,
            path.display()
        ))
    })
}

/// Checks a cell file, and with `connect` links every device and prints what it reads.
pub fn check(workcell: &Arc<Workcell>, path: &Path, connect: bool) -> Result<(), Failure> {
    let (cell, calibrated) = load_calibrated(path, workcell)?;
    say!("{}: valid\n{}", path.display(), cell.to_toml().trim_end());
    if connect {
        let robot = cell
            .connect(calibrated)
            .map_err(|e| Failure::Run(e.into()))?;
        print_dashboard(&cell)?;
        print_state(&robot);
    }
    Ok(())
}

/// What the controller's dashboard says of it: version, robot mode, safety status, program.
fn print_dashboard(cell: &CellFile) -> Result<(), Failure> {
    let silence = std::time::Duration::from_secs_f64(cell.robot.silence_s);
    let address = cell
        .dashboard_address()
        .map_err(|e| Failure::Run(e.into()))?;
    let mut dashboard =
        DashboardLink::connect(address, silence).map_err(|e| Failure::Run(e.into()))?;
    let mut said = Vec::new();
    for command in [
        Command::PolyscopeVersion,
        Command::RobotMode,
        Command::SafetyStatus,
        Command::ProgramState,
    ] {
        let reply = dashboard
            .ask(&command)
            .map_err(|e| Failure::Run(e.into()))?;
        said.push(match reply {
            Reply::Version(version) => format!("PolyScope {version}"),
            Reply::RobotMode(mode) => format!("robot {}", mode.name()),
            Reply::SafetyStatus(status) => format!("safety {}", status.name()),
            Reply::ProgramState(state) => format!("program {state:?}"),
            other => format!("{other:?}"),
        });
    }
    say!("dashboard: {}", said.join(", "));
    Ok(())
}

/// What every device of the cell reads now.
fn print_state(robot: &RealRobot) {
    let degrees: Vec<String> = robot
        .joints()
        .0
        .iter()
        .map(|q| format!("{:.1}", q.to_degrees()))
        .collect();
    let tcp = robot.tcp_pose().translation.vector;
    let wrench = robot.wrench();
    let gripper = robot.gripper();
    let pads: Vec<String> = robot
        .skin()
        .pads
        .iter()
        .map(|p| p.value.map_or("lost".into(), |v| format!("{v:.1}")))
        .collect();
    say!(
        "controller time {:.3} s\njoints (deg) [{}]\ntool centre (m) ({:+.3}, {:+.3}, {:+.3})\n\
         wrist force (N) ({:+.1}, {:+.1}, {:+.1})\ngripper width {:.1} mm, grip detected {}\n\
         pads [{}]",
        robot.time_s(),
        degrees.join(", "),
        tcp.x,
        tcp.y,
        tcp.z,
        wrench.force_n.x,
        wrench.force_n.y,
        wrench.force_n.z,
        gripper.width_m * 1e3,
        gripper.grip_detected,
        pads.join(", ")
    );
}

/// Each event as it happens: printed, one line each, unless the log goes out as JSON at the
/// end, and appended to the timeline file as it comes, so a crash loses nothing before it.
struct Live {
    print: bool,
    timeline: Option<std::io::BufWriter<std::fs::File>>,
    /// Why the timeline file could not be written, once it could not.
    failed: Option<std::io::Error>,
}

impl<R> Observer<R> for Live {
    fn on_event(&mut self, _: &R, event: &TimedEvent) {
        if self.print {
            match serde_json::to_string(&event.event) {
                Ok(text) => say!("{:8.2} s  {text}", event.time_s),
                Err(e) => stdout_failed(std::io::Error::other(e)),
            }
        }
        if let (Some(file), None) = (&mut self.timeline, &self.failed) {
            let written = serde_json::to_writer(&mut *file, event)
                .map_err(std::io::Error::other)
                .and_then(|()| writeln!(file))
                .and_then(|()| file.flush());
            self.failed = written.err();
        }
    }
}

/// How `run --cell` runs: without asking, its log as JSON, and where it writes its files.
pub struct RunOptions<'a> {
    pub yes: bool,
    pub json: bool,
    pub out: Option<&'a Path>,
}

/// `method` on the cell of `path`: its state printed first, then nothing moves until the
/// operator says so (`yes`, or an answer on a terminal). With `out`, the folder gets
/// `timeline.jsonl` (each event as it happens), then `log.json` (the method's log),
/// `method.toml` and `cell.toml` (what ran, on what).
pub fn run_on_cell(
    workcell: &Arc<Workcell>,
    path: &Path,
    method: &Method,
    options: &RunOptions,
) -> Result<(), Failure> {
    let (cell, calibrated) = load_calibrated(path, workcell)?;
    check_method(method, &calibrated, path)?;
    let timeline = options.out.map(open_timeline).transpose()?;
    let mut robot = cell
        .connect(Arc::clone(&calibrated))
        .map_err(|e| Failure::Run(e.into()))?;
    print_state(&robot);
    if !options.yes && !confirmed(&format!("move the arm with method {}", method.name))? {
        return Err(Failure::Input(
            "not moving: give --yes, or answer yes on a terminal".into(),
        ));
    }
    let script = cell.script_address().map_err(|e| Failure::Run(e.into()))?;
    robot
        .start_program(script)
        .map_err(|e| Failure::Run(e.into()))?;
    let mut live = Live {
        print: !options.json,
        timeline,
        failed: None,
    };
    let mut taps = match options.out {
        Some(dir) => Some(RunTaps::start(dir, &calibrated, &mut robot)?),
        None => None,
    };
    let log = blindgrasp_method::run(&mut robot, &method.config, &mut (&mut live, &mut taps));
    robot.end_tap();
    if let (Some(dir), Some(taps)) = (options.out, taps) {
        write_run(dir, &log, method, &cell, live.failed)?;
        let notes = taps.finish(robot.time_s(), &log, method, cell.to_toml())?;
        if !options.json {
            notes.iter().for_each(|note| say!("{note}"));
        }
    }
    if options.json {
        let text = serde_json::to_string_pretty(&log).map_err(|e| Failure::Run(e.into()))?;
        say!("{text}");
    }
    match log.end {
        RunEnd::Failed { reason } => Err(Failure::Run(anyhow::anyhow!(
            "the run failed: {}",
            one_line(&reason)
        ))),
        end => {
            if !options.json {
                say!("run ended: {end:?}, {} events", log.timeline.len());
                print_skin_stops(robot.skin_stops());
            }
            Ok(())
        }
    }
}

/// What a cell run's folder gets from the cell's samples as they come: `skin.csv` (every skin
/// sample, which `skin.replay` plays again) and, in a build that records, `run.mcap`.
struct RunTaps {
    skin_log: Arc<Mutex<SkinLog<std::io::BufWriter<std::fs::File>>>>,
    skin_path: PathBuf,
    recording: Option<CellRecording>,
}

impl RunTaps {
    fn start(dir: &Path, workcell: &Arc<Workcell>, robot: &mut RealRobot) -> Result<Self, Failure> {
        let skin_path = dir.join("skin.csv");
        let file = std::fs::File::create(&skin_path)
            .map_err(|e| Failure::Input(format!("--out {}: {e}", skin_path.display())))?;
        let skin_log = Arc::new(Mutex::new(SkinLog::new(std::io::BufWriter::new(file))));
        let recording = CellRecording::start(dir, workcell)?;
        let skin_tap: Box<dyn Tap> = Box::new(Arc::clone(&skin_log));
        match &recording {
            Some(recording) => robot.tap_into(Box::new((skin_tap, recording.tap()))),
            None => robot.tap_into(skin_tap),
        }
        Ok(RunTaps {
            skin_log,
            skin_path,
            recording,
        })
    }

    /// The files closed: what each holds, or why it failed.
    fn finish(
        self,
        end_time_s: f64,
        log: &RunLog,
        method: &Method,
        cell_toml: String,
    ) -> Result<Vec<String>, Failure> {
        let skin_log = self.skin_log.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(e) = &skin_log.failed {
            return Err(Failure::Run(anyhow::anyhow!(
                "{}: {e}",
                self.skin_path.display()
            )));
        }
        let mut notes = vec![format!("skin samples in {}", self.skin_path.display())];
        match self.recording {
            Some(recording) => notes.push(
                recording
                    .finish(end_time_s, log, method, cell_toml)
                    .map_err(Failure::Run)?,
            ),
            None => notes.push("no run.mcap: this binary was built without recording".into()),
        }
        Ok(notes)
    }
}

impl<R> Observer<R> for RunTaps {
    fn on_event(&mut self, robot: &R, event: &TimedEvent) {
        self.recording.on_event(robot, event);
    }
}

fn open_timeline(dir: &Path) -> Result<std::io::BufWriter<std::fs::File>, Failure> {
    let refused = |e: std::io::Error| Failure::Input(format!("--out {}: {e}", dir.display()));
    std::fs::create_dir_all(dir).map_err(refused)?;
    let file = std::fs::File::create(dir.join("timeline.jsonl")).map_err(refused)?;
    Ok(std::io::BufWriter::new(file))
}

/// A cell run's files, once it ended.
fn write_run(
    dir: &Path,
    log: &RunLog,
    method: &Method,
    cell: &CellFile,
    timeline_failed: Option<std::io::Error>,
) -> Result<(), Failure> {
    let failed = |what: &str, e: &dyn std::fmt::Display| {
        Failure::Run(anyhow::anyhow!("{}: {e}", dir.join(what).display()))
    };
    if let Some(e) = timeline_failed {
        return Err(failed("timeline.jsonl", &e));
    }
    let text = serde_json::to_string_pretty(log).map_err(|e| failed("log.json", &e))?;
    for (name, text) in [
        ("log.json", text),
        ("method.toml", method.to_toml()),
        ("cell.toml", cell.to_toml()),
    ] {
        std::fs::write(dir.join(name), text).map_err(|e| failed(name, &e))?;
    }
    Ok(())
}

/// `method` rehearsed on the model of the cell of `path` from where its arm stands: nothing
/// moves, and nothing is uploaded.
pub fn rehearse(workcell: &Arc<Workcell>, path: &Path, method: &Method) -> Result<(), Failure> {
    let (cell, calibrated) = load_calibrated(path, workcell)?;
    check_method(method, &calibrated, path)?;
    let robot = cell
        .connect(Arc::clone(&calibrated))
        .map_err(|e| Failure::Run(e.into()))?;
    print_state(&robot);
    let time_limit_s = Scene::default().time_limit_s;
    let mut rehearsal = DryRun::new(Workcell::clone(&calibrated), robot.joints(), time_limit_s);
    let log = blindgrasp_method::run(&mut rehearsal, &method.config, &mut ());
    match log.end {
        RunEnd::Failed { reason } => Err(Failure::Run(anyhow::anyhow!(
            "dry run: {}",
            one_line(&reason)
        ))),
        end => {
            say!(
                "dry run: {} motions planned from where the arm stands, each within reach and \
                 clear of the table, the basket and the safety plane; the empty table's run \
                 takes {:.1} s ({end:?}); nothing moved",
                rehearsal.motions,
                rehearsal.time_s()
            );
            Ok(())
        }
    }
}

/// The skin stops' latencies: the host's part and the arm's.
fn print_skin_stops(stops: &[SkinStop]) {
    if stops.is_empty() {
        return;
    }
    let most = |f: fn(&SkinStop) -> f64| stops.iter().map(f).fold(0.0, f64::max);
    say!(
        "skin stops: {}; a touching sample to the stop order at most {:.2} ms (host), the order \
         to standstill at most {:.3} s (controller)",
        stops.len(),
        most(|s| s.sample_to_order_s) * 1e3,
        most(|s| s.order_to_standstill_s)
    );
}

/// `cell grip`: the RG6 of the cell of `path` alone, to `width_mm` with at most `force_n`
/// (the checklist's gripper step): its state printed first, nothing moves unless `yes` or an
/// answer on a terminal says so; the arm is not linked.
pub fn grip(
    workcell: &Workcell,
    path: &Path,
    width_mm: f64,
    force_n: f64,
    yes: bool,
) -> Result<(), Failure> {
    match blindgrasp_real::rg6::grip(width_mm / 1e3, force_n) {
        Err(Rg6Error::Width(_)) => {
            return Err(Failure::Input(format!(
                "WIDTH_MM {width_mm}: the RG6 opens 0 to 160 mm"
            )));
        }
        Err(Rg6Error::Force(_)) => {
            return Err(Failure::Input(format!(
                "--force-n {force_n}: the RG6 grips with 0 to 120 N"
            )));
        }
        _ => {}
    }
    let cell = load_cell(path, workcell)?;
    let mut rg6 = cell.connect_gripper().map_err(|e| Failure::Run(e.into()))?;
    let state = rg6.state().map_err(|e| Failure::Run(e.into()))?;
    say!(
        "gripper width {:.1} mm, busy {}, grip detected {}",
        state.width_m * 1e3,
        state.busy,
        state.grip_detected
    );
    if !yes && !confirmed(&format!("move the gripper to {width_mm} mm"))? {
        return Err(Failure::Input(
            "not moving: give --yes, or answer yes on a terminal".into(),
        ));
    }
    let gripped = rg6
        .grip(width_mm / 1e3, force_n)
        .map_err(|e| Failure::Run(e.into()))?;
    say!(
        "gripper width {:.1} mm, grip detected {}",
        gripped.width_m * 1e3,
        gripped.grip_detected
    );
    Ok(())
}

/// Asks on a terminal whether to do `what`; `false` when no terminal can answer.
fn confirmed(what: &str) -> Result<bool, Failure> {
    if !std::io::stdin().is_terminal() {
        return Ok(false);
    }
    say!("{what}? type yes to go on:");
    let mut answer = String::new();
    std::io::stdin()
        .read_line(&mut answer)
        .map_err(|e| Failure::Input(format!("stdin: {e}")))?;
    Ok(answer.trim() == "yes")
}

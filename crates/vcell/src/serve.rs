//! Serving a virtual cell: one simulator shared by the threads that answer its devices — the
//! controller's RTDE, dashboard and script ports, the RG6's Modbus, the skin's topic — and a
//! clock of its own while no RTDE session streams (none when lock-stepped).

use std::io::Read;
use std::net::{SocketAddr, TcpListener};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use blindgrasp_model::workcell::Workcell;
use blindgrasp_real::cell::{
    CellFile, DASHBOARD_PORT, RTDE_PORT, SCRIPT_PORT, VIRTUAL_RG6_PORT, VIRTUAL_SKIN_PORT,
};
use blindgrasp_real::dashboard::{Command, DashboardState, ProgramState, RobotMode, SafetyStatus};
use blindgrasp_real::dashboard_server::Controller;
use blindgrasp_real::program::SCRIPT;
use blindgrasp_real::rg6::UNIT_ID;
use blindgrasp_real::ros1::advertise;
use blindgrasp_real::rtde::{FieldType, Recipe, Value};
use blindgrasp_real::rtde_server::{CONTROLLER_VERSION, Pace, State, serve};
use blindgrasp_real::tcpros::{SKIN_TOPIC, SKIN_TYPE};

use crate::{SkinPublisher, VirtualCell, VirtualRg6, truth};

/// The cell's own clock step without a session: one controller cycle.
const IDLE_STEP_S: f64 = 0.002;

/// A virtual cell shared by the threads that serve its devices.
pub type SharedCell = Arc<Mutex<VirtualCell>>;

/// The controller's side of a shared cell: each call holds the cell for its moment.
struct RtdeSide {
    cell: SharedCell,
}

impl State for RtdeSide {
    fn advance(&mut self, time_s: f64) {
        self.cell.lock().expect("the cell's lock").advance(time_s);
    }
    fn value(&mut self, name: &str, kind: FieldType, time_s: f64) -> Value {
        self.cell
            .lock()
            .expect("the cell's lock")
            .value(name, kind, time_s)
    }
    fn receive(&mut self, recipe: &Recipe, values: &[Value]) {
        self.cell
            .lock()
            .expect("the cell's lock")
            .receive(recipe, values);
    }
    fn acknowledged(&mut self) -> u64 {
        self.cell.lock().expect("the cell's lock").acknowledged()
    }
}

/// Where a virtual cell serves its devices, and how fast its clock runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Serving {
    pub host: String,
    /// The controller's RTDE and dashboard ports, the Compute Box's Modbus port; 0 for one
    /// the system picks.
    pub rtde_port: u16,
    pub dashboard_port: u16,
    /// The script port the host uploads our program to (the realtime interface's, 30003,
    /// as ur_rtde uploads its own).
    pub script_port: u16,
    pub rg6_port: u16,
    /// The skin topic's TCPROS port.
    pub skin_port: u16,
    /// The ROS master to register the skin's topic with, if any.
    pub ros_master: Option<String>,
    /// Where to keep the simulator's truth (`truth::write`): after each RTDE session and
    /// every second.
    pub truth: Option<PathBuf>,
    pub pace: Pace,
}

impl Serving {
    /// The real cell's ports on `host`, and the virtual RG6's and skin's (`cell`'s ports).
    pub fn standard(host: &str) -> Serving {
        Serving {
            host: host.into(),
            rtde_port: RTDE_PORT,
            dashboard_port: DASHBOARD_PORT,
            script_port: SCRIPT_PORT,
            rg6_port: VIRTUAL_RG6_PORT,
            skin_port: VIRTUAL_SKIN_PORT,
            ros_master: None,
            truth: None,
            pace: Pace::REAL_TIME,
        }
    }

    /// Five ports in a row from `base` on `host`: RTDE, the dashboard, the script port, the
    /// RG6, the skin, in that order (for a second cell on a machine at known ports).
    pub fn from_base(host: &str, base: u16) -> Serving {
        Serving {
            rtde_port: base,
            dashboard_port: base + 1,
            script_port: base + 2,
            rg6_port: base + 3,
            skin_port: base + 4,
            ..Serving::standard(host)
        }
    }

    /// Ports the system picks on this machine's loopback, the clock `time_scale` times the
    /// wall's: for tests.
    pub fn loopback(time_scale: f64) -> Serving {
        Serving {
            host: "127.0.0.1".into(),
            rtde_port: 0,
            dashboard_port: 0,
            script_port: 0,
            rg6_port: 0,
            skin_port: 0,
            ros_master: None,
            truth: None,
            pace: Pace {
                time_scale,
                lock_step: false,
            },
        }
    }
}

/// The addresses a virtual cell serves on, once bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Served {
    pub rtde: SocketAddr,
    pub dashboard: SocketAddr,
    pub script: SocketAddr,
    pub rg6: SocketAddr,
    pub skin: SocketAddr,
    /// The controller's clock moves only as its host reads (`Pace::lock_step`).
    pub lock_step: bool,
}

/// How long a virtual cell's links may stay silent, s: the simulator holds the virtual
/// controller's clock while it computes (a protective stop's hold is one computation), so
/// its links wait longer than a real cell's.
const VIRTUAL_SILENCE_S: f64 = 30.0;

impl Served {
    /// The cell file that reaches these devices, the simulated `workcell`'s geometry in it.
    pub fn cell_file(&self, workcell: &Workcell) -> CellFile {
        let mut cell = CellFile::defaults(workcell);
        cell.robot.silence_s = VIRTUAL_SILENCE_S;
        // Nobody stands beside a simulated arm: the backend may unlock its stops.
        cell.robot.recover_protective_stops = true;
        cell.skin.silence_s = VIRTUAL_SILENCE_S;
        cell.gripper.timeout_s = VIRTUAL_SILENCE_S;
        cell.robot.host = self.rtde.ip().to_string();
        cell.robot.rtde_port = self.rtde.port();
        cell.robot.dashboard_port = self.dashboard.port();
        cell.robot.script_port = self.script.port();
        cell.gripper.host = self.rg6.ip().to_string();
        cell.gripper.port = self.rg6.port();
        cell.skin.host = self.skin.ip().to_string();
        cell.skin.port = self.skin.port();
        cell.robot.lock_step = self.lock_step;
        cell
    }

    /// The cell file that finds the skin's topic through the ROS master at `master`.
    pub fn cell_file_with_master(&self, workcell: &Workcell, master: &str) -> CellFile {
        let mut cell = self.cell_file(workcell);
        cell.skin.master = master.to_owned();
        cell
    }
}

/// Serves `cell` (shared: whoever else holds it sees the simulator's truth) as a cell's
/// devices: RTDE, the dashboard and the script port as its controller, the RG6's Modbus
/// registers as its Compute Box, the skin's topic (registered with `ros_master`, if
/// any); one client after another on each, until the process ends. `on_listen` hears the
/// addresses once all are bound.
pub fn serve_cell(
    cell: SharedCell,
    serving: &Serving,
    on_listen: impl FnOnce(Served),
) -> std::io::Result<()> {
    let bind = |port: u16| TcpListener::bind((serving.host.as_str(), port));
    let rtde = bind(serving.rtde_port)?;
    let dashboard = bind(serving.dashboard_port)?;
    let script = bind(serving.script_port)?;
    let rg6 = bind(serving.rg6_port)?;
    let skin_listener = bind(serving.skin_port)?;
    if let Some(master) = &serving.ros_master {
        let skin = skin_listener.local_addr()?;
        advertise(master, NODE, SKIN_TOPIC, SKIN_TYPE, skin)
            .map_err(|e| std::io::Error::other(format!("--ros-master {master}: {e}")))?;
    }
    on_listen(Served {
        rtde: rtde.local_addr()?,
        dashboard: dashboard.local_addr()?,
        script: script.local_addr()?,
        rg6: rg6.local_addr()?,
        skin: skin_listener.local_addr()?,
        lock_step: serving.pace.lock_step,
    });
    let skin = SkinPublisher::default();
    cell.lock().expect("the cell's lock").skin = Some(skin.clone());
    std::thread::spawn(move || skin.accept(skin_listener));
    let answering = VirtualDashboard {
        cell: Arc::clone(&cell),
        state: DashboardState {
            polyscope_version: POLYSCOPE_VERSION.into(),
            robot_mode: RobotMode::Running,
            safety_status: SafetyStatus::Normal,
            program: ProgramState::Stopped,
            program_name: "blindgrasp".into(),
            remote_control: true,
        },
    };
    std::thread::spawn(move || {
        for stream in dashboard.incoming().flatten() {
            // Each client its own session, as a controller's dashboard serves several (the
            // backend keeps one for recovery while `cell check` asks on another).
            let mut session = answering.clone();
            std::thread::spawn(move || {
                let _ = blindgrasp_real::dashboard_server::serve(stream, &mut session);
            });
        }
    });
    // Lock-stepped, the clock is the host's alone: no clock of the cell's own between sessions.
    if !serving.pace.lock_step {
        let ticking = Arc::clone(&cell);
        let tick = Duration::from_secs_f64(IDLE_STEP_S / serving.pace.time_scale);
        std::thread::spawn(move || {
            loop {
                std::thread::sleep(tick);
                ticking
                    .lock()
                    .expect("the cell's lock")
                    .idle_tick(IDLE_STEP_S);
            }
        });
    }
    let uploaded = Arc::clone(&cell);
    std::thread::spawn(move || run_uploads(script, &uploaded));
    let mut gripper = VirtualRg6::new(Arc::clone(&cell));
    std::thread::spawn(move || {
        for stream in rg6.incoming().flatten() {
            let _ = blindgrasp_real::modbus_server::serve(stream, UNIT_ID, &mut gripper);
        }
    });
    if let Some(path) = serving.truth.clone() {
        let watched = Arc::clone(&cell);
        std::thread::spawn(move || {
            loop {
                std::thread::sleep(TRUTH_PERIOD);
                keep_truth(&watched, &path);
            }
        });
    }
    let mut controller = RtdeSide {
        cell: Arc::clone(&cell),
    };
    for stream in rtde.incoming().flatten() {
        let _ = serve(stream, CONTROLLER_VERSION, &mut controller, serving.pace);
        // The client's run ended with its session.
        if let Some(path) = &serving.truth {
            keep_truth(&cell, path);
        }
    }
    Ok(())
}

/// The dashboard of a shared cell: its safety status and program are the cell's, and an
/// unlock, a play (of our program, the virtual controller's one) or a stop acts on the cell.
#[derive(Clone)]
struct VirtualDashboard {
    cell: SharedCell,
    state: DashboardState,
}

impl Controller for VirtualDashboard {
    fn answer(&mut self, command: &Command) -> String {
        let mut cell = self.cell.lock().expect("the cell's lock");
        self.state.safety_status = if cell.protective_stopped() {
            SafetyStatus::ProtectiveStop
        } else {
            SafetyStatus::Normal
        };
        self.state.program = if cell.program_running() {
            ProgramState::Playing
        } else {
            ProgramState::Stopped
        };
        let reply = self.state.answer(command);
        match command {
            Command::UnlockProtectiveStop => cell.unlock_protective_stop(),
            // The virtual controller's one program is ours.
            Command::Play => cell.start_program(),
            Command::Stop => cell.stop_program(),
            _ => {}
        }
        reply
    }
}

/// Takes programs on the script port: ours starts, any other is said and ignored (the
/// virtual controller runs no URScript).
fn run_uploads(listener: TcpListener, cell: &SharedCell) {
    for mut stream in listener.incoming().flatten() {
        let _ = stream.set_read_timeout(Some(UPLOAD_PAUSE));
        let mut text = Vec::new();
        let mut buffer = [0u8; 4096];
        // A client may keep the port open after its program: a pause ends the program.
        while let Ok(n) = stream.read(&mut buffer) {
            if n == 0 {
                break;
            }
            text.extend_from_slice(&buffer[..n]);
        }
        if String::from_utf8_lossy(&text).trim() == SCRIPT.trim() {
            cell.lock().expect("the cell's lock").start_program();
        } else {
            eprintln!(
                "virtual cell: a program of {} bytes that is not blindgrasp's, ignored",
                text.len()
            );
        }
    }
}

/// How often the truth file is rewritten while the cell serves.
const TRUTH_PERIOD: Duration = Duration::from_secs(1);

fn keep_truth(cell: &SharedCell, path: &Path) {
    let truth = truth::of(cell.lock().expect("the cell's lock").robot());
    if let Err(e) = truth::write(&truth, path) {
        eprintln!("virtual cell: --truth {}: {e}", path.display());
    }
}

/// The pause after which an upload counts as whole.
const UPLOAD_PAUSE: Duration = Duration::from_millis(200);

const POLYSCOPE_VERSION: &str = "5.15.0.0";
/// The virtual cell's name among a ROS master's nodes.
const NODE: &str = "/blindgrasp_vcell";

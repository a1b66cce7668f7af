//! The simulator's own numbers: the engine, the fast path, the finger controller. The workcell's
//! facts (sensor rates, latencies, thresholds, safety limits) are in `model::workcell`, the
//! physics of the objects and surfaces in `model::world`.

/// The physics engine that moves the workcell. The sensors, the fast path, the protective
/// stops and the clearance watch are the simulator's own, the same over either.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Engine {
    /// rapier3d 0.36.1: every published number so far.
    #[default]
    Rapier,
    /// MuJoCo 3.17.0 (the `mujoco` feature).
    Mujoco,
}

impl Engine {
    pub const ALL: [Engine; 2] = [Engine::Rapier, Engine::Mujoco];

    pub fn name(self) -> &'static str {
        match self {
            Engine::Rapier => "rapier",
            Engine::Mujoco => "mujoco",
        }
    }

    pub fn named(name: &str) -> Option<Engine> {
        Engine::ALL.into_iter().find(|engine| engine.name() == name)
    }

    /// Whether this build can run it.
    pub fn built_in(self) -> bool {
        match self {
            Engine::Rapier => true,
            Engine::Mujoco => cfg!(feature = "mujoco"),
        }
    }
}

/// Settings of the simulator that are not in the scene file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    pub engine: Engine,
    /// Physics step rate. At 240 Hz a 40 N lateral squeeze holds every object (with the
    /// welded palm; the grasp sweep in BENCHMARKS.md), and it divides the skin's 30 Hz
    /// exactly.
    pub physics_rate_hz: f64,
    /// Solver substeps per physics step (rapier's `num_solver_iterations`: each substep
    /// rebuilds the constraints, solves and integrates) and the solver passes within each
    /// substep. Chosen by a sweep of lateral 40 N grasps on the five objects, lifted and
    /// carried 0.5 m at 0.5 m/s, and of the probe's finger pushed into each (`grasp_sweep`,
    /// `probe_push`; BENCHMARKS.md), with the contact stiffness of the `physical` world
    /// (`model::world`): 4 substeps of 3 passes hold as firmly (worst slip 0.6 mm) and feel a
    /// push as promptly as 12 substeps of 1 (the setting before), in two thirds of the time:
    /// the substeps' constraint rebuilds, the RG6's three joints most of all, were a third of
    /// the solver's work.
    pub solver_substeps: usize,
    pub solver_pgs_iterations: usize,
    /// Substeps while the gripper neither squeezes nor is near any object: the arm's pushes
    /// need fewer (the gripper's three joints are most of the solver's work).
    pub solver_substeps_free_gripper: usize,
    /// One Coulomb friction constraint per contact point, solved in the stabilization pass
    /// too, instead of rapier's default simplified model (one per four contacts plus a twist):
    /// with the default, objects held still crept 2–6 mm in the jaws within 1.5 s; with this,
    /// about 1 mm.
    pub coulomb_friction: bool,
    /// rapier's contact recycling: a pair that moved little since its last full update keeps
    /// its contact points, and its normals and lever arms frozen in world space, until it
    /// moves more than a distance or either body turns more than about 11.5°. Off, as it keeps
    /// neither stale contact physical: with its default distance (5 cm) a finger carried an
    /// edge contact of the table across a 4–20 mm gap and pushed with 100–370 N on nothing;
    /// at 0.5 mm, an object held in the jaws turns with them by up to 11.5° between updates
    /// and is squeezed along a stale normal, and it turned 35–126° in the jaws over ten pans of
    /// the base (`grasp_sweep`; MuJoCo 0.03–0.24°). Off, `map`'s shape campaign took 31.8 s
    /// of wall time against 31.1 s (BENCHMARKS.md).
    pub contact_recycling: bool,
    /// Free-space fast path: skip the solver when every object is at rest and no robot shape
    /// can come within `free_space_margin_m` of any object before the next skin sample. Off
    /// only to check that resting objects really rest (the fast path freezes them).
    pub free_space_fast_path: bool,
    pub free_space_margin_m: f64,
    /// An object is at rest below these speeds.
    pub rest_linear_m_s: f64,
    pub rest_angular_rad_s: f64,
    /// The fingers count as stopped below this speed.
    pub finger_stall_speed_m_s: f64,
    /// Stall must last this long before a close is reported finished (RG6: ~0.1 s).
    pub finger_stall_time_s: f64,
    /// A close that never stalls gives up after this long.
    pub gripper_timeout_s: f64,
    /// Width below which the fingers are shut on nothing.
    pub closed_width_m: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            engine: Engine::Rapier,
            physics_rate_hz: 240.0,
            solver_substeps: 4,
            solver_pgs_iterations: 3,
            solver_substeps_free_gripper: 2,
            coulomb_friction: true,
            contact_recycling: false,
            free_space_fast_path: true,
            free_space_margin_m: 0.03,
            rest_linear_m_s: 2e-3,
            rest_angular_rad_s: 2e-2,
            finger_stall_speed_m_s: 2e-3,
            finger_stall_time_s: 0.1,
            gripper_timeout_s: 3.0,
            closed_width_m: 0.004,
        }
    }
}

impl SimConfig {
    pub fn physics_dt_s(&self) -> f64 {
        1.0 / self.physics_rate_hz
    }
}

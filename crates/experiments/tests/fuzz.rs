//! Files as a careless hand or a fuzzer writes them: every named method's parameters, both
//! worlds' physics and a scene of every kind of object, one value at a time replaced by a
//! number no cell has, a wrong type, another rule's kind, or a key nobody reads. Each mutant
//! is refused with one line naming where, or runs to its end: methods on the fake robot,
//! worlds and scenes in the simulator. Seeded: the same mutants every time.

use std::sync::Arc;
use std::sync::mpsc;
use std::time::Duration;

use nalgebra::Point2;

use blindgrasp_experiments::{Simulation, run_scene};
use blindgrasp_hardware::fake::{FakeObject, FakeRobot};
use blindgrasp_method::{METHOD_NAMES, Method, RunEnd};
use blindgrasp_model::scene::Scene;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::{WORLD_NAMES, World};

/// splitmix64: a seeded stream, no dependency.
struct Stream(u64);

impl Stream {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Every value of `table` by its path, arrays' items included.
fn leaves(table: &toml::Table, path: &[String], out: &mut Vec<Vec<String>>) {
    for (key, value) in table {
        let mut here = path.to_vec();
        here.push(key.clone());
        match value {
            toml::Value::Table(inner) => leaves(inner, &here, out),
            toml::Value::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    let mut at = here.clone();
                    at.push(i.to_string());
                    match item {
                        toml::Value::Table(inner) => leaves(inner, &at, out),
                        _ => out.push(at),
                    }
                }
            }
            _ => out.push(here),
        }
    }
}

fn slot<'t>(table: &'t mut toml::Table, path: &[String]) -> &'t mut toml::Value {
    let mut value = table.get_mut(&path[0]).unwrap();
    for key in &path[1..] {
        value = match value {
            toml::Value::Table(t) => t.get_mut(key).unwrap(),
            toml::Value::Array(a) => &mut a[key.parse::<usize>().unwrap()],
            _ => unreachable!(),
        };
    }
    value
}

/// `text` with one value changed, or one key added, chosen by `stream`.
fn mutant(text: &str, kinds: &[&str], stream: &mut Stream) -> String {
    let mut table: toml::Table = text.parse().unwrap();
    let mut paths = Vec::new();
    leaves(&table, &[], &mut paths);
    let path = paths[stream.below(paths.len())].clone();
    let value = slot(&mut table, &path);
    let factors = [0.0, -1.0, 1e-9, 1e-3, 0.5, 2.0, 1e3, 1e9, 1e300];
    *value = match (value.clone(), stream.below(6)) {
        (toml::Value::Float(x), 0..=2) => toml::Value::Float(x * factors[stream.below(9)]),
        (toml::Value::Float(_), 3) => toml::Value::Float(5e-324),
        (toml::Value::Integer(n), 0..=3) => {
            toml::Value::Integer([0, -1, n * 1000, i64::MAX][stream.below(4)])
        }
        (toml::Value::String(_), 0..=3) => {
            toml::Value::String(kinds[stream.below(kinds.len())].to_string())
        }
        (_, 4) => toml::Value::String("fast".into()),
        (old, _) => {
            // A key beside the value, where nothing reads it.
            let parent = slot(&mut table, &path[..path.len().max(2) - 1]);
            if let toml::Value::Table(t) = parent {
                t.insert("speed".into(), toml::Value::Float(1.0));
            }
            return toml::to_string(&table).unwrap_or_else(|_| format!("{old}"));
        }
    };
    toml::to_string(&table).unwrap()
}

/// A refusal a user can act on: one line, naming a field or a line.
fn assert_one_line(error: &str, input: &str) {
    assert!(!error.contains('\n'), "two lines for\n{input}\n{error}");
    assert!(error.len() < 300, "a long error for\n{input}\n{error}");
    assert!(error.contains(": "), "no field named for\n{input}\n{error}");
}

/// Runs `job` on its own thread; more than `limit` of wall time is a hang.
fn within<T: Send + 'static>(
    limit: Duration,
    input: &str,
    job: impl FnOnce() -> T + Send + 'static,
) -> T {
    let (sender, receiver) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = sender.send(job());
    });
    receiver
        .recv_timeout(limit)
        .unwrap_or_else(|_| panic!("ran past {limit:?}:\n{input}"))
}

/// Every rule kind the named methods use: a mutant may put one where another belongs.
fn rule_kinds() -> Vec<String> {
    let mut kinds = std::collections::BTreeSet::new();
    for name in METHOD_NAMES {
        let text = Method::named(name).unwrap().to_toml();
        for line in text.lines().filter(|l| l.starts_with("kind = ")) {
            kinds.insert(line["kind = ".len()..].trim_matches('"').to_string());
        }
    }
    kinds.into_iter().collect()
}

#[test]
fn mutated_methods_are_refused_in_one_line_or_run_to_an_end() {
    let cell = Workcell::default();
    let kinds = rule_kinds();
    let kinds: Vec<&str> = kinds.iter().map(String::as_str).collect();
    let mut stream = Stream(27);
    let (mut refused, mut ran) = (0, 0);
    for case in 0..600 {
        let method = Method::named(METHOD_NAMES[case % METHOD_NAMES.len()]).unwrap();
        let text = mutant(&method.to_toml(), &kinds, &mut stream);
        let mutated = match method.with_overrides(&text, &cell) {
            Err(error) => {
                assert_one_line(&error.to_string(), &text);
                refused += 1;
                continue;
            }
            Ok(mutated) => mutated,
        };
        // Running every accepted mutant would take minutes; a spread of them shows the rest.
        if case % 13 != 0 {
            continue;
        }
        ran += 1;
        let end = within(Duration::from_secs(60), &text, move || {
            let objects = vec![FakeObject::cylinder(
                Point2::new(0.05, 0.6),
                0.0375,
                0.25,
                0.45,
            )];
            let mut robot = FakeRobot::new(Workcell::default(), objects, 900.0);
            blindgrasp_method::run(&mut robot, &mutated.config, &mut ()).end
        });
        if let RunEnd::Failed { reason } = &end {
            assert_one_line(reason, &text);
        }
    }
    // The mutants reach both ways: most are refused, some run.
    assert!(refused > 300, "{refused} refused");
    assert!(ran >= 10, "{ran} ran");
}

const SCENE: &str = r#"seed = 5
time_limit_s = 20.0

[sensors]
preset = "lab"
skin_noise = 1.0
ft_noise_n = 3.6

[[object]]
kind = "chips_can"
x = 0.0
y = 0.6
yaw_deg = 10.0
mass_kg = 0.45

[[object]]
kind = "box"
x = 0.25
y = 0.75
size = [0.05, 0.07, 0.2]
friction = 0.7

[[object]]
kind = "cylinder"
x = -0.2
y = 0.55
radius = 0.04
height = 0.19
"#;

#[test]
fn mutated_scenes_are_refused_in_one_line_or_run_within_their_time_limit() {
    let workcell = Arc::new(Workcell::default());
    let kinds = [
        "chips_can",
        "box",
        "cylinder",
        "paper",
        "noisy-ft",
        "teapot",
    ];
    let mut stream = Stream(31);
    let (mut refused, mut ran) = (0, 0);
    for case in 0..400 {
        let text = mutant(SCENE, &kinds, &mut stream);
        let scene = match Scene::from_toml(&text, &workcell.cell) {
            Err(error) => {
                assert_one_line(&error.to_string(), &text);
                refused += 1;
                continue;
            }
            Ok(scene) => scene,
        };
        if case % 40 != 0 {
            continue;
        }
        ran += 1;
        // At most 20 simulated seconds each: the suite's few seconds.
        let scene = Scene {
            time_limit_s: scene.time_limit_s.min(20.0),
            ..scene
        };
        let limit_s = scene.time_limit_s;
        let simulation = Simulation::new(&workcell, World::physical());
        let result = within(Duration::from_secs(120), &text, move || {
            run_scene(&scene, &simulation, &Method::named("tuned").unwrap())
        });
        let sim_time_s = result.sim_time_s;
        assert!(
            sim_time_s <= limit_s + 1.0,
            "{sim_time_s} s of {limit_s}:\n{text}"
        );
    }
    assert!(refused > 100, "{refused} refused");
    assert!(ran >= 3, "{ran} ran");
}

#[test]
fn mutated_worlds_are_refused_in_one_line_or_run_within_their_time_limit() {
    let workcell = Arc::new(Workcell::default());
    let kinds = [
        "bullet",
        "ours",
        "spread",
        "fill",
        "centre_at",
        "density",
        "fast",
    ];
    let mut stream = Stream(37);
    let (mut refused, mut ran) = (0, 0);
    let scene = Scene {
        time_limit_s: 20.0,
        ..Scene::from_toml(SCENE, &workcell.cell).expect("the fuzz scene")
    };
    for case in 0..400 {
        let name = WORLD_NAMES[case % WORLD_NAMES.len()];
        let text = mutant(&World::named(name).unwrap().to_toml(), &kinds, &mut stream);
        let world = match World::from_toml(&text, name) {
            Err(error) => {
                assert_one_line(&error.to_string(), &text);
                refused += 1;
                continue;
            }
            Ok(world) => world,
        };
        if case % 20 != 0 {
            continue;
        }
        ran += 1;
        let (scene, simulation) = (scene.clone(), Simulation::new(&workcell, world));
        let result = within(Duration::from_secs(120), &text, move || {
            run_scene(&scene, &simulation, &Method::named("tuned").unwrap())
        });
        assert!(
            result.sim_time_s <= 21.0,
            "{} s:\n{text}",
            result.sim_time_s
        );
        if let Some(reason) = &result.failure {
            assert_one_line(reason, &text);
        }
    }
    assert!(refused > 100, "{refused} refused");
    assert!(ran >= 5, "{ran} ran");
}

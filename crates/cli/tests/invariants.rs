//! The layering rules of ARCHITECTURE.md, checked on the sources.

use std::path::{Path, PathBuf};

/// Every `.rs` file under `crates/<name>/src`, with its text before any `#[cfg(test)]`.
fn sources(crate_name: &str) -> Vec<(PathBuf, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(crate_name)
        .join("src");
    let mut files = Vec::new();
    let mut dirs = vec![root];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).expect("a source folder") {
            let path = entry.expect("an entry").path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let text = std::fs::read_to_string(&path).expect("a source file");
                let code = text.split("#[cfg(test)]").next().unwrap_or("").to_string();
                files.push((path, code));
            }
        }
    }
    assert!(!files.is_empty(), "no sources for {crate_name}");
    files
}

#[test]
fn nothing_above_the_simulator_names_the_engine() {
    for crate_name in [
        "model",
        "hardware",
        "method",
        "experiments",
        "cli",
        "real",
        "vcell",
    ] {
        for (path, code) in sources(crate_name) {
            let engine_crates = ["rapier3d", "parry", "mujoco_rs", "blindgrasp_sim_mujoco"];
            assert!(
                !engine_crates.iter().any(|name| code.contains(name)),
                "{} names a physics engine's crate",
                path.display()
            );
            // The engine is the simulator's choice, made by name on the command line: the
            // method and the experiments run the same over either.
            let lower = code.to_lowercase();
            let names_one = lower.contains("rapier") || lower.contains("mujoco");
            assert!(
                !(["method", "experiments"].contains(&crate_name) && names_one),
                "{} names a physics engine",
                path.display()
            );
        }
    }
}

#[test]
fn the_real_backend_never_names_the_simulator_and_the_method_never_names_a_backend() {
    for (crate_name, banned) in [
        ("real", ["blindgrasp_sim", "blindgrasp_vcell"].as_slice()),
        (
            "method",
            &["blindgrasp_sim", "blindgrasp_real", "blindgrasp_vcell"],
        ),
        (
            "hardware",
            &["blindgrasp_sim", "blindgrasp_real", "blindgrasp_vcell"],
        ),
    ] {
        for (path, code) in sources(crate_name) {
            for name in banned {
                assert!(!code.contains(name), "{} names {name}", path.display());
            }
        }
    }
}

#[test]
fn the_workcell_is_built_once_by_the_binary() {
    let builders = [
        "Workcell::default()",
        "Cell::default()",
        "Ur10e::default()",
        "Rg6::default()",
        "arm_pads()",
        "arm_capsules()",
    ];
    for crate_name in ["hardware", "sim", "method", "experiments", "cli"] {
        for (path, code) in sources(crate_name) {
            let allowed = path.ends_with("cli/src/main.rs");
            for builder in builders {
                assert!(
                    allowed || !code.contains(builder),
                    "{} builds its own workcell part with {builder}",
                    path.display()
                );
            }
        }
    }
    let (_, main) = sources("cli")
        .into_iter()
        .find(|(p, _)| p.ends_with("main.rs"))
        .expect("the binary's main.rs");
    assert_eq!(main.matches("Workcell::default()").count(), 1);
}

#[test]
fn algorithm_1_is_planned_in_one_place() {
    // The skin method and the baseline drive the same planner; neither lays out sweeps or
    // combines contacts on its own.
    let planning = [
        "sweep(&",
        "orthogonal_sweep(",
        "ray_intersection(",
        "surfaces_plus_radius(",
        "circle_through(",
    ];
    for (path, code) in sources("method") {
        let home = path.ends_with("algorithm1.rs") || path.ends_with("geometry.rs");
        for call in planning {
            assert!(
                home || !code.contains(call),
                "{} plans Algorithm 1's sweeps itself ({call})",
                path.display()
            );
        }
    }
}

#[test]
fn every_type_of_the_method_has_its_methods_in_one_file() {
    // A stage is one file: its planner's rules and the driver that runs them. A type whose
    // inherent `impl` blocks spread over files is state written in one and read in another.
    let mut homes: std::collections::BTreeMap<String, String> = Default::default();
    for (path, code) in sources("method") {
        let file = path.file_name().unwrap().to_string_lossy().into_owned();
        for line in code.lines().map(str::trim_start) {
            let Some(rest) = line.strip_prefix("impl") else {
                continue;
            };
            if !(rest.starts_with('<') || rest.starts_with(' ')) || rest.contains(" for ") {
                continue;
            }
            // `impl<'a, R: Robot> Session<'a, R> {` → `Session`.
            let after_generics = match rest.strip_prefix('<') {
                Some(inner) => closing_angle(inner).map_or("", |end| &inner[end + 1..]),
                None => rest,
            };
            let name: String = after_generics
                .trim_start()
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            let home = homes.entry(name.clone()).or_insert_with(|| file.clone());
            assert_eq!(
                *home, file,
                "`{name}` has methods in method/src/{home} and method/src/{file}"
            );
        }
    }
    assert!(homes.contains_key("Session") && homes.contains_key("Algorithm1"));
}

/// The index of the `>` closing the generics whose `<` came just before `text`.
fn closing_angle(text: &str) -> Option<usize> {
    let mut depth = 1;
    for (i, c) in text.char_indices() {
        match c {
            '<' => depth += 1,
            '>' => {
                depth -= 1;
                if depth == 0 {
                    return Some(i);
                }
            }
            _ => {}
        }
    }
    None
}

#[test]
fn the_table_map_is_built_from_events_alone() {
    // The method keeps the map from the events it emits, and the pictures rebuild it from a
    // run's timeline: it must not read the robot, or the two would differ.
    let (_, code) = sources("method")
        .into_iter()
        .find(|(path, _)| path.ends_with("map.rs"))
        .expect("method/src/map.rs");
    for forbidden in ["blindgrasp_hardware", "Robot", "Session"] {
        assert!(!code.contains(forbidden), "map.rs names {forbidden}");
    }
}

#[test]
fn the_methods_motions_take_their_numbers_from_the_config() {
    // Every policy number is a parameter of `MethodConfig` (its value in `presets.rs`); the
    // code that moves the robot holds no fractional literal outside a named constant (unit
    // tests, at a file's end, are not motions).
    for (path, code) in sources("method") {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if ["presets.rs", "config.rs", "geometry.rs"].contains(&name.as_str()) {
            continue;
        }
        let code = code.split("#[cfg(test)]").next().unwrap_or_default();
        for (number, line) in code.lines().enumerate() {
            let line = line.split("//").next().unwrap_or("");
            let declaration = line
                .trim_start()
                .trim_start_matches("pub(crate) ")
                .trim_start_matches("pub ");
            if declaration.starts_with("const ") {
                continue;
            }
            let literal = line
                .split(|c: char| !(c.is_ascii_digit() || c == '.'))
                .find(|token| {
                    let mut parts = token.split('.');
                    let digits = |p: Option<&str>| {
                        p.is_some_and(|p| !p.is_empty() && p.chars().all(|c| c.is_ascii_digit()))
                    };
                    // Whole numbers (2.0 × a half extent) are geometry, not policy.
                    digits(parts.next()) && digits(parts.next()) && !token.ends_with(".0")
                });
            assert!(
                literal.is_none(),
                "{}:{}: literal {} in the method's motions",
                path.display(),
                number + 1,
                literal.unwrap_or_default()
            );
        }
    }
}

#[test]
fn the_method_never_sees_the_world() {
    // The world is the simulator's truth (an object's mass, its friction): a method that read
    // it would not be blind, and could not run on a real cell.
    for (path, code) in sources("method").into_iter().chain(sources("hardware")) {
        for forbidden in ["model::world", "World::", "WorldConfig"] {
            assert!(
                !code.contains(forbidden),
                "{} names the world ({forbidden})",
                path.display()
            );
        }
    }
}

/// Every `.rs` file of `crate_name`: sources, tests, examples, benches and build script,
/// test modules included.
fn every_rust_file(crate_name: &str) -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(crate_name);
    let mut texts = Vec::new();
    let mut dirs = vec![root];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).expect("a crate folder") {
            let path = entry.expect("an entry").path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                texts.push(std::fs::read_to_string(&path).expect("a source file"));
            }
        }
    }
    texts
}

/// The dependencies a manifest's `[dependencies]` and `[dev-dependencies]` name.
fn dependencies(manifest: &str) -> Vec<String> {
    let mut names = Vec::new();
    let mut in_section = false;
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            in_section = line == "[dependencies]" || line == "[dev-dependencies]";
        } else if in_section && !line.is_empty() && !line.starts_with('#') {
            let key = line.split(['=', '.', ' ']).next().unwrap_or("");
            names.push(key.to_string());
        }
    }
    names
}

#[test]
fn every_dependency_a_manifest_names_is_used() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for entry in std::fs::read_dir(&crates).expect("the crates folder") {
        let dir = entry.expect("an entry").path();
        let crate_name = dir.file_name().unwrap().to_string_lossy().into_owned();
        let manifest = std::fs::read_to_string(dir.join("Cargo.toml")).expect("a manifest");
        let texts = every_rust_file(&crate_name);
        for dependency in dependencies(&manifest) {
            let name = dependency.replace('-', "_");
            assert!(
                texts.iter().any(|t| t.contains(&format!("{name}::"))),
                "crates/{crate_name}/Cargo.toml names {dependency}, which no file of it uses"
            );
        }
    }
}

/// The method's named numbers outside its config, each with why it is no parameter: the
/// resolution of a computation, not a rule of the method.
const METHOD_CONSTANTS: [(&str, &str); 5] = [
    ("MAX_WINDOW_SAMPLES", "a bound on the force mean's buffer"),
    (
        "PAN_CLEAR_STEP_RAD",
        "the resolution of a pan's swept-clear check",
    ),
    ("CELL_M", "the table map's resolution"),
    (
        "PAN_CARVE_STEP_RAD",
        "the resolution the map is carved at along a pan",
    ),
    (
        "CLEARANCE_CHECK_STEP_S",
        "the time step planned motions are checked at",
    ),
];

#[test]
fn every_named_number_of_the_method_outside_its_config_is_accounted_for() {
    for (path, code) in sources("method") {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if ["presets.rs", "config.rs", "validate.rs"].contains(&name.as_str()) {
            continue;
        }
        for line in code.lines() {
            let declaration = line
                .trim_start()
                .trim_start_matches("pub(crate) ")
                .trim_start_matches("pub ");
            let Some(rest) = declaration.strip_prefix("const ") else {
                continue;
            };
            let (constant, kind) = rest.split_once(':').unwrap_or((rest, ""));
            let (constant, kind) = (constant.trim(), kind.trim_start());
            // Numbers only: a struct's named value (`GraspOffset::NONE`) is no rule.
            if !["f64", "usize", "u32", "u64", "i32"]
                .iter()
                .any(|t| kind.starts_with(t))
            {
                continue;
            }
            assert!(
                METHOD_CONSTANTS.iter().any(|(c, _)| *c == constant),
                "{}: `{constant}` is a number of the method outside its config: make it a \
                 parameter, or say in METHOD_CONSTANTS why it is none",
                path.display()
            );
        }
    }
}

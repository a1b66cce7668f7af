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
    for crate_name in ["model", "hardware", "method", "experiments", "cli"] {
        for (path, code) in sources(crate_name) {
            assert!(
                !code.contains("rapier3d") && !code.contains("parry"),
                "{} names the physics engine",
                path.display()
            );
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

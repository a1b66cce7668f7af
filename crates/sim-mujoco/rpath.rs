// Shared by the build scripts of the crates whose binaries or tests link MuJoCo (this one, the
// simulator's and the CLI's): with the `mujoco` feature, their rpath is where
// scripts/fetch-mujoco put the library, so that they find it without LD_LIBRARY_PATH.

fn link_mujoco_rpath() {
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_none() {
        return;
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let lib = root.join(".mujoco/3.17.0/lib");
    let lib = lib.canonicalize().unwrap_or(lib);
    println!("cargo::rustc-link-arg=-Wl,-rpath,{}", lib.display());
}

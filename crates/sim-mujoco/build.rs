//! With the `mujoco` feature, this crate's binaries and tests find libmujoco without
//! LD_LIBRARY_PATH.

include!("../sim-mujoco/rpath.rs");

fn main() {
    link_mujoco_rpath();
}

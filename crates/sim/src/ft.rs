//! The wrist force/torque sensor: the reaction of the weld between flange and gripper,
//! gravity-compensated for the gripper, plus Gaussian noise, at 500 Hz.

use nalgebra::Vector3;

use blindgrasp_hardware::Wrench;

use crate::noise::Noise;

/// Torque noise: the UR10e datasheet's torque precision (0.2 N·m) as one standard deviation.
const TORQUE_NOISE_NM: f64 = 0.2;

pub(crate) struct FtSensor {
    noise: Noise,
    force_sigma_n: f64,
    gripper_mass_kg: f64,
    latest: Wrench,
}

pub(crate) const GRAVITY_M_S2: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

impl FtSensor {
    pub fn new(seed: u64, force_sigma_n: f64, gripper_mass_kg: f64) -> Self {
        FtSensor {
            noise: Noise::new(seed, 2),
            force_sigma_n,
            gripper_mass_kg,
            latest: Wrench {
                time_s: 0.0,
                force_n: Vector3::zeros(),
                torque_nm: Vector3::zeros(),
            },
        }
    }

    pub fn latest(&self) -> Wrench {
        self.latest
    }

    /// One sample from the force and torque the flange exerts on the gripper. The sensor reads
    /// the external load on the tool: the opposite of that, less the gripper's own weight
    /// (and, like a real sensor, it cannot tell the gripper's inertia from a load).
    pub fn sample(
        &mut self,
        time_s: f64,
        flange_on_gripper_n: Vector3<f64>,
        flange_on_gripper_nm: Vector3<f64>,
        gravity_torque_nm: Vector3<f64>,
    ) -> Wrench {
        let force = -flange_on_gripper_n - self.gripper_mass_kg * GRAVITY_M_S2;
        let torque = -flange_on_gripper_nm - gravity_torque_nm;
        let sigma = self.force_sigma_n;
        let noise_f = Vector3::new(
            self.noise.normal(sigma),
            self.noise.normal(sigma),
            self.noise.normal(sigma),
        );
        let sigma_t = if sigma > 0.0 { TORQUE_NOISE_NM } else { 0.0 };
        let noise_t = Vector3::new(
            self.noise.normal(sigma_t),
            self.noise.normal(sigma_t),
            self.noise.normal(sigma_t),
        );
        self.latest = Wrench {
            time_s,
            force_n: force + noise_f,
            torque_nm: torque + noise_t,
        };
        self.latest
    }
}

//! The wrist force/torque sensor: the reaction of the weld between flange and gripper, plus
//! Gaussian noise, a drifting bias and saturation when the scene asks for them, then
//! gravity-compensated for the gripper, at 500 Hz.

use nalgebra::Vector3;

use blindgrasp_hardware::Wrench;
use blindgrasp_model::scene::SensorSettings;
use blindgrasp_model::workcell::Workcell;

use crate::noise::Noise;

pub(crate) struct FtSensor {
    noise: Noise,
    drift_noise: Noise,
    settings: SensorSettings,
    sample_period_s: f64,
    range_n: f64,
    torque_precision_nm: f64,
    gripper_mass_kg: f64,
    bias_n: Vector3<f64>,
    latest: Wrench,
}

pub(crate) const GRAVITY_M_S2: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

impl FtSensor {
    pub fn new(seed: u64, settings: SensorSettings, workcell: &Workcell) -> Self {
        FtSensor {
            noise: Noise::new(seed, 2),
            drift_noise: Noise::new(seed, 3),
            settings,
            sample_period_s: 1.0 / workcell.ft.rate_hz,
            range_n: workcell.ft.range_n,
            torque_precision_nm: workcell.ft.torque_precision_nm,
            gripper_mass_kg: workcell.gripper.total_mass_kg(),
            bias_n: Vector3::zeros(),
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
    /// the load on the tool: the opposite of that, with its noise, bias and range; the
    /// controller then takes off the gripper's own weight (and, like a real one, cannot tell
    /// the gripper's inertia from a load).
    pub fn sample(
        &mut self,
        time_s: f64,
        flange_on_gripper_n: Vector3<f64>,
        flange_on_gripper_nm: Vector3<f64>,
        gravity_torque_nm: Vector3<f64>,
    ) -> Wrench {
        let drift = self.settings.ft_drift_n_per_sqrt_s;
        if drift > 0.0 {
            let step = drift * self.sample_period_s.sqrt();
            let walk = self.gaussian(step, true);
            self.bias_n += walk;
        }
        let sigma = self.settings.ft_noise_n;
        let mut sensed = -flange_on_gripper_n + self.bias_n + self.gaussian(sigma, false);
        if self.settings.ft_saturates {
            sensed = sensed.map(|f| f.clamp(-self.range_n, self.range_n));
        }
        let force = sensed - self.gripper_mass_kg * GRAVITY_M_S2;
        let sigma_t = if sigma > 0.0 {
            self.torque_precision_nm
        } else {
            0.0
        };
        let torque = -flange_on_gripper_nm - gravity_torque_nm + self.gaussian(sigma_t, false);
        self.latest = Wrench {
            time_s,
            force_n: force,
            torque_nm: torque,
        };
        self.latest
    }

    /// Three independent normal draws, from the drift's own stream or the noise's.
    fn gaussian(&mut self, sigma: f64, drift: bool) -> Vector3<f64> {
        let noise = if drift {
            &mut self.drift_noise
        } else {
            &mut self.noise
        };
        Vector3::new(
            noise.normal(sigma),
            noise.normal(sigma),
            noise.normal(sigma),
        )
    }
}

//! Detection that follows the sensor: the wrist's noise measured at rest, and the force
//! mean that keeps every threshold the same number of noise σ's away (`ForceFilter`).

use nalgebra::Vector3;

use blindgrasp_hardware::StopWhen;

use crate::config::HoldCheck;

/// Longest force mean the method asks for: a second at 500 Hz. Longer, a sweep at 5 cm/s
/// pushes an object several centimetres before the mean has risen.
const MAX_WINDOW_SAMPLES: usize = 500;

/// The largest per-axis standard deviation of `samples`.
pub fn noise_sigma_n(samples: &[Vector3<f64>]) -> f64 {
    let n = samples.len() as f64;
    if samples.len() < 2 {
        return 0.0;
    }
    let mean = samples.iter().sum::<Vector3<f64>>() / n;
    let variance = samples
        .iter()
        .map(|s| (s - mean).component_mul(&(s - mean)))
        .sum::<Vector3<f64>>()
        / (n - 1.0);
    variance.max().sqrt()
}

/// The fewest samples, at least `sensor_window`, whose mean's noise (`sigma_n`/√n) keeps
/// `threshold_n` at `sigmas` times it.
pub fn window_samples(sigma_n: f64, sigmas: f64, threshold_n: f64, sensor_window: usize) -> usize {
    let needed = (sigmas * sigma_n / threshold_n).powi(2).ceil();
    if needed.is_finite() {
        (needed as usize).clamp(sensor_window, MAX_WINDOW_SAMPLES.max(sensor_window))
    } else {
        sensor_window
    }
}

/// Samples on each side of a weighing for `sigmas` times the noise of the difference of two
/// means to be `min_weight_n`, at `sigma_n` per sample.
pub fn weighing_samples(sigma_n: f64, sigmas: f64, min_weight_n: f64) -> usize {
    let needed = 2.0 * (sigmas * sigma_n / min_weight_n).powi(2);
    if needed.is_finite() {
        needed.ceil().max(1.0) as usize
    } else {
        usize::MAX
    }
}

/// A lifted grasp weighed: the vertical load gained between the samples at rest before it
/// (`empty`) and after the lift, and the noise of that difference (each side's σ from its own
/// spread, its noisiest axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weighing {
    pub load_n: f64,
    pub noise_n: f64,
}

impl Weighing {
    pub fn of(empty: &[Vector3<f64>], lifted: &[Vector3<f64>]) -> Weighing {
        let mean_z = |s: &[Vector3<f64>]| s.iter().map(|f| f.z).sum::<f64>() / s.len() as f64;
        let variance_of_mean = |s: &[Vector3<f64>]| noise_sigma_n(s).powi(2) / s.len() as f64;
        Weighing {
            // The sensor reads the held weight as a force down.
            load_n: mean_z(empty) - mean_z(lifted),
            noise_n: (variance_of_mean(empty) + variance_of_mean(lifted)).sqrt(),
        }
    }

    /// Whether at least `min_weight_n` came along (no samples on a side: no evidence of it).
    pub fn holds(&self, min_weight_n: f64) -> bool {
        self.load_n >= min_weight_n
    }
}

/// The wrist's noise measured at rest, and the force mean it sets for every later force stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestNoise {
    /// Per sample, its noisiest axis.
    pub sigma_n: f64,
    /// Samples in the mean that keeps the smallest threshold `sigmas` times the mean's noise.
    pub window_samples: usize,
}

impl RestNoise {
    /// The noise of `samples` taken at rest, and the mean that keeps `threshold_n` at
    /// `sigmas` times it, at least the sensor's own `sensor_window`.
    pub fn of(
        samples: &[Vector3<f64>],
        sigmas: f64,
        threshold_n: f64,
        sensor_window: usize,
    ) -> RestNoise {
        let sigma_n = noise_sigma_n(samples);
        RestNoise {
            sigma_n,
            window_samples: window_samples(sigma_n, sigmas, threshold_n, sensor_window),
        }
    }
}

/// One side of a weighing under `hold`: at most `max_window_s` of samples at rest, and as many
/// as `weighing_samples` asks for at the measured `noise` (all the window holds where the run
/// measured none); `None` where the grasp is trusted, not weighed.
pub fn weighing_window(hold: HoldCheck, noise: Option<RestNoise>) -> Option<(f64, usize)> {
    let HoldCheck::Weigh {
        max_window_s,
        min_weight_n,
        sigmas,
        ..
    } = hold
    else {
        return None;
    };
    let count = noise.map_or(usize::MAX, |n| {
        weighing_samples(n.sigma_n, sigmas, min_weight_n)
    });
    Some((max_window_s, count))
}

/// `stop` with the force mean `noise` set; the sensor's own where the run did not measure it.
pub fn with_force_mean(stop: StopWhen, noise: Option<RestNoise>) -> StopWhen {
    stop.with_force_window(noise.map(|n| n.window_samples))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples_around(z_n: f64, spread_n: f64, n: usize) -> Vec<Vector3<f64>> {
        (0..n)
            .map(|k| {
                let wobble = if k % 2 == 0 { spread_n } else { -spread_n };
                Vector3::new(wobble, -wobble, z_n + wobble)
            })
            .collect()
    }

    #[test]
    fn a_lifted_object_is_weighed_against_the_empty_gripper() {
        let empty = samples_around(0.5, 3.6, 86);
        // A 450 g can held: 4.4 N down.
        let can = Weighing::of(&empty, &samples_around(0.5 - 4.4, 3.6, 86));
        assert!((can.load_n - 4.4).abs() < 1e-9);
        assert!(can.holds(2.2));
        // 86 samples each side at 3.6 N: the difference known to 0.55 N.
        assert!((can.noise_n - 0.55).abs() < 0.01, "{can:?}");
        // Nothing came along: the same force as before.
        assert!(!Weighing::of(&empty, &samples_around(0.5, 3.6, 86)).holds(2.2));
        // No samples at all: no load.
        assert!(!Weighing::of(&[], &[]).holds(2.2));
    }

    #[test]
    fn a_noisier_wrist_is_weighed_over_more_samples() {
        // The UR10e's 3.6 N: 86 samples keep 4σ of the two means' difference at 2.2 N.
        assert_eq!(weighing_samples(3.6, 4.0, 2.2), 86);
        assert_eq!(weighing_samples(7.2, 4.0, 2.2), 343);
        assert_eq!(weighing_samples(0.0, 4.0, 2.2), 1);
    }

    #[test]
    fn the_noise_is_the_noisiest_axis_spread() {
        let samples: Vec<Vector3<f64>> = (0..1000)
            .map(|i| {
                let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                Vector3::new(sign * 2.0, sign * 7.0, 5.0)
            })
            .collect();
        assert!((noise_sigma_n(&samples) - 7.0).abs() < 0.01);
        assert_eq!(noise_sigma_n(&samples[..1]), 0.0);
    }

    #[test]
    fn a_noisier_sensor_gets_a_longer_mean_and_a_quiet_one_the_sensors_own() {
        // The UR10e's 3.6 N through its 25 samples: 3 N is 4.2σ, nothing to change.
        assert_eq!(window_samples(3.6, 4.0, 3.0, 25), 25);
        // Doubled: four times the samples, halving the mean's noise back.
        assert_eq!(window_samples(7.2, 4.0, 3.0, 25), 93);
        assert_eq!(window_samples(0.0, 4.0, 3.0, 25), 25);
        assert_eq!(window_samples(1000.0, 4.0, 3.0, 25), MAX_WINDOW_SAMPLES);
    }

    #[test]
    fn a_weighing_samples_as_the_measured_noise_asks_within_its_window() {
        let weigh = HoldCheck::Weigh {
            settle_s: 0.3,
            max_window_s: 1.0,
            min_weight_n: 2.2,
            sigmas: 4.0,
        };
        assert_eq!(weighing_window(HoldCheck::Trust, None), None);
        assert_eq!(weighing_window(weigh, None), Some((1.0, usize::MAX)));
        let ur10e = RestNoise {
            sigma_n: 3.6,
            window_samples: 25,
        };
        assert_eq!(weighing_window(weigh, Some(ur10e)), Some((1.0, 86)));
    }

    #[test]
    fn the_noise_measured_at_rest_sets_the_mean_of_every_stop() {
        let stop = StopWhen::force_above(3.0);
        assert_eq!(with_force_mean(stop, None), stop);
        let noisy = RestNoise::of(&samples_around(0.5, 7.2, 1000), 4.0, 3.0, 25);
        assert!((noisy.sigma_n - 7.2).abs() < 0.01, "{noisy:?}");
        assert_eq!(noisy.window_samples, 93);
        assert_eq!(
            with_force_mean(stop, Some(noisy)).force_window_samples,
            Some(93)
        );
    }
}

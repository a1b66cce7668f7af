//! Detection that follows the sensor: the wrist's noise measured at rest, and the force
//! mean that keeps every threshold the same number of noise σ's away (`ForceFilter`).

use nalgebra::Vector3;

use blindgrasp_hardware::{Robot, StopWhen};

use crate::config::ForceFilter;
use crate::events::{Event, Observer};
use crate::session::{Session, Step};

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

impl<R: Robot, O: Observer<R>> Session<'_, R, O> {
    /// Measures the wrist's noise at rest and sets the force mean every later force stop
    /// uses, when the method asks for it.
    pub fn adapt_force_filter(&mut self) -> Step<()> {
        let ForceFilter::FromRestNoise { rest_s, sigmas } = self.config.localization.force_filter
        else {
            return Ok(());
        };
        let ft = self.robot.workcell().ft;
        let samples = self.forces_at_rest(rest_s, usize::MAX)?;
        let sigma_n = noise_sigma_n(&samples);
        let window = window_samples(
            sigma_n,
            sigmas,
            self.config.smallest_force_threshold_n(),
            ft.filter_window_samples,
        );
        self.force_window_samples = Some(window);
        self.force_sigma_n = Some(sigma_n);
        self.emit(Event::ForceNoise {
            sigma_n,
            samples: samples.len(),
            window_samples: window,
        });
        Ok(())
    }

    /// New wrist force samples, the arm still, until there are `count` or `max_s` has passed.
    pub fn forces_at_rest(&mut self, max_s: f64, count: usize) -> Step<Vec<Vector3<f64>>> {
        let period_s = 1.0 / self.robot.workcell().ft.rate_hz;
        let mut samples = Vec::new();
        let mut last_time_s = f64::NEG_INFINITY;
        let end_s = self.robot.time_s() + max_s;
        while self.robot.time_s() < end_s && samples.len() < count {
            self.robot.wait(period_s)?;
            let wrench = self.robot.wrench();
            if wrench.time_s > last_time_s {
                last_time_s = wrench.time_s;
                samples.push(wrench.force_n);
            }
        }
        Ok(samples)
    }

    /// `stop` with the force mean this run chose.
    pub fn force_stop(&self, stop: StopWhen) -> StopWhen {
        stop.with_force_window(self.force_window_samples)
    }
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
}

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

impl<R: Robot, O: Observer<R>> Session<'_, R, O> {
    /// Measures the wrist's noise at rest and sets the force mean every later force stop
    /// uses, when the method asks for it.
    pub fn adapt_force_filter(&mut self) -> Step<()> {
        let ForceFilter::FromRestNoise { rest_s, sigmas } = self.config.localization.force_filter
        else {
            return Ok(());
        };
        let ft = self.robot.workcell().ft;
        let period_s = 1.0 / ft.rate_hz;
        let mut samples = Vec::new();
        let mut last_time_s = f64::NEG_INFINITY;
        let end_s = self.robot.time_s() + rest_s;
        while self.robot.time_s() < end_s {
            self.robot.wait(period_s)?;
            let wrench = self.robot.wrench();
            if wrench.time_s > last_time_s {
                last_time_s = wrench.time_s;
                samples.push(wrench.force_n);
            }
        }
        let sigma_n = noise_sigma_n(&samples);
        let window = window_samples(
            sigma_n,
            sigmas,
            self.config.smallest_force_threshold_n(),
            ft.filter_window_samples,
        );
        self.force_window_samples = Some(window);
        self.emit(Event::ForceNoise {
            sigma_n,
            samples: samples.len(),
            window_samples: window,
        });
        Ok(())
    }

    /// `stop` with the force mean this run chose.
    pub fn force_stop(&self, stop: StopWhen) -> StopWhen {
        stop.with_force_window(self.force_window_samples)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

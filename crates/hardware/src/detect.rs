//! Contact detectors on sensor streams, shared by every backend: the robot controller runs
//! these at the sensor rate and stops the motion when one fires.

use nalgebra::Vector3;

/// Wrist-force contact detector: the mean force over the last `window` samples — its
/// magnitude, or its component along a given direction — against a threshold.
///
/// Averaging trades latency for noise: with σ = 3.6 N per sample (UR10e) a 25-sample window
/// at 500 Hz (50 ms) gives σ ≈ 0.72 N on the mean, so a 3 N threshold is ~4σ per axis, while
/// a real push reaches it within a few millimetres of travel at sweep speeds.
#[derive(Debug, Clone)]
pub struct ForceDetector {
    window: usize,
    threshold_n: f64,
    along: Option<Vector3<f64>>,
    samples: std::collections::VecDeque<Vector3<f64>>,
    sum: Vector3<f64>,
}

impl ForceDetector {
    pub fn new(window: usize, threshold_n: f64, along: Option<Vector3<f64>>) -> Self {
        let window = window.max(1);
        ForceDetector {
            window,
            threshold_n,
            along,
            samples: std::collections::VecDeque::with_capacity(window),
            sum: Vector3::zeros(),
        }
    }

    /// A whole window of samples has been seen.
    pub fn is_full(&self) -> bool {
        self.samples.len() >= self.window
    }

    /// Feeds one sample; returns the filtered force if it crossed the threshold.
    pub fn push(&mut self, force_n: Vector3<f64>) -> Option<Vector3<f64>> {
        self.samples.push_back(force_n);
        self.sum += force_n;
        if self.samples.len() > self.window {
            let old = self.samples.pop_front().expect("non-empty");
            self.sum -= old;
        }
        if self.samples.len() < self.window {
            return None;
        }
        let mean = self.sum / self.window as f64;
        let measured = match self.along {
            Some(direction) => mean.dot(&direction),
            None => mean.norm(),
        };
        (measured > self.threshold_n).then_some(mean)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fires_on_a_sustained_push_not_on_one_spike() {
        let mut detector = ForceDetector::new(10, 3.0, None);
        for _ in 0..20 {
            assert_eq!(detector.push(Vector3::zeros()), None);
        }
        // One 20 N spike moves the mean by 2 N: below the threshold.
        assert_eq!(detector.push(Vector3::new(20.0, 0.0, 0.0)), None);
        for _ in 0..10 {
            assert_eq!(detector.push(Vector3::zeros()), None);
        }
        // A sustained 5 N push is seen once enough of the window holds it.
        let fired: Vec<bool> = (0..10)
            .map(|_| detector.push(Vector3::new(0.0, -5.0, 0.0)).is_some())
            .collect();
        assert_eq!(fired.iter().position(|f| *f), Some(6));
    }

    #[test]
    fn a_directional_detector_ignores_force_across_its_axis() {
        let mut detector = ForceDetector::new(5, 3.0, Some(Vector3::y()));
        for _ in 0..10 {
            assert_eq!(detector.push(Vector3::new(8.0, 0.0, 8.0)), None);
        }
        for _ in 0..4 {
            detector.push(Vector3::new(0.0, 4.0, 0.0));
        }
        assert!(detector.push(Vector3::new(0.0, 4.0, 0.0)).is_some());
    }
}

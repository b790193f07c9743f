//! The tracker's distance-to-contact as the simulation sees it: the true gap
//! plus a constant per-run bias and white noise, sampled at the tracker's
//! frame rate and held between frames (thesis Figure 5.12: sigma 0.5 mm at 25 Hz).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// A simulated proximity measurement.
#[derive(Debug, Clone)]
pub struct SimProximity {
    pub sigma: f64,
    pub bias: f64,
    /// Control cycles per tracker frame (40 at 1 kHz and 25 Hz).
    pub cycles_per_frame: u64,
    noise: Normal<f64>,
    rng: ChaCha8Rng,
    cycle: u64,
    held: f64,
}

impl SimProximity {
    /// Noise `sigma`, bias drawn from N(0, `bias_sigma`), both in metres.
    pub fn new(seed: u64, sigma: f64, bias_sigma: f64, cycles_per_frame: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let bias = Normal::new(0.0, bias_sigma.abs())
            .map(|n| n.sample(&mut rng))
            .unwrap_or(0.0);
        let noise =
            Normal::new(0.0, sigma.abs()).unwrap_or(Normal::new(0.0, 0.0).expect("zero spread"));
        Self {
            sigma,
            bias,
            cycles_per_frame: cycles_per_frame.max(1),
            noise,
            rng,
            cycle: 0,
            held: f64::INFINITY,
        }
    }

    /// This cycle's estimate for the true gap `gap`.
    pub fn measure(&mut self, gap: f64) -> f64 {
        if self.cycle.is_multiple_of(self.cycles_per_frame) {
            self.held = gap + self.bias + self.noise.sample(&mut self.rng);
        }
        self.cycle += 1;
        self.held
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_between_frames_and_is_seeded() {
        let mut a = SimProximity::new(3, 0.0005, 0.001, 40);
        let first = a.measure(0.05);
        for _ in 1..40 {
            assert_eq!(a.measure(0.01), first);
        }
        assert_ne!(a.measure(0.01), first);
        let mut b = SimProximity::new(3, 0.0005, 0.001, 40);
        assert_eq!(b.measure(0.05), first);
    }
}

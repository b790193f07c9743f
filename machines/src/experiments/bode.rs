//! The notch's frequency response, for the report's Bode plot.

use force_reflection::backward::{BackwardConfig, ReflectionChannel};
use force_reflection::filters::{BandStopDesign, Filter, db};

/// Magnitude (dB) and phase (degrees) over frequency.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Bode {
    pub hz: Vec<f64>,
    pub notch_db: Vec<f64>,
    pub notch_phase_deg: Vec<f64>,
    /// The whole force channel at the given ratio (notch, ratio split).
    pub channel_db: Vec<f64>,
    pub ratio: f64,
}

/// The default notch and force channel at ratio `ratio`, from 0.1 to 499 Hz.
pub fn notch_bode(ratio: f64) -> Result<Bode, String> {
    let cfg = BackwardConfig::default();
    let notch = BandStopDesign::default()
        .design(cfg.sample_rate_hz)
        .map_err(|e| e.to_string())?;
    let channel = ReflectionChannel::new(&cfg, ratio).map_err(|e| e.to_string())?;
    let n = 400;
    let hz: Vec<f64> = (0..n)
        .map(|k| 0.1 * (4990.0f64).powf(k as f64 / (n - 1) as f64))
        .collect();
    Ok(Bode {
        notch_db: hz
            .iter()
            .map(|&f| db(notch.frequency_response(f)))
            .collect(),
        notch_phase_deg: hz
            .iter()
            .map(|&f| notch.frequency_response(f).arg().to_degrees())
            .collect(),
        channel_db: hz
            .iter()
            .map(|&f| db(channel.frequency_response(f)))
            .collect(),
        hz,
        ratio,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bode_shows_the_band_removed() {
        let b = notch_bode(0.3).unwrap();
        for (f, g) in b.hz.iter().zip(&b.notch_db) {
            if (5.0..=25.0).contains(f) {
                assert!(*g <= -20.0, "{f} Hz: {g} dB");
            }
            if *f <= 0.5 || *f >= 30.0 {
                assert!(g.abs() < 1.0, "{f} Hz: {g} dB");
            }
        }
    }
}

//! Filter requirements of the force-reflection paths, checked twice: from the
//! analytic response and by running sinusoids through `step`.

use force_reflection::backward::{BackwardConfig, ReflectionChannel};
use force_reflection::filters::{
    BandStopDesign, BandStopResponse, Filter, db, first_order_low_pass, simulated_gain,
};

const FS: f64 = 1000.0;

fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| lo * (hi / lo).powf(k as f64 / (n - 1) as f64))
        .collect()
}

#[test]
fn notch_removes_5_to_25_hz_analytically() {
    let notch = BandStopDesign::default().design(FS).unwrap();
    for f in log_grid(5.0, 25.0, 200) {
        let a = db(notch.frequency_response(f));
        assert!(a <= -20.0, "{f} Hz: {a} dB");
    }
    for f in log_grid(0.01, 0.5, 50)
        .into_iter()
        .chain(log_grid(40.0, 499.0, 100))
    {
        let a = db(notch.frequency_response(f));
        assert!(a.abs() < 1.0, "{f} Hz: {a} dB");
    }
}

/// The wording: content above 30 Hz passes unattenuated (under 1 dB).
#[test]
fn the_default_notch_passes_everything_above_30_hz() {
    let notch = BandStopDesign::default().design(FS).unwrap();
    for f in log_grid(30.0, 499.0, 200) {
        let a = db(notch.frequency_response(f));
        assert!(a.abs() < 1.0, "{f} Hz: {a} dB");
    }
    // The stop band is equiripple: every ripple trough reaches the set
    // attenuation, none falls short of it.
    let worst = log_grid(5.0, 25.0, 400)
        .into_iter()
        .map(|f| db(notch.frequency_response(f)))
        .fold(f64::NEG_INFINITY, f64::max);
    assert!((worst + 22.0).abs() < 0.05, "{worst} dB");
    let mut n = notch.clone();
    for f in [30.0, 35.0] {
        let g = simulated_gain(&mut n, f, FS, 8.0, 10);
        assert!((20.0 * g.log10()).abs() < 1.0, "{f} Hz: gain {g}");
    }
}

/// The Butterworth band-stop of the same order and edges, still available,
/// is 9 dB down at 30 Hz and flat only from 40 Hz.
#[test]
fn the_butterworth_notch_has_the_gentler_transition() {
    let butter = BandStopDesign {
        response: BandStopResponse::Butterworth,
        ..BandStopDesign::default()
    }
    .design(FS)
    .unwrap();
    for f in log_grid(5.0, 25.0, 100) {
        assert!(db(butter.frequency_response(f)) <= -20.0, "{f} Hz");
    }
    let at30 = db(butter.frequency_response(30.0));
    assert!(at30 < -5.0, "{at30} dB");
    for f in log_grid(40.0, 499.0, 50) {
        assert!(db(butter.frequency_response(f)).abs() < 1.0, "{f} Hz");
    }
}

#[test]
fn inverse_chebyshev_notches_of_any_order_meet_their_attenuation() {
    for order in 1..=10 {
        for attenuation in [10.0, 22.0, 40.0] {
            let d = BandStopDesign {
                order,
                edge_attenuation_db: attenuation,
                ..BandStopDesign::default()
            };
            let n = d.design(FS).unwrap();
            assert_eq!(n.sections.len(), order);
            for f in log_grid(5.0, 25.0, 100) {
                let a = db(n.frequency_response(f));
                assert!(
                    a <= -attenuation + 1e-6,
                    "n {order}, A {attenuation}: {f} Hz {a} dB"
                );
            }
            let dc = n.frequency_response(0.0).norm();
            assert!((dc - 1.0).abs() < 1e-6, "n {order}: DC gain {dc}");
            // Stable: every pole inside the unit circle.
            for s in &n.sections {
                let [a1, a2] = s.a;
                assert!(a2.abs() < 1.0 && a1.abs() < 1.0 + a2, "n {order}: {s:?}");
            }
        }
    }
}

#[test]
fn notch_removes_5_to_25_hz_in_simulation() {
    let mut notch = BandStopDesign::default().design(FS).unwrap();
    for f in [5.0, 7.0, 10.0, 15.0, 20.0, 25.0] {
        let g = simulated_gain(&mut notch, f, FS, 4.0, 20);
        assert!(20.0 * g.log10() <= -20.0, "{f} Hz: gain {g}");
    }
    for f in [0.3, 0.5, 30.0, 40.0, 60.0, 150.0] {
        let g = simulated_gain(&mut notch, f, FS, 8.0, 6);
        assert!((20.0 * g.log10()).abs() < 1.0, "{f} Hz: gain {g}");
    }
}

#[test]
fn notch_edges_are_settable() {
    let d = BandStopDesign {
        low_hz: 8.0,
        high_hz: 16.0,
        ..BandStopDesign::default()
    };
    let n = d.design(FS).unwrap();
    assert!(db(n.frequency_response(8.0)) <= -21.9);
    assert!(db(n.frequency_response(16.0)) <= -21.9);
    assert!(db(n.frequency_response(5.0)) > -20.0);
    let bad = BandStopDesign {
        low_hz: 30.0,
        high_hz: 20.0,
        ..BandStopDesign::default()
    };
    assert!(bad.design(FS).is_err());
    let bad = BandStopDesign {
        high_hz: 600.0,
        ..BandStopDesign::default()
    };
    assert!(bad.design(FS).is_err());
}

#[test]
fn analytic_and_simulated_responses_agree() {
    let mut notch = BandStopDesign::default().design(FS).unwrap();
    for f in [1.0, 3.0, 30.0, 45.0] {
        let analytic = notch.frequency_response(f).norm();
        let sim = simulated_gain(&mut notch, f, FS, 8.0, 10);
        assert!((analytic - sim).abs() < 2e-3, "{f} Hz: {analytic} vs {sim}");
    }
}

#[test]
fn position_filter_is_3db_down_at_its_bandwidth() {
    for bw in [1.0, 2.5, 10.0] {
        let mut lp = first_order_low_pass(bw, FS).unwrap();
        let a = db(lp.frequency_response(bw));
        assert!((a + 10.0 * 2f64.log10()).abs() < 1e-9, "{bw} Hz: {a} dB");
        assert!((db(lp.frequency_response(bw / 100.0))).abs() < 0.01);
        let g = simulated_gain(&mut lp, bw, FS, 5.0, 10);
        assert!((g - 0.5f64.sqrt()).abs() < 2e-3, "{bw} Hz: simulated {g}");
    }
    assert!(first_order_low_pass(0.0, FS).is_err());
    assert!(first_order_low_pass(f64::NAN, FS).is_err());
}

#[test]
fn reflection_scales_the_low_band_and_passes_the_high_band() {
    let cfg = BackwardConfig::default();
    for ratio in [0.2, 0.5, 1.0] {
        let ch = ReflectionChannel::new(&cfg, ratio).unwrap();
        let low = ch.frequency_response(0.2).norm();
        assert!(
            (low / ratio - 1.0).abs() < 0.05,
            "ratio {ratio}: low-band gain {low}"
        );
        // Above the notch's upper transition band (the thesis's "above 30 Hz").
        for f in [40.0, 100.0, 300.0] {
            let high = db(ch.frequency_response(f));
            assert!(high.abs() < 1.0, "ratio {ratio}, {f} Hz: {high} dB");
        }
        for f in [6.0, 12.0, 24.0] {
            assert!(db(ch.frequency_response(f)) < -20.0);
        }
    }
    assert!(ReflectionChannel::new(&cfg, 1.5).is_err());
}

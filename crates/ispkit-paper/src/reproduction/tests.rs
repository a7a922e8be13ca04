use super::*;
use crate::platform::default_platform;
use std::f64::consts::{FRAC_1_SQRT_2, PI};

fn entry<'a>(chain: &'a [SensorEntry], key: &str) -> &'a SensorEntry {
    chain
        .iter()
        .find(|e| e.scenario_key == key)
        .unwrap_or_else(|| panic!("no {key}"))
}

fn num(e: &SensorEntry, name: &str) -> f64 {
    e.figures
        .number_of(name)
        .unwrap_or_else(|| panic!("{}: no {name} in {:?}", e.scenario_key, e.figures))
}

/// The same number, bit for bit.
fn exact(a: f64, b: f64) {
    assert_eq!(a.to_bits(), b.to_bits(), "{a} vs {b}");
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

#[test]
fn one_entry_per_signal_in_loop_order() {
    let chain = sensor_chain(&default_platform().unwrap()).unwrap();
    let keys: Vec<&str> = chain.iter().map(|e| e.scenario_key.as_str()).collect();
    assert_eq!(
        keys,
        [
            "sensors.gyro",
            "sensors.iag_resolver",
            "sensors.iag_rate",
            "sensors.oag_resolver",
            "sensors.oag_rate",
            "sensors.ieg_resolver",
            "sensors.oeg_resolver",
        ]
    );
    let signals: Vec<&str> = chain
        .iter()
        .map(|e| e.signal.split(':').next().unwrap())
        .collect();
    assert_eq!(
        signals,
        [
            "w1", "theta2", "w2_hat", "theta_A", "w2A_hat", "theta_e", "theta_E"
        ]
    );
}

/// The platform with a static 18-bit reading and a control-rate
/// tracking loop on the IAG (the chain it had before its converters).
fn static_reading_platform() -> Scenario {
    let mut s = default_platform().unwrap();
    s.sensors.iag_resolver = toml::from_str(
        "bits = 18\nnoise_deg = 0.0002\npart_class = \"stand-in: a static 18-bit reading\"\nsource = \"none\"",
    )
    .unwrap();
    s.sensors.iag_rate = toml::from_str("kind = \"tracking_loop\"\nbandwidth_hz = 50.0").unwrap();
    s
}

#[test]
fn static_reading_chain_figures_by_hand() {
    let s = static_reading_platform();
    let chain = sensor_chain(&s).unwrap();
    let g = entry(&chain, "sensors.gyro");
    assert_eq!(
        Some(g.part_class.as_str()),
        s.sensors.gyro.part_class.as_deref()
    );
    assert_eq!(Some(g.source.as_str()), s.sensors.gyro.source.as_deref());
    exact(num(g, "bandwidth_hz"), 150.0);
    exact(num(g, "noise_density_deg_s_rthz"), 0.0002);
    // 0.0002 sqrt(1 / (2 ms)) = 0.0002 sqrt(500) deg/s; ARW 60 N deg/sqrt(h);
    // the lag 1 / (2 pi 150 Hz) = 1.061 ms.
    assert!(close(num(g, "noise_rms_deg_s"), 0.004_472_136, 1e-6));
    assert!(close(num(g, "angle_random_walk_deg_rth"), 0.012, 1e-12));
    assert!(close(num(g, "delay_ms"), 1.061_033, 1e-6));
    // 18 bits: 360 / 2^18 = 0.001373291015625 deg = 2 pi / 2^18 rad.
    let a = entry(&chain, "sensors.iag_resolver");
    exact(num(a, "bits"), 18.0);
    exact(num(a, "resolution_deg"), 0.001_373_291_015_625);
    assert!(close(
        num(a, "resolution_urad"),
        2.0 * PI / 262_144.0 * 1e6,
        1e-12
    ));
    assert!(close(num(a, "resolution_urad"), 23.968_45, 1e-6));
    assert!(close(
        num(a, "noise_urad"),
        0.0002 * PI / 180.0 * 1e6,
        1e-12
    ));
    assert!(a.part_class.contains("stand-in"), "{}", a.part_class);
    // The tracking loop at 50 Hz, 1 ms: wn = 2 pi 50 at 1/sqrt 2, lag
    // 2 zeta / wn = 4.50 ms, quantization floor at 18 bits a quarter of
    // the 0.17 deg/s the estimator's docs give at 16 bits.
    let r = entry(&chain, "sensors.iag_rate");
    assert_eq!(r.figures.text_of("estimator"), Some("tracking_loop"));
    assert_eq!(r.figures.text_of("output"), Some("integrator"));
    assert!(close(num(r, "natural_frequency_rad_s"), 100.0 * PI, 1e-12));
    assert!(close(
        num(r, "delay_ms"),
        2.0 * FRAC_1_SQRT_2 / (100.0 * PI) * 1e3,
        1e-12
    ));
    assert!(close(
        num(r, "quantization_noise_deg_s"),
        0.041_507_28,
        1e-6
    ));
    let mut s16 = s.clone();
    s16.sensors.iag_resolver.bits = 16;
    let c16 = sensor_chain(&s16).unwrap();
    let q16 = num(entry(&c16, "sensors.iag_rate"), "quantization_noise_deg_s");
    assert!((q16 - 0.17).abs() < 0.005, "{q16}");
    // The rate is the IAG angle sensor's: its part class and source.
    assert_eq!(r.part_class, a.part_class);
    assert_eq!(r.source, a.source);
}

#[test]
fn converter_chain_figures_match_its_data_sheet() {
    // The platform's own chain: 64X resolvers on 16-bit converters.
    let s = default_platform().unwrap();
    let chain = sensor_chain(&s).unwrap();
    let a = entry(&chain, "sensors.iag_resolver");
    assert!(a.part_class.starts_with("64X"), "{}", a.part_class);
    assert!(a.source.contains("AD2S1210"), "{}", a.source);
    exact(num(a, "speed_ratio"), 64.0);
    exact(num(a, "bits"), 16.0);
    // 360 / (64 2^16) deg = 1.498 urad, the microradians of the paper.
    exact(num(a, "resolution_deg"), 360.0 / 4_194_304.0);
    assert!(close(num(a, "resolution_urad"), 1.498_028_1, 1e-7));
    exact(num(a, "resolution_el_deg"), 360.0 / 65_536.0);
    // The data sheet's Ka = 92.7e3 s^-2 (wn = 304 rad/s) from the
    // bandwidth and damping keys, to the rounding of 23.7 Hz.
    assert!(close(num(a, "acceleration_constant_s2"), 92.7e3, 0.005));
    assert!(close(num(a, "natural_frequency_rad_s"), 304.5, 0.005));
    // Seven internal steps per 0.1 ms substep: 70 kHz run for 67 kHz.
    assert!(close(num(a, "update_hz"), 70_000.0, 1e-12));
    // The settled angle word toggles about half an LSB rms (the comment
    // beside the key).
    let settled = num(a, "settled_noise_deg") / num(a, "resolution_deg");
    assert!((0.45..=0.5).contains(&settled), "{settled} LSB");
    let r = entry(&chain, "sensors.iag_rate");
    assert_eq!(r.figures.text_of("estimator"), Some("converter"));
    // 125 rps / 2^15 electrical, / 64; +-125 rps = 703 deg/s mechanical.
    exact(num(r, "velocity_lsb_deg_s"), 1.373_291_015_625 / 64.0);
    assert!(close(num(r, "velocity_lsb_deg_s"), 0.0215, 0.002));
    exact(num(r, "max_rate_deg_s"), 703.125);
    // Velocity-word lag 2 zeta / wn: the data sheet's t1 = 8 ms, since
    // damping = t1 wn / 2.
    assert!(close(num(r, "delay_ms"), 8.0, 0.005));
    // The IEG only models the angle word.
    let e = entry(&chain, "sensors.ieg_resolver");
    assert!(e.figures.text_of("model").unwrap().contains("settled"));
}

#[test]
fn absent_documentation_and_ideal_sensors_say_so() {
    let chain = sensor_chain(&Scenario::default()).unwrap();
    assert_eq!(chain.len(), 7);
    for e in &chain {
        assert_eq!(e.part_class, NOT_STATED, "{}", e.scenario_key);
        assert_eq!(e.source, NOT_STATED, "{}", e.scenario_key);
        let model = e.figures.text_of("model").unwrap();
        assert!(model.contains("ideal") || model.contains("true"), "{model}");
    }
    // An absolute optical encoder of 32 bits on the OAG: 1.4629 nrad.
    let mut s = Scenario::default();
    s.sensors.oag_resolver.bits = 32;
    s.sensors.oag_resolver.part_class = Some("absolute optical ring encoder".into());
    s.sensors.oag_rate = RateEstimatorParams::FilteredDifference { cutoff_hz: 50.0 };
    let chain = sensor_chain(&s).unwrap();
    let a = entry(&chain, "sensors.oag_resolver");
    assert_eq!(a.part_class, "absolute optical ring encoder");
    assert_eq!(a.source, NOT_STATED);
    assert!(close(num(a, "resolution_urad"), 1.462_918_079e-3, 1e-9));
    // One count per period: 360 / 2^32 deg over 1 ms.
    let r = entry(&chain, "sensors.oag_rate");
    assert!(close(
        num(r, "count_rate_deg_s"),
        360.0 / 4_294_967_296.0 / 1e-3,
        1e-12
    ));
    // Invalid settings fail as the experiment would.
    s.sensors.oag_resolver.bits = 33;
    let e = sensor_chain(&s).unwrap_err();
    assert!(
        e.to_string().starts_with("`sensors.oag_resolver.bits`"),
        "{e}"
    );
}

#[test]
fn figures_serialise_as_a_map_in_order() {
    let chain = sensor_chain(&default_platform().unwrap()).unwrap();
    let v = toml::Value::try_from(&chain[1]).unwrap();
    let figures = v["figures"].as_table().unwrap();
    assert_eq!(figures["bits"].as_float(), Some(16.0));
    assert_eq!(figures["model"].as_str(), chain[1].figures.text_of("model"));
    assert_eq!(v["scenario_key"].as_str(), Some("sensors.iag_resolver"));
    for key in ["signal", "part_class", "source"] {
        assert!(v[key].as_str().is_some_and(|t| !t.is_empty()), "{key}");
    }
    // Every figure is in the map, and the figures keep the order given.
    assert_eq!(figures.len(), chain[1].figures.0.len());
    let names: Vec<&str> = chain[1].figures.0.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names[0], "model");
    assert_eq!(
        &names[1..6],
        [
            "speed_ratio",
            "bits",
            "resolution_el_deg",
            "resolution_deg",
            "resolution_urad"
        ]
    );
}

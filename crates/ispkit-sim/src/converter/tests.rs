//! Tests of the tracking converter: its loop against closed forms, its
//! words against the part's resolution, the group against single converters.

use ispkit_core::math::RAD_PER_DEG;
use rand_distr::{Distribution, StandardNormal};

use super::tracking::{DETECTOR_SERIES_BOUND, ROUND_MAGIC_BOUND};
use super::*;
use crate::sensors::fixtures::sine_amplitude;
use ispkit_core::math::NormalEquations2;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The paper platform's integration substep.
const H: f64 = 1e-4;

fn params(n: u32, bits: u32) -> ConverterParams {
    ConverterParams {
        speed_ratio: n,
        bits,
        velocity_lsb: 0.0,
        ..ConverterParams::default()
    }
}

fn build(p: &ConverterParams) -> Converter {
    Converter::new(p.try_build("p.converter", H).unwrap())
}

/// Runs `c` on the mechanical angle `theta(t)` (rad) for `substeps`
/// substeps, calling `look(k, t_end, converter)` after each.
fn drive(
    c: &mut Converter,
    theta: impl Fn(f64) -> f64,
    substeps: usize,
    rng: &mut ChaCha8Rng,
    mut look: impl FnMut(usize, f64, &mut Converter),
) {
    for k in 0..substeps {
        let (t0, t1) = (k as f64 * H, (k + 1) as f64 * H);
        c.advance_drawing(theta(t0), theta(t1), rng);
        look(k, t1, c);
    }
}

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

#[test]
fn gains_follow_the_data_sheet_form() {
    // The defaults: AD2S1210 at 16 bits, Ka = 92.7e3 s^-2 and t1 = 8 ms,
    // whose velocity word has its -3 dB point at 23.7 Hz, damping 1.22.
    let c = ConverterParams::default().try_build("p", H).unwrap();
    let (kp, ki) = c.gains();
    assert!((ki / 92.7e3 - 1.0).abs() < 0.01, "Ka {ki}");
    assert!((kp / ki / 8e-3 - 1.0).abs() < 0.01, "t1 {}", kp / ki);
    // 67 kHz on substeps of 0.1 ms: 7 steps each, 70 kHz run.
    assert_eq!(c.steps_per_substep(), 7);
    assert!((c.update_hz() - 70_000.0).abs() < 1e-6);
}

#[test]
fn type_ii_velocity_error_to_a_constant_rate_is_zero() {
    for (bits, tol) in [(24, 1e-9), (16, 2e-4)] {
        let mut c = build(&params(1, bits));
        let rate = 200.0; // el. deg/s
        let (mut sum, mut n) = (0.0, 0);
        drive(
            &mut c,
            |t| rate * t * RAD_PER_DEG,
            40_000,
            &mut rng(1),
            |k, _, c| {
                if k >= 20_000 {
                    sum += c.velocity_word();
                    n += 1;
                }
            },
        );
        let err = sum / f64::from(n) - rate;
        assert!(err.abs() < tol * rate, "{bits} bits: velocity error {err}");
    }
}

#[test]
fn angle_lag_to_a_constant_acceleration_is_acceleration_over_ka() {
    let mut c = build(&params(1, 24));
    let (_, ka) = c.config().gains();
    let a = 20_000.0; // el. deg/s^2
    let lag_expected = a / ka; // 0.216 el. deg
    let mut lag = 0.0;
    drive(
        &mut c,
        |t| 0.5 * a * t * t * RAD_PER_DEG,
        10_000,
        &mut rng(2),
        |_, t, c| lag = 0.5 * a * t * t - c.counter(),
    );
    // After 1 s (14 time constants of the slowest pole), the lag is the
    // closed form within the discrete loop's O(T) terms plus one LSB of
    // 24 bits.
    assert!(
        (lag / lag_expected - 1.0).abs() < 2e-3,
        "lag {lag} vs a / Ka = {lag_expected}"
    );
}

/// Amplitude of the velocity word's response to a rate of amplitude 1
/// deg/s at `f` (Hz), relative to it: a least-squares fit over whole
/// periods after 0.5 s of settling.
fn velocity_gain(p: &ConverterParams, f: f64) -> f64 {
    let mut c = build(p);
    let w = 2.0 * std::f64::consts::PI * f;
    let amp = 1.0 / w; // el. deg, rate amplitude 1 deg/s
    let settle = (0.5 / H) as usize;
    let periods = (2.0 * f).ceil().max(4.0);
    let len = (periods / f / H).round() as usize;
    let mut fit = NormalEquations2::new();
    drive(
        &mut c,
        |t| amp * (w * t).sin() * RAD_PER_DEG,
        settle + len,
        &mut rng(3),
        |k, t, c| {
            if k >= settle {
                let (s, co) = (w * t).sin_cos();
                fit.add(s, co, c.velocity_word());
            }
        },
    );
    sine_amplitude(&fit)
}

#[test]
fn velocity_word_minus_3db_at_the_configured_bandwidth() {
    for (bw, zeta) in [(23.7, 1.22), (100.0, std::f64::consts::FRAC_1_SQRT_2)] {
        let p = ConverterParams {
            bandwidth_hz: bw,
            damping: zeta,
            ..params(1, 24)
        };
        let g = velocity_gain(&p, bw);
        // The loop runs at 70 kHz, wn T < 0.01: the discrete loop is
        // the continuous design within 0.5 %.
        assert!(
            (g - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.005,
            "bw {bw}: gain {g} at the bandwidth"
        );
        let wn = p.try_build("p", H).unwrap().natural_frequency();
        for f in [bw / 4.0, 2.0 * bw, 4.0 * bw] {
            let u = (2.0 * std::f64::consts::PI * f / wn).powi(2);
            let closed = 1.0 / ((1.0 - u).powi(2) + 4.0 * zeta * zeta * u).sqrt();
            let g = velocity_gain(&p, f);
            assert!((g / closed - 1.0).abs() < 0.01, "f {f}: {g} vs {closed}");
        }
    }
}

#[test]
fn angle_word_resolution_is_360_over_n_2_to_the_bits() {
    for (n, bits) in [(1, 16), (64, 16), (32, 12)] {
        let mut c = build(&params(n, bits));
        let lsb = 360.0 / (f64::from(n) * f64::from(1u32 << bits));
        assert!((c.config().mechanical_lsb() - lsb).abs() < 1e-18);
        // A slow ramp over 40 LSB: every word a multiple of the LSB, each
        // change of the word one LSB (up, or back at a transition: the
        // counter's one-bit jitter).
        let rate = 40.0 * lsb; // mech deg/s, over 1 s
        let th = |t: f64| 0.01 + rate * t * RAD_PER_DEG;
        c.preset(th(0.0), rate);
        let mut words: Vec<f64> = Vec::new();
        let mut r = rng(4);
        for k in 0..10_000 {
            let t = k as f64 * H;
            c.advance_drawing(th(t), th(t + H), &mut r);
            let y = c.angle_word(th(t + H), 0.0);
            let q = y / lsb;
            assert!((q - q.round()).abs() < 1e-6, "{n}X {bits} bits: {y}");
            if words.last().is_none_or(|w| (w - y).abs() > 0.5 * lsb) {
                words.push(y);
            }
        }
        let span = (words[words.len() - 1] - words[0]) / lsb;
        assert!(
            (span - 40.0).abs() <= 1.0,
            "{n}X {bits} bits: span {span} LSB"
        );
        for w in words.windows(2) {
            assert!(
                ((w[1] - w[0]).abs() / lsb - 1.0).abs() < 1e-6,
                "{n}X {bits} bits: step {}",
                w[1] - w[0]
            );
        }
    }
}

#[test]
fn multi_speed_angle_word_is_absolute() {
    // 64X: the electrical cycle is 5.625 deg; a mechanical angle of 100
    // deg reads 100 deg, not its place in the cycle.
    let mut c = build(&params(64, 16));
    let th = 100.0 * RAD_PER_DEG;
    c.preset(th, 0.0);
    c.advance(th, th, 0.0);
    let y = c.angle_word(th, 0.0);
    assert!((y - 100.0).abs() <= c.config().mechanical_lsb(), "{y}");
    // And wrapped into (-180, 180].
    let th = 200.0 * RAD_PER_DEG;
    c.preset(th, 0.0);
    let y = c.angle_word(th, 0.5);
    assert!((y + 159.5).abs() <= c.config().mechanical_lsb(), "{y}");
}

/// RMS of `word` over the substeps `k` that `keep` picks, `c` at rest on
/// `theta` (rad) for `substeps` substeps drawn from `seed`.
fn rest_rms(
    c: &mut Converter,
    theta: f64,
    substeps: usize,
    seed: u64,
    keep: impl Fn(usize) -> bool,
    word: impl Fn(&mut Converter) -> f64,
) -> f64 {
    let (mut s2, mut m) = (0.0, 0);
    drive(
        c,
        |_| theta,
        substeps,
        &mut rng(seed),
        |k, _, c| {
            if keep(k) {
                s2 += word(c).powi(2);
                m += 1;
            }
        },
    );
    (s2 / f64::from(m)).sqrt()
}

/// RMS of the velocity word (mech deg/s) at rest on 0.3 rad, front end
/// of `noise_lsb`, over 2 s after 0.5 s.
fn rest_velocity_rms(n: u32, noise_lsb: f64, seed: u64) -> f64 {
    let p = ConverterParams {
        noise_lsb,
        ..params(n, 16)
    };
    let mut c = build(&p);
    c.preset(0.3, 0.0);
    rest_rms(
        &mut c,
        0.3,
        25_000,
        seed,
        |k| k >= 5_000,
        |c| c.velocity_word(),
    )
}

#[test]
fn velocity_noise_falls_by_the_speed_ratio() {
    // The front end's noise is in electrical LSB: an nX resolver divides
    // the velocity noise by n in mechanical deg/s. Measured on different
    // draws at 20 LSB (where the noise, not the counter's place within an
    // LSB, sets it: at 1 to 3 LSB the measured rms moves by up to a factor
    // 2 with that place, measured), 3 %.
    let one = rest_velocity_rms(1, 20.0, 5);
    assert!(one > 0.0);
    for n in [32, 64] {
        let many = rest_velocity_rms(n, 20.0, 6);
        let ratio = one / many;
        assert!(
            (ratio / f64::from(n) - 1.0).abs() < 0.03,
            "{n}X: ratio {ratio}"
        );
    }
    // Closed form at 1X: white noise of variance sigma^2 at rate fs
    // (one-sided density 2 sigma^2 / fs) through the angle-to-velocity
    // response ki s / (s^2 + kp s + ki), whose squared gain integrates to
    // ki^2 / (4 kp) Hz: variance sigma^2 ki^2 / (2 kp fs). 3 %.
    let c = ConverterParams {
        noise_lsb: 20.0,
        ..params(1, 16)
    }
    .try_build("p", H)
    .unwrap();
    let (kp, ki) = c.gains();
    let sigma = 20.0 * c.lsb();
    let closed = sigma * (ki * ki / (2.0 * kp * c.update_hz())).sqrt();
    assert!((one / closed - 1.0).abs() < 0.03, "{one} vs {closed}");
}

#[test]
fn settled_angle_noise_matches_the_loop() {
    // 100 LSB at 24 bits: the word's own quantization (LSB / sqrt 12)
    // is 1 % of the filtered noise.
    let p = ConverterParams {
        noise_lsb: 100.0,
        ..params(1, 24)
    };
    let cfg = p.try_build("p", H).unwrap();
    let mut c = Converter::new(cfg);
    c.preset(0.0, 0.0);
    let rms = rest_rms(
        &mut c,
        0.0,
        105_000,
        7,
        |k| k >= 5_000 && k % 10 == 0,
        |c| c.angle_word(0.0, 0.0),
    );
    let expected = cfg.settled_angle_noise();
    assert!((rms / expected - 1.0).abs() < 0.03, "{rms} vs {expected}");
}

/// The default settings with one of them changed by `change`.
fn with(change: impl FnOnce(&mut ConverterParams)) -> ConverterParams {
    let mut p = ConverterParams::default();
    change(&mut p);
    p
}

#[test]
fn validation_names_the_key() {
    let cases: [(&str, ConverterParams); 9] = [
        ("speed_ratio", with(|p| p.speed_ratio = 0)),
        ("speed_ratio", with(|p| p.speed_ratio = 129)),
        ("bits", with(|p| p.bits = 7)),
        ("bandwidth_hz", with(|p| p.bandwidth_hz = -1.0)),
        ("damping", with(|p| p.damping = 0.1)),
        ("velocity_lsb", with(|p| p.velocity_lsb = f64::NAN)),
        ("max_rate", with(|p| p.max_rate = 0.0)),
        ("noise_lsb", with(|p| p.noise_lsb = -1.0)),
        ("update_hz", with(|p| p.update_hz = 1e9)),
    ];
    for (key, p) in cases {
        let e = p
            .try_build("sensors.iag_resolver.converter", H)
            .unwrap_err();
        let s = e.to_string();
        assert!(
            s.starts_with(&format!("`sensors.iag_resolver.converter.{key}`")),
            "{key}: {s}"
        );
    }
    // A 200 Hz loop stepped at 10 kHz: too coarse for the design.
    let e = ConverterParams {
        bandwidth_hz: 200.0,
        update_hz: 2000.0,
        ..Default::default()
    }
    .try_build("p", H)
    .unwrap_err();
    assert!(e.to_string().contains("use at least"), "{e}");
    let e = ConverterParams {
        bits: 30,
        ..Default::default()
    }
    .try_build("p", H)
    .unwrap_err();
    assert!(e.to_string().contains("[8, 24]"), "{e}");
}

#[test]
fn non_finite_inputs_never_make_a_non_finite_reading() {
    let p = ConverterParams {
        speed_ratio: 64,
        noise_lsb: 1.0,
        ..ConverterParams::default()
    };
    let mut c = build(&p);
    c.preset(0.01, 1.0);
    c.advance(0.01, 0.0101, 0.3);
    let (a, v) = (c.angle_word(0.0101, 0.0), c.velocity_word());
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        c.advance(bad, 0.0101, 0.0);
        c.advance(0.0101, bad, 0.0);
        c.advance(0.0101, 0.0101, bad);
        c.advance(1e308, 0.0101, 0.0); // overflows at 64X
        assert!(c.angle_word(bad, 0.0).is_finite());
        assert!(c.angle_word(1e308, 0.0).is_finite());
        assert!(c.velocity_word().is_finite());
    }
    // The state held: the words are those before.
    assert_eq!(c.velocity_word().to_bits(), v.to_bits());
    assert_eq!(c.angle_word(0.0101, 0.0).to_bits(), a.to_bits());
    c.preset(f64::NAN, 1.0);
    assert_eq!(c.velocity_word().to_bits(), v.to_bits());
}

/// A converter's state, bit for bit.
fn bits(c: &Converter) -> [u64; 3] {
    [c.phi.to_bits(), c.phi_q.to_bits(), c.v.to_bits()]
}

#[test]
fn a_group_gives_each_converter_the_bits_of_its_own_advance() {
    // Members of every kind: noisy 64X, noise-free 1X at 24 bits, a
    // 12-bit one, one at another internal rate (a different step count:
    // advanced on its own), one far from lock (the detector's `sin`),
    // one whose counter is beyond 2^51 LSB (the counter's `round`), and
    // non-finite inputs; groups of 1 to 37 (every lock-step width, the
    // capacity's flush and its remainder).
    let kinds = [
        ConverterParams {
            speed_ratio: 64,
            noise_lsb: 6.0,
            ..ConverterParams::default()
        },
        params(1, 24),
        ConverterParams {
            noise_lsb: 1.0,
            ..params(7, 12)
        },
        ConverterParams {
            update_hz: 40_000.0,
            ..params(3, 16)
        },
    ];
    let mut r = rng(11);
    for len in 1..=37usize {
        let mut alone: Vec<Converter> = (0..len)
            .map(|i| {
                let mut c = build(&kinds[i % kinds.len()]);
                let th = 0.1 * i as f64;
                match i % 5 {
                    // Far from lock: 0.2 rad of phase error at 1X.
                    3 => c.preset(th + 0.2, 0.0),
                    // Beyond 2^51 counts of 24 bits (4.8e10 el. deg).
                    4 if i % kinds.len() == 1 => c.preset(1e9, 0.0),
                    _ => c.preset(th, 30.0),
                }
                c
            })
            .collect();
        if len > 8 {
            // Member 8 (64X) starts 0.2 rad off its input: 12.8 el. rad of
            // phase error, far beyond the detector's series.
            let c = &alone[8];
            let err = (c.config().speed_ratio() * 0.8 / RAD_PER_DEG - c.counter()) * RAD_PER_DEG;
            assert!(err.abs() > 100.0 * DETECTOR_SERIES_BOUND, "{err}");
        }
        let mut grouped = alone.clone();
        for k in 0..40 {
            let inputs: Vec<[f64; 3]> = (0..len)
                .map(|i| {
                    let th = if i % 5 == 4 && i % kinds.len() == 1 {
                        1e9
                    } else {
                        0.1 * i as f64
                    };
                    let a = th + 1e-4 * k as f64;
                    let b = a + 1e-4;
                    let z: f64 = StandardNormal.sample(&mut r);
                    match (i + k) % 23 {
                        0 => [f64::NAN, b, z],
                        1 => [a, f64::INFINITY, z],
                        2 => [a, b, f64::NAN],
                        _ => [a, b, z],
                    }
                })
                .collect();
            for (c, [a, b, z]) in alone.iter_mut().zip(&inputs) {
                c.advance(*a, *b, *z);
            }
            let mut g = ConverterGroup::new();
            for (c, [a, b, z]) in grouped.iter_mut().zip(&inputs) {
                g.push(c, *a, *b, *z);
            }
            drop(g);
            for (i, (x, y)) in alone.iter().zip(&grouped).enumerate() {
                assert_eq!(bits(x), bits(y), "group of {len}, member {i}, substep {k}");
            }
        }
        // The big member stayed beyond 2^51 counts: the counter's
        // fallback ran in every step.
        if len > 9 {
            assert!(alone[9].counter() * alone[9].config().inv_lsb > ROUND_MAGIC_BOUND);
        }
    }
}

proptest! {
    #[test]
    fn readings_stay_finite_and_bounded(
        angles in proptest::collection::vec((any::<f64>(), any::<f64>(), any::<f64>()), 1..40),
        n in 1u32..=128,
        bits in 8u32..=24,
        seed in any::<u64>(),
    ) {
        let p = ConverterParams {
            speed_ratio: n,
            bits,
            noise_lsb: 2.0,
            ..ConverterParams::default()
        };
        let mut c = Converter::new(p.try_build("p", H).unwrap());
        let mut r = rng(seed);
        let vmax = p.max_rate / f64::from(n) + p.velocity_lsb;
        for (a, b, read) in angles {
            c.advance_drawing(a, b, &mut r);
            let y = c.angle_word(read, 0.0);
            prop_assert!(y.is_finite() && y > -180.0 && y <= 180.0, "{y}");
            let v = c.velocity_word();
            prop_assert!(v.is_finite() && v.abs() <= vmax, "{v}");
        }
    }
}

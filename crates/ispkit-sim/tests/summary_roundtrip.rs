//! Every summary `ispkit run` writes reads back: finite values bit for bit,
//! NaN as NaN and each infinity with its sign (issue 13, item 2).

use ispkit_sim::campaign::{CampaignResult, Shard};
use ispkit_sim::environment::EnvironmentDraw;
use ispkit_sim::experiment::{S0Statistics, SimResult};
use proptest::prelude::*;

/// Any `f64`, with NaN and both infinities drawn often.
fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(-0.0),
    ]
}

fn environment() -> impl Strategy<Value = EnvironmentDraw> {
    proptest::collection::vec(value(), 10).prop_map(|v| EnvironmentDraw {
        friction_scale: v[0],
        viscous_scale: v[1],
        ke_scale: v[2],
        inertia_scale: v[3],
        friction_drift: v[4],
        gyro_bias: v[5],
        turbulence_phase: v[6],
        gyro_scale: v[7],
        turbulence_scale: v[8],
        initial_angle: v[9],
    })
}

fn s0() -> impl Strategy<Value = Option<S0Statistics>> {
    proptest::option::of(
        proptest::collection::vec(value(), 5).prop_map(|v| S0Statistics {
            max: v[0],
            min: v[1],
            range: v[2],
            mean: v[3],
            normalized_std: v[4],
        }),
    )
}

fn experiment() -> impl Strategy<Value = SimResult> {
    (
        any::<u64>(),
        any::<u64>(),
        proptest::collection::vec(value(), 7),
        any::<usize>(),
        s0(),
        environment(),
    )
        .prop_map(|(index, seed, v, samples, s0, environment)| SimResult {
            index,
            seed,
            isolation_percent: v[0],
            rms_percent: v[1],
            max_residual_deg_s: v[2],
            max_turbulence_deg_s: v[3],
            settle_s: v[4],
            window_end_s: v[5],
            samples,
            saturated_fraction: v[6],
            s0,
            environment,
            diverged_at_s: (samples % 3 == 0).then_some(samples as f64 * 1e-3),
            diverged_state: (samples % 3 == 0).then(|| "w_payload = NaN".to_owned()),
            signals: None,
        })
}

fn campaign() -> impl Strategy<Value = CampaignResult> {
    (
        any::<u64>(),
        any::<u64>(),
        proptest::collection::vec(value(), 3),
        proptest::collection::vec(experiment(), 0..4),
    )
        .prop_map(|(base_seed, total, v, experiments)| CampaignResult {
            scenario: "round-trip".to_string(),
            base_seed,
            total_experiments: total,
            shard: Shard::WHOLE,
            isolation_percent: v[0],
            isolation_std: v[1],
            rms_percent: v[2],
            experiments,
            fingerprint: Some("0123456789abcdef".to_owned()),
            partial: None,
            recorded_every: None,
        })
}

/// The same value: bit for bit, or both NaN.
fn same(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a.to_bits() == b.to_bits()
}

/// Whether every named `f64` field of `a` and `b` is [`same`].
macro_rules! same_fields {
    ($a:expr, $b:expr; $($field:ident),+ $(,)?) => {
        $(same($a.$field, $b.$field))&&+
    };
}

fn same_environment(a: &EnvironmentDraw, b: &EnvironmentDraw) -> bool {
    same_fields!(
        a, b;
        friction_scale,
        viscous_scale,
        ke_scale,
        inertia_scale,
        friction_drift,
        gyro_bias,
        turbulence_phase,
        gyro_scale,
        turbulence_scale,
        initial_angle,
    )
}

fn same_experiment(a: &SimResult, b: &SimResult) -> bool {
    let s0 = match (&a.s0, &b.s0) {
        (None, None) => true,
        (Some(x), Some(y)) => same_fields!(x, y; max, min, range, mean, normalized_std),
        _ => false,
    };
    a.index == b.index
        && a.seed == b.seed
        && same_fields!(
            a, b;
            isolation_percent,
            rms_percent,
            max_residual_deg_s,
            max_turbulence_deg_s,
            settle_s,
            window_end_s,
        )
        && a.samples == b.samples
        && same(a.saturated_fraction, b.saturated_fraction)
        && s0
        && same_environment(&a.environment, &b.environment)
}

proptest! {
    #[test]
    fn campaign_summaries_with_nan_and_infinities_read_back(c in campaign()) {
        let text = serde_json::to_string_pretty(&c).expect("a summary serializes");
        let back: CampaignResult = serde_json::from_str(&text)
            .map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(&back.scenario, &c.scenario);
        prop_assert_eq!(back.base_seed, c.base_seed);
        prop_assert_eq!(back.total_experiments, c.total_experiments);
        prop_assert_eq!(back.shard, c.shard);
        prop_assert!(same(back.isolation_percent, c.isolation_percent));
        prop_assert!(same(back.isolation_std, c.isolation_std));
        prop_assert!(same(back.rms_percent, c.rms_percent));
        prop_assert_eq!(&back.fingerprint, &c.fingerprint);
        prop_assert_eq!(back.experiments.len(), c.experiments.len());
        for (x, y) in back.experiments.iter().zip(&c.experiments) {
            prop_assert!(same_experiment(x, y), "{:?}\nread back as\n{:?}", y, x);
        }
    }
}

/// The written form: NaN is `null` (as before), the infinities are strings
/// that keep their sign, finite numbers are numbers.
#[test]
fn non_finite_values_are_written_as_null_and_signed_strings() {
    let s = S0Statistics {
        max: f64::INFINITY,
        min: f64::NEG_INFINITY,
        range: f64::NAN,
        mean: 0.0,
        normalized_std: 1.5,
    };
    let text = serde_json::to_string(&s).expect("serializes");
    assert_eq!(
        text,
        r#"{"max":"inf","min":"-inf","range":null,"mean":0.0,"normalized_std":1.5}"#
    );
    let err = serde_json::from_str::<S0Statistics>(
        r#"{"max":"big","min":0,"range":0,"mean":0,"normalized_std":0}"#,
    )
    .expect_err("a word that is no number is refused");
    assert!(err.to_string().contains("\"big\""), "{err}");
}

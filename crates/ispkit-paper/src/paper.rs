//! The paper's figures, for the side-by-side tables, as the paper prints them.

/// Section II.A: RMSE of the velocity-loop model, deg/s.
pub const VELOCITY_LOOP_RMSE: f64 = 0.134;
/// Section II.A: the RMSE as a percentage of the input's amplitude.
pub const VELOCITY_LOOP_RMSE_PERCENT: f64 = 3.8;
/// Table I: a+, b+, a-, b-, RMSE (deg/s), b0, s0(0).
pub const TABLE1: [f64; 7] = [
    1.3672e-6, 0.9921, 3.6532e-7, 0.9734, 0.1532, 0.9827, 7.07e-7,
];
/// Section III.D: isolation of the tracking simulation, PA and RLS, %.
pub const TRACKING: [f64; 2] = [1.36, 1.53];
/// Section II.B: the PI average, %.
pub const PI: f64 = 23.01;
/// Section II.B: the PI + NFFCS average, %.
pub const PI_NFFCS: f64 = 13.40;
/// Table II.
pub const PA: [f64; 10] = [8.96, 9.35, 8.63, 9.84, 8.62, 9.04, 8.80, 8.10, 9.97, 9.80];
/// Table II's average, %.
pub const PA_MEAN: f64 = 9.11;
/// Table III.
pub const RLS: [f64; 10] = [
    9.81, 9.11, 10.06, 9.12, 9.52, 9.57, 10.48, 10.72, 8.56, 9.86,
];
/// Table III's average, %.
pub const RLS_MEAN: f64 = 9.68;
/// Section IV.F: s0 max, min, range, normalized std for PA.
pub const S0_PA: [f64; 4] = [0.048, -0.099, 0.147, 19.33];
/// Section IV.F: the same for RLS.
pub const S0_RLS: [f64; 4] = [0.0030, -0.0061, 0.0091, 0.92];
/// Section II.B: improvement of PI + NFFCS over PI, %.
pub const NFFCS_IMPROVEMENT: f64 = 41.76;
/// Section IV.F: improvements of PA and RLS over PI + NFFCS, %.
pub const MRAC_IMPROVEMENT: [f64; 2] = [32.01, 27.76];

/// The same figures as text, with the digits the paper prints (`13.40`, not
/// `13.4`; `1.3672e-6` for its `1.3672 x 10^-6`): what the side-by-side
/// tables show in the paper's column. Each reads back as its number above.
pub mod printed {
    /// [`VELOCITY_LOOP_RMSE`](super::VELOCITY_LOOP_RMSE).
    pub const VELOCITY_LOOP_RMSE: &str = "0.134";
    /// [`VELOCITY_LOOP_RMSE_PERCENT`](super::VELOCITY_LOOP_RMSE_PERCENT).
    pub const VELOCITY_LOOP_RMSE_PERCENT: &str = "3.8";
    /// [`TABLE1`](super::TABLE1).
    pub const TABLE1: [&str; 7] = [
        "1.3672e-6",
        "0.9921",
        "3.6532e-7",
        "0.9734",
        "0.1532",
        "0.9827",
        "7.07e-7",
    ];
    /// [`TRACKING`](super::TRACKING).
    pub const TRACKING: [&str; 2] = ["1.36", "1.53"];
    /// [`PI`](super::PI).
    pub const PI: &str = "23.01";
    /// [`PI_NFFCS`](super::PI_NFFCS).
    pub const PI_NFFCS: &str = "13.40";
    /// [`PA`](super::PA).
    pub const PA: [&str; 10] = [
        "8.96", "9.35", "8.63", "9.84", "8.62", "9.04", "8.80", "8.10", "9.97", "9.80",
    ];
    /// [`PA_MEAN`](super::PA_MEAN).
    pub const PA_MEAN: &str = "9.11";
    /// [`RLS`](super::RLS).
    pub const RLS: [&str; 10] = [
        "9.81", "9.11", "10.06", "9.12", "9.52", "9.57", "10.48", "10.72", "8.56", "9.86",
    ];
    /// [`RLS_MEAN`](super::RLS_MEAN).
    pub const RLS_MEAN: &str = "9.68";
    /// [`S0_PA`](super::S0_PA).
    pub const S0_PA: [&str; 4] = ["0.048", "-0.099", "0.147", "19.33"];
    /// [`S0_RLS`](super::S0_RLS).
    pub const S0_RLS: [&str; 4] = ["0.0030", "-0.0061", "0.0091", "0.92"];
    /// [`NFFCS_IMPROVEMENT`](super::NFFCS_IMPROVEMENT).
    pub const NFFCS_IMPROVEMENT: &str = "41.76";
    /// [`MRAC_IMPROVEMENT`](super::MRAC_IMPROVEMENT).
    pub const MRAC_IMPROVEMENT: [&str; 2] = ["32.01", "27.76"];
}

/// The printed text of a row's paper average (`paper_percent` of a
/// reproduction row is one of [`PI`], [`PI_NFFCS`], [`PA_MEAN`],
/// [`RLS_MEAN`]); any other value as Rust writes it.
pub fn printed_percent(value: f64) -> String {
    [
        (PI, printed::PI),
        (PI_NFFCS, printed::PI_NFFCS),
        (PA_MEAN, printed::PA_MEAN),
        (RLS_MEAN, printed::RLS_MEAN),
    ]
    .iter()
    .find(|(v, _)| v.to_bits() == value.to_bits())
    .map_or_else(|| format!("{value}"), |(_, t)| (*t).to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_averages_are_the_means_of_its_tables() {
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        assert!((mean(&PA) - PA_MEAN).abs() < 0.005);
        assert!((mean(&RLS) - RLS_MEAN).abs() < 0.005);
        // Table I: b0 = sqrt(b+ b-), s0(0) = sqrt(a+ a-), to the paper's digits.
        assert!(((TABLE1[1] * TABLE1[3]).sqrt() - TABLE1[5]).abs() < 1e-4);
        assert!(((TABLE1[0] * TABLE1[2]).sqrt() - TABLE1[6]).abs() < 1e-8);
        // Section IV.F: the improvements from the averages.
        let imp = |old: f64, new: f64| 100.0 * (1.0 - new / old);
        assert!((imp(PI, PI_NFFCS) - NFFCS_IMPROVEMENT).abs() < 0.01);
        assert!((imp(PI_NFFCS, PA_MEAN) - MRAC_IMPROVEMENT[0]).abs() < 0.01);
        assert!((imp(PI_NFFCS, RLS_MEAN) - MRAC_IMPROVEMENT[1]).abs() < 0.01);
    }

    /// Each printed text reads back as its number, bit for bit, and has
    /// the paper's digits (a trailing zero where the paper prints one).
    #[test]
    fn the_printed_figures_are_the_numbers_with_the_papers_digits() {
        let same = |text: &str, value: f64| {
            assert_eq!(text.parse::<f64>().ok(), Some(value), "{text}");
        };
        same(printed::VELOCITY_LOOP_RMSE, VELOCITY_LOOP_RMSE);
        same(
            printed::VELOCITY_LOOP_RMSE_PERCENT,
            VELOCITY_LOOP_RMSE_PERCENT,
        );
        same(printed::PI, PI);
        same(printed::PI_NFFCS, PI_NFFCS);
        same(printed::PA_MEAN, PA_MEAN);
        same(printed::RLS_MEAN, RLS_MEAN);
        same(printed::NFFCS_IMPROVEMENT, NFFCS_IMPROVEMENT);
        let arrays: [(&[&str], &[f64]); 7] = [
            (&printed::TABLE1, &TABLE1),
            (&printed::TRACKING, &TRACKING),
            (&printed::PA, &PA),
            (&printed::RLS, &RLS),
            (&printed::S0_PA, &S0_PA),
            (&printed::S0_RLS, &S0_RLS),
            (&printed::MRAC_IMPROVEMENT, &MRAC_IMPROVEMENT),
        ];
        for (texts, values) in arrays {
            assert_eq!(texts.len(), values.len());
            for (t, v) in texts.iter().zip(values) {
                same(t, *v);
            }
        }
        // The digits as the paper's text has them (Sections II.B, IV.F).
        assert_eq!(printed::PI_NFFCS, "13.40");
        assert_eq!(printed::S0_RLS[0], "0.0030");
        assert_eq!(printed::PA[6], "8.80");
        assert_eq!(printed_percent(PI), "23.01");
        assert_eq!(printed_percent(PI_NFFCS), "13.40");
        assert_eq!(printed_percent(PA_MEAN), "9.11");
        assert_eq!(printed_percent(RLS_MEAN), "9.68");
        assert_eq!(printed_percent(12.5), "12.5");
    }
}

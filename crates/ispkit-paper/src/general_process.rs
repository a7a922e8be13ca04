//! Step 3 (Section IV.C, Table I): the general controlled process
//! PI + NFFCS + plant, identified with Eq. (19), split by direction, at the MRAC's
//! period, as the paper did: the signal of Eq. (20) into the PI + NFFCS loop
//! on a still carrier, the GA minimising the model's RMSE within `a` in
//! `[0, 1)`, `b` in `(0, 2]`. The paper does not say whether its error is
//! one-step or simulated; the procedure fits the simulated (output) error,
//! and shows the one-step least-squares fit of the same record beside it.
//!
//! `b0 = sqrt(b+ b-)` and `s0(0) = sqrt(a+ a-)` (Eqs. (5)-(6)). When the two
//! directions' estimates disagree in sign (`a+ a- < 0`, possible for the
//! one-step fit, whose `a` is unbounded) no geometric mean describes both:
//! the pooled fit's value (one model of all samples) is used, and the
//! result says so ([`Table1Fit::s0_rule`]).

use std::collections::BTreeMap;
use std::path::Path;

use ispkit_core::controller::Mode;
use ispkit_ident::first_order::{
    Class, Combination, FirstOrderData, FirstOrderFit, SimulationFitSettings, Split,
    fit_ga_simulation, fit_least_squares,
};
use ispkit_ident::optimize::Budget;
use ispkit_sim::experiment::{Experiment, SimResult};
use ispkit_sim::scenario::Scenario;
use serde::Serialize;

use crate::plan::identification_scenario;
use crate::velocity_loop::recorded;
use crate::{PaperError, Plan, Progress};

/// The estimates of one fit of Eq. (19), split by direction, and the MRAC's
/// parameters that Eqs. (5)-(6) make of them: the rows of Table I.
#[derive(Debug, Clone, Serialize)]
pub struct Eq19Estimates {
    /// a+.
    pub a_pos: f64,
    /// b+.
    pub b_pos: f64,
    /// a-.
    pub a_neg: f64,
    /// b-.
    pub b_neg: f64,
    /// RMSE of the fit's own objective, deg/s.
    pub rmse: f64,
    /// b0 = sqrt(b+ b-).
    pub b0: f64,
    /// s0(0) = sqrt(a+ a-).
    pub s0: f64,
    /// 95 % interval of each estimate (`a_pos`, `b_pos`, `a_neg`, `b_neg`,
    /// `b0`, `s0`).
    pub ci95: BTreeMap<String, [f64; 2]>,
}

impl Eq19Estimates {
    /// Table I's rows in the paper's order: each estimate's key (its name in
    /// `ci95` and in a fit's `at_bounds`; empty for the RMSE, which has
    /// neither) and its value.
    pub fn rows(&self) -> [(&'static str, f64); 7] {
        [
            ("a_pos", self.a_pos),
            ("b_pos", self.b_pos),
            ("a_neg", self.a_neg),
            ("b_neg", self.b_neg),
            ("", self.rmse),
            ("b0", self.b0),
            ("s0", self.s0),
        ]
    }
}

/// One fit of Eq. (19), as Table I prints it.
#[derive(Debug, Clone, Serialize)]
pub struct Table1Fit {
    /// Objective: `simulation` (output error) or `one-step`.
    pub objective: String,
    /// Solver: `ga` (+ Nelder-Mead polish) or `least-squares`.
    pub solver: String,
    /// The estimates, with the RMSE of the fit's own objective (deg/s).
    #[serde(flatten)]
    pub estimates: Eq19Estimates,
    /// How the intervals were computed.
    pub ci_method: String,
    /// Estimates on a bound of the search (`a_pos`, ...).
    pub at_bounds: Vec<String>,
    /// How b0 and s0(0) were obtained (the geometric means, or the pooled
    /// fit when the directions disagree in sign, and why).
    pub s0_rule: String,
    /// The fit's warnings.
    pub warnings: Vec<String>,
}

impl Table1Fit {
    /// Whether the estimate of `key` (a key of [`Eq19Estimates::rows`]) lies
    /// on a bound of the search.
    pub fn on_bound(&self, key: &str) -> bool {
        self.at_bounds.iter().any(|x| x == key)
    }

    fn of(f: &FirstOrderFit) -> Table1Fit {
        let class = |c: Class| f.class(c).map_or((f64::NAN, f64::NAN), |x| (x.a, x.b));
        let ((a_pos, b_pos), (a_neg, b_neg)) = (class(Class::Pos), class(Class::Neg));
        let ci95 = f
            .report
            .ci95
            .iter()
            .map(|(n, ci)| (n.clone(), *ci))
            .collect();
        let at_bounds = f
            .report
            .warnings
            .iter()
            .filter(|w| w.contains("on its bound"))
            .filter_map(|w| w.split('`').nth(1).map(str::to_owned))
            .collect();
        let rule = |from: Combination, what: &str, sym: &str| match from {
            Combination::GeometricMean => format!("{what} = sqrt({sym}+ {sym}-)"),
            Combination::PooledFallback => format!(
                "{sym}+ and {sym}- differ in sign, so no geometric mean describes both directions: {what} is the pooled (unsplit) fit's {sym}"
            ),
        };
        Table1Fit {
            objective: f.report.objective.clone(),
            solver: f
                .report
                .stages
                .iter()
                .map(|s| s.solver.clone())
                .collect::<Vec<_>>()
                .join(" + "),
            estimates: Eq19Estimates {
                a_pos,
                b_pos,
                a_neg,
                b_neg,
                rmse: f.rmse,
                b0: f.b0,
                s0: f.s0,
                ci95,
            },
            ci_method: f.report.ci_method.clone(),
            at_bounds,
            s0_rule: format!(
                "{}; {}",
                rule(f.b0_from, "b0", "b"),
                rule(f.s0_from, "s0(0)", "a")
            ),
            warnings: f.report.warnings.clone(),
        }
    }
}

/// Step 3's result: Table I.
#[derive(Debug, Clone, Serialize)]
pub struct Table1 {
    /// The paper's procedure's estimates (GA, output error): the values the
    /// MRAC rows use.
    #[serde(flatten)]
    pub estimates: Eq19Estimates,
    /// The MRAC's period at which Eq. (19) was identified, ms (the
    /// scenario's `controller.mrac_divider` periods of the velocity loop).
    pub mrac_period_ms: f64,
    /// The paper's procedure in full.
    pub simulation_ga: Table1Fit,
    /// The one-step least-squares fit of the same record, beside it.
    pub one_step: Table1Fit,
}

/// The record of step 3 at the MRAC's period: `w2` as the MRAC loop sees it
/// (`w2_hat + w2a_hat`, the resolvers' relative rate) and the command `u`.
pub fn eq19_data(run: &SimResult, divider: usize) -> Result<FirstOrderData, PaperError> {
    let sig = recorded(run)?;
    let w2: Vec<f64> = sig
        .column("w2_hat")?
        .iter()
        .zip(sig.column("w2a_hat")?)
        .map(|(a, b)| a + b)
        .step_by(divider.max(1))
        .collect();
    let u: Vec<f64> = sig
        .column("u")?
        .iter()
        .step_by(divider.max(1))
        .copied()
        .collect();
    Ok(FirstOrderData::new(w2, u, None)?)
}

/// Step 3: the identification run of PI + NFFCS + plant and Table I; also
/// returns the two fits and the run.
pub fn identify_general_process(
    platform: &Scenario,
    base: &Path,
    plan: &Plan,
    progress: &mut dyn Progress,
) -> Result<(Table1, [FirstOrderFit; 2], SimResult), PaperError> {
    let id = identification_scenario(platform, plan, Mode::PiNffcs);
    let run = Experiment::new(&id, base)?.run(0, true);
    let divider = platform.controller.mrac_divider.max(1) as usize;
    let data = eq19_data(&run, divider)?;
    let settings = SimulationFitSettings {
        budget: Budget::iterations(plan.eq19_generations),
        // Clusters of half a second (the record's fastest component is 2 s).
        cluster: ((0.5 / (platform.timing.ts * divider as f64)).round() as usize).max(10),
        ..SimulationFitSettings::default()
    };
    let ga = fit_ga_simulation(&data, Split::Direction, &settings)?;
    let ls = fit_least_squares(&data, Split::Direction)?;
    progress.detail(&format!(
        "Eq. (19) at {divider} period(s): GA output error b0 {:.4} s0 {:.4e} (RMSE {:.4}); one-step b0 {:.4} s0 {:.4} (RMSE {:.4})",
        ga.b0, ga.s0, ga.rmse, ls.b0, ls.s0, ls.rmse
    ));
    let simulation_ga = Table1Fit::of(&ga);
    let one_step = Table1Fit::of(&ls);
    let table = Table1 {
        estimates: simulation_ga.estimates.clone(),
        mrac_period_ms: divider as f64 * platform.timing.ts * 1e3,
        simulation_ga,
        one_step,
    };
    Ok((table, [ga, ls], run))
}

//! What-ifs: one change to the platform, applied to every row and reported
//! for every row (never to the MRAC rows alone).

use std::path::Path;

use ispkit_sim::scenario::Scenario;
use ispkit_sim::sensors::{RateEstimatorParams, ResolverParams};
use serde::Serialize;

use crate::general_process::identify_general_process;
use crate::plan::{campaign, controller_scenarios};
use crate::{PaperError, Plan, Progress};

/// A change to the platform.
#[derive(Debug, Clone, PartialEq)]
pub enum Change {
    /// Exact resolvers on every gimbal and exact relative rates (what a
    /// perfect angle and rate measurement gives).
    IdealResolvers,
    /// The MRAC at `n` velocity-loop periods (a sensitivity case; Table I
    /// re-identified at that period).
    MracDivider(u32),
    /// Another sensor chain on every gimbal, named, with the observer
    /// filters designed for it.
    SensorChain {
        /// What the chain is.
        name: String,
        /// The chain (its `[sensors]` and observer filters).
        chain: Box<crate::chain::Chain>,
    },
}

impl Change {
    /// What the change is, in words.
    pub fn describe(&self, platform: &Scenario) -> String {
        match self {
            Change::IdealResolvers => {
                "exact resolvers and relative rates on every gimbal: a what-if, not a prediction"
                    .into()
            }
            Change::SensorChain { name, .. } => format!("the sensor chain {name} on every row"),
            Change::MracDivider(n) => format!(
                "the MRAC at {} ms instead of the velocity loop's {} ms: a sensitivity case",
                f64::from(*n) * platform.timing.ts * 1e3,
                platform.timing.ts * 1e3
            ),
        }
    }

    /// The platform with the change.
    pub fn apply(&self, platform: &Scenario) -> Scenario {
        let mut s = platform.clone();
        match self {
            Change::IdealResolvers => {
                for r in [
                    &mut s.sensors.iag_resolver,
                    &mut s.sensors.oag_resolver,
                    &mut s.sensors.ieg_resolver,
                    &mut s.sensors.oeg_resolver,
                ] {
                    *r = ResolverParams::default();
                }
                s.sensors.iag_rate = RateEstimatorParams::Ideal;
                s.sensors.oag_rate = RateEstimatorParams::Ideal;
            }
            Change::MracDivider(n) => s.controller.mrac_divider = *n,
            Change::SensorChain { chain, .. } => s = chain.apply(&s),
        }
        s
    }
}

/// The four rows' mean isolation, %.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct RowIsolation {
    /// PI.
    pub pi: f64,
    /// PI + NFFCS.
    pub pi_nffcs: f64,
    /// PA-MRAC.
    pub pa_mrac: f64,
    /// RLS-MRAC.
    pub rls_mrac: f64,
}

/// One what-if's result.
#[derive(Debug, Clone, Serialize)]
pub struct WhatIf {
    /// What was changed.
    pub change: String,
    /// The four rows with the change.
    pub rows: RowIsolation,
    /// Table I's b0 and s0(0) re-identified with the change.
    pub b0: f64,
    /// s0(0).
    pub s0: f64,
}

/// Runs the four rows on `platform` changed by `change` (its compensator
/// kept: the NFFCS of step 2), Table I re-identified on the changed
/// platform for the MRAC rows.
pub fn what_if(
    platform: &Scenario,
    base: &Path,
    plan: &Plan,
    change: &Change,
    progress: &mut dyn Progress,
) -> Result<WhatIf, PaperError> {
    let s = change.apply(platform);
    let (t1, _, _) = identify_general_process(&s, base, plan, progress)?;
    let rows = controller_scenarios(&s, plan, t1.estimates.b0, t1.estimates.s0);
    let mut iso = [f64::NAN; 4];
    for (i, r) in rows.iter().enumerate() {
        iso[i] = campaign(r, base, plan.experiments, plan.threads, false)?.isolation_percent;
    }
    Ok(WhatIf {
        change: change.describe(platform),
        rows: RowIsolation {
            pi: iso[0],
            pi_nffcs: iso[1],
            pa_mrac: iso[2],
            rls_mrac: iso[3],
        },
        b0: t1.estimates.b0,
        s0: t1.estimates.s0,
    })
}

//! `ispkit calibrate`: re-derives the two calibrated values of the default
//! platform from the two figures they are calibrated on.
//!
//! The paper's plant is not published; `scenarios/paper-platform.toml` is
//! physically plausible and calibrated on exactly two of the paper's
//! figures, the PI row (23.01 %) and the PI + NFFCS row (13.40 %), each the
//! mean of ten experiments. The two calibrated values are the velocity
//! loop's proportional gain `kp` (with `ki = 40 kp`) and a common friction
//! level (a factor on every Coulomb and static level and half-plane bias of
//! the true friction curve). For a candidate pair the command runs the PI
//! campaign, identifies the velocity loop exactly as `ispkit reproduce` does
//! (Section II.A: Eq. (20) through the PI loop, the 24-parameter fit),
//! builds the NFFCS from that fit and runs the PI + NFFCS campaign; Broyden's
//! method on the logarithms of the two factors drives both rows to their
//! targets. `--write` puts the result into the scenario file (keeping its
//! comments) and writes the compensator's model file beside it.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use ispkit_core::controller::Mode;
use ispkit_core::friction::{ImprovedStribeckParams, StribeckParams};
use ispkit_sim::plant::FrictionTruthParams;
use ispkit_sim::scenario::{CompensatorParams, Scenario};
use serde::Serialize;

use crate::exit::BadInput;
use crate::reproduce::{self, Plan, campaign, with_mode};

/// Arguments of `ispkit calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// The platform to calibrate.
    #[arg(default_value = "scenarios/paper-platform.toml")]
    scenario: PathBuf,
    /// Target of the PI row, % (Section II.B).
    #[arg(long, default_value_t = reproduce::paper::PI)]
    pi: f64,
    /// Target of the PI + NFFCS row, % (Section II.B).
    #[arg(long, default_value_t = reproduce::paper::PI_NFFCS)]
    pi_nffcs: f64,
    /// Stop when both rows are within this many points of their targets.
    #[arg(long, default_value_t = 0.25)]
    tolerance: f64,
    /// Most evaluations of the two rows (each runs two campaigns and one fit).
    #[arg(long, default_value_t = 12)]
    max_evaluations: usize,
    /// Write the calibrated values into the scenario file (comments kept) and
    /// the identified compensator model into the file its `[compensator]` names.
    #[arg(long)]
    write: bool,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Print the result as JSON on standard output.
    #[arg(long)]
    json: bool,
}

/// One evaluation of the two rows.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    /// `kp`, V/(deg/s).
    pub kp: f64,
    /// Friction level relative to the scenario file's curve.
    pub friction_level: f64,
    /// Mean isolation of the PI row, %.
    pub pi_percent: f64,
    /// Mean isolation of the PI + NFFCS row, %.
    pub pi_nffcs_percent: f64,
    /// RMSE of the velocity-loop fit, deg/s.
    pub fit_rmse_deg_s: f64,
}

/// What `calibrate` found.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    /// Targets: PI, PI + NFFCS, %.
    pub targets: [f64; 2],
    /// Every evaluation, in order; the last is the result.
    pub evaluations: Vec<Evaluation>,
    /// Whether both rows are within the tolerance.
    pub converged: bool,
    /// Wall time, s.
    pub seconds: f64,
}

/// Scales every Coulomb and static level and both biases by `f`.
fn scale_curve(c: &ImprovedStribeckParams, f: f64) -> ImprovedStribeckParams {
    let s = |p: &StribeckParams| StribeckParams {
        coulomb: p.coulomb * f,
        static_friction: p.static_friction * f,
        ..*p
    };
    ImprovedStribeckParams {
        pos_left: s(&c.pos_left),
        pos_right: s(&c.pos_right),
        neg_left: s(&c.neg_left),
        neg_right: s(&c.neg_right),
        bias_left: c.bias_left * f,
        bias_right: c.bias_right * f,
    }
}

/// The platform with `kp` (and `ki = ratio kp`) and the friction level `f`.
fn candidate(base: &Scenario, kp: f64, ratio: f64, f: f64) -> Scenario {
    let mut s = base.clone();
    s.controller.pi.kp = kp;
    s.controller.pi.ki = ratio * kp;
    s.plant.friction = match &base.plant.friction {
        FrictionTruthParams::Static { curve } => FrictionTruthParams::Static {
            curve: scale_curve(curve, f),
        },
        FrictionTruthParams::LuGre { curve, bristles } => FrictionTruthParams::LuGre {
            curve: scale_curve(curve, f),
            bristles: *bristles,
        },
    };
    s
}

/// Runs the two rows at one candidate; returns the evaluation and the
/// compensator's model file.
fn evaluate(
    s: &Scenario,
    dir: &Path,
    plan: &Plan,
    threads: Option<usize>,
    f: f64,
) -> anyhow::Result<(Evaluation, ispkit_sim::model::ModelFile)> {
    let pi_s = with_mode(s, "pi", Mode::Pi);
    let pi = campaign(&pi_s, dir, plan.experiments, threads, false)?;
    let (fit, report, _) = reproduce::identify_velocity_loop(s, dir, plan)?;
    let model = fit.model.as_ref().context("the fit gives a model")?;
    let file = reproduce::model_file(model, report.rmse_deg_s);
    let mut nffcs_s = with_mode(s, "pi-nffcs", Mode::PiNffcs);
    nffcs_s.compensator = CompensatorParams::Curve(file.friction);
    let nffcs = campaign(&nffcs_s, dir, plan.experiments, threads, false)?;
    Ok((
        Evaluation {
            kp: s.controller.pi.kp,
            friction_level: f,
            pi_percent: pi.isolation_percent,
            pi_nffcs_percent: nffcs.isolation_percent,
            fit_rmse_deg_s: report.rmse_deg_s,
        },
        file,
    ))
}

/// Solves `2 x 2` `J d = -r`; `None` if `J` is singular.
fn solve2(j: [[f64; 2]; 2], r: [f64; 2]) -> Option<[f64; 2]> {
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    if !det.is_finite() || det.abs() < 1e-12 {
        return None;
    }
    Some([
        -(r[0] * j[1][1] - r[1] * j[0][1]) / det,
        -(j[0][0] * r[1] - j[1][0] * r[0]) / det,
    ])
}

/// Runs `ispkit calibrate`.
pub fn run(a: &CalibrateArgs) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let base = Scenario::read(&a.scenario).map_err(BadInput::new)?;
    crate::verbose!("read {}", a.scenario.display());
    let dir = a.scenario.parent().unwrap_or(Path::new(".")).to_path_buf();
    if !(a.pi > 0.0 && a.pi_nffcs > 0.0 && a.tolerance > 0.0) {
        return Err(BadInput::new("--pi, --pi-nffcs and --tolerance must be positive").into());
    }
    let plan = Plan::full(&base);
    let kp0 = base.controller.pi.kp;
    let ratio = base.controller.pi.ki / kp0;
    if !(kp0 > 0.0 && ratio.is_finite() && ratio > 0.0) {
        return Err(BadInput::new(format!(
            "{}: controller.pi.kp and ki must be positive to calibrate",
            a.scenario.display()
        ))
        .into());
    }
    let targets = [a.pi, a.pi_nffcs];
    let say = |m: &str| {
        if !crate::progress::quiet() && !a.json {
            eprintln!("{m}");
        }
    };
    // x = (ln kp, ln friction level); r(x) = rows - targets.
    let mut evals: Vec<Evaluation> = Vec::new();
    let mut files = Vec::new();
    let mut at = |x: [f64; 2], evals: &mut Vec<Evaluation>| -> anyhow::Result<[f64; 2]> {
        let (kp, f) = (x[0].exp(), x[1].exp());
        let s = candidate(&base, kp, ratio, f);
        let (e, file) = evaluate(&s, &dir, &plan, a.threads, f)?;
        say(&format!(
            "kp {:.4} V/(deg/s), friction level {:.4}: PI {:.2} %, PI+NFFCS {:.2} % (fit RMSE {:.4} deg/s)",
            e.kp, e.friction_level, e.pi_percent, e.pi_nffcs_percent, e.fit_rmse_deg_s
        ));
        let r = [e.pi_percent - targets[0], e.pi_nffcs_percent - targets[1]];
        evals.push(e);
        files.push(file);
        if r.iter().all(|v| v.is_finite()) {
            Ok(r)
        } else {
            Err(anyhow::anyhow!(
                "a row's isolation is not finite at kp {kp}, level {f}"
            ))
        }
    };
    let within = |r: &[f64; 2]| r.iter().all(|v| v.abs() <= a.tolerance);
    let mut x = [kp0.ln(), 0.0];
    let mut r = at(x, &mut evals)?;
    let mut converged = within(&r);
    if !converged && evals.len() < a.max_evaluations {
        // The initial Jacobian by forward differences (10 % in each factor).
        let h = 0.1;
        let mut jac = [[0.0; 2]; 2];
        for i in 0..2 {
            let mut xi = x;
            xi[i] += h;
            let ri = at(xi, &mut evals)?;
            for k in 0..2 {
                jac[k][i] = (ri[k] - r[k]) / h;
            }
        }
        while !converged && evals.len() < a.max_evaluations {
            let Some(mut d) = solve2(jac, r) else {
                anyhow::bail!(
                    "the two rows do not depend independently on kp and the friction level here"
                );
            };
            // At most a factor e^0.5 per step in either value.
            let big = d[0].abs().max(d[1].abs());
            if big > 0.5 {
                d = [d[0] * 0.5 / big, d[1] * 0.5 / big];
            }
            let xn = [x[0] + d[0], x[1] + d[1]];
            let rn = at(xn, &mut evals)?;
            // Broyden's update: J += (dr - J d) d^T / (d^T d).
            let dr = [rn[0] - r[0], rn[1] - r[1]];
            let dd = d[0] * d[0] + d[1] * d[1];
            for k in 0..2 {
                let jd = jac[k][0] * d[0] + jac[k][1] * d[1];
                for i in 0..2 {
                    jac[k][i] += (dr[k] - jd) * d[i] / dd;
                }
            }
            x = xn;
            r = rn;
            converged = within(&r);
        }
    }
    let result = Calibration {
        targets,
        converged,
        evaluations: evals.clone(),
        seconds: started.elapsed().as_secs_f64(),
    };
    let last = evals.last().context("no evaluation was made")?;
    if a.write {
        write_scenario(&a.scenario, &base, last.kp, ratio, last.friction_level)?;
        if let (CompensatorParams::File(file), Some(model)) = (&base.compensator, files.last()) {
            let path = dir.join(file);
            model.write(&path)?;
            say(&format!("wrote {}", path.display()));
        }
        say(&format!("wrote {}", a.scenario.display()));
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&result)?);
    } else {
        println!(
            "{} after {} evaluations ({:.0} s): kp = {:.6} V/(deg/s), ki = {:.6} V/deg, friction level x{:.6}",
            if converged {
                "calibrated"
            } else {
                "NOT converged"
            },
            evals.len(),
            result.seconds,
            last.kp,
            ratio * last.kp,
            last.friction_level
        );
        println!(
            "  PI {:.2} % (target {:.2}), PI+NFFCS {:.2} % (target {:.2})",
            last.pi_percent, targets[0], last.pi_nffcs_percent, targets[1]
        );
    }
    if converged {
        Ok(())
    } else {
        Err(anyhow::anyhow!(
            "calibration did not converge within {} evaluations",
            a.max_evaluations
        ))
    }
}

/// Writes `kp`, `ki` and the scaled friction curve into the scenario file,
/// keeping its layout and comments.
fn write_scenario(path: &Path, base: &Scenario, kp: f64, ratio: f64, f: f64) -> anyhow::Result<()> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut doc: toml_edit::DocumentMut = text
        .parse()
        .with_context(|| format!("parsing {}", path.display()))?;
    let round = |v: f64| (v * 1e6).round() / 1e6;
    let set = |doc: &mut toml_edit::DocumentMut, keys: &[&str], v: f64| -> anyhow::Result<()> {
        let mut item = doc.as_item_mut();
        for k in keys {
            item = item
                .get_mut(k)
                .with_context(|| format!("{}: no key {}", path.display(), keys.join(".")))?;
        }
        let decor = item.as_value().map(|v| v.decor().clone());
        *item = toml_edit::value(v);
        if let (Some(d), Some(value)) = (decor, item.as_value_mut()) {
            *value.decor_mut() = d;
        }
        Ok(())
    };
    set(&mut doc, &["controller", "pi", "kp"], round(kp))?;
    set(&mut doc, &["controller", "pi", "ki"], round(ratio * kp))?;
    let curve = base.plant.friction.curve();
    for (name, p) in [
        ("pos_left", &curve.pos_left),
        ("pos_right", &curve.pos_right),
        ("neg_left", &curve.neg_left),
        ("neg_right", &curve.neg_right),
    ] {
        set(
            &mut doc,
            &["plant", "friction", "curve", name, "coulomb"],
            round(p.coulomb * f),
        )?;
        set(
            &mut doc,
            &["plant", "friction", "curve", name, "static"],
            round(p.static_friction * f),
        )?;
    }
    set(
        &mut doc,
        &["plant", "friction", "curve", "bias_left"],
        round(curve.bias_left * f),
    )?;
    set(
        &mut doc,
        &["plant", "friction", "curve", "bias_right"],
        round(curve.bias_right * f),
    )?;
    std::fs::write(path, doc.to_string()).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solve2_matches_a_hand_solved_system() {
        // [2 1; 1 3] d = -[3, 5]  ->  d = [-0.8, -1.4]
        let d = solve2([[2.0, 1.0], [1.0, 3.0]], [3.0, 5.0]).unwrap();
        assert!(
            (d[0] + 0.8).abs() < 1e-12 && (d[1] + 1.4).abs() < 1e-12,
            "{d:?}"
        );
        assert!(solve2([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0]).is_none());
    }

    #[test]
    fn the_friction_level_scales_levels_and_biases_only() {
        let c = ImprovedStribeckParams {
            bias_left: -0.004,
            bias_right: 0.002,
            ..ImprovedStribeckParams::uniform(StribeckParams::default())
        };
        let s = scale_curve(&c, 1.5);
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        assert!(same(s.pos_left.coulomb, 1.5 * c.pos_left.coulomb));
        assert!(same(
            s.neg_right.static_friction,
            1.5 * c.neg_right.static_friction
        ));
        assert!(same(s.pos_right.viscous, c.pos_right.viscous));
        assert!(same(
            s.neg_left.stribeck_velocity,
            c.neg_left.stribeck_velocity
        ));
        assert!(same(s.neg_left.exponent, c.neg_left.exponent));
        assert!(same(s.bias_left, 1.5 * -0.004));
        assert!(same(s.bias_right, 1.5 * 0.002));
    }
}

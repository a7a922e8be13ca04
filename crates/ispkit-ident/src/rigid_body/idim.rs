//! The inverse dynamic identification model with least squares (IDIM-LS),
//! the reference method of rigid-body and robot identification:
//!
//! ```text
//! u(k) = J a(k) + Tf(w(k)) + offset,   k at the middle of each period
//! ```
//!
//! 1. **Derivatives.** The measured position (or rate) is low-passed without
//!    phase (second-order Butterworth forward and backward,
//!    [`crate::conditioning::zero_phase_lowpass`]) at the cut-off `fc`, and
//!    differentiated by central differences; the rate `w` and acceleration
//!    `a` are taken at the middle of each period, where the held torque acts.
//! 2. **Parallel decimation.** The torque and every regressor column (`a`,
//!    `sgn w`, `w`, `1`, ...) are averaged over blocks of `nd` periods, one
//!    row per block: a linear filter applied to both sides alike, so the
//!    equation stays exact, and the rows are close to independent. A block
//!    is left out if any of its periods is near rest (`|w|` in the dead
//!    band, widened by the derivative filter's reach `1/fc` either side:
//!    there the friction is whatever holds the axis, not `Tc sgn w`) or
//!    within three reaches of either end of the record (filter edges).
//! 3. **Least squares** (QR, [`crate::least_squares::least_squares`]) over
//!    the rows, standard errors from the residual variance
//!    `σ² = SSR / (m - p)`, `σ² (XᵀX)⁻¹`, 95 % intervals with Student's
//!    `t(m - p)`.
//!
//! The figure of merit is the relative error of the torque,
//! `100 ||u - û|| / ||u||` % over the rows ([`IdimFit::relative_error`]).
//!
//! Defaults, from the sample rate `fs = 1/ts` and the record's bandwidth
//! `fb` (the RMS frequency of the motion: `std(w) / (2π std(q))` for a
//! position record, `std(a) / (2π std(w))` for a rate record, the signals
//! low-passed at `fs/10` first): `fc = 40 fb`, at most `fs/10` (and at
//! least `2 fb`); `nd = ceil(fs / (2 fc))`, the samples per half period of
//! the cut-off, over which the filtered noise decorrelates; the dead band
//! `max(3 σ_w, 0.02 max|w|)` (`σ_w` the noise level of the filtered rate,
//! [`crate::conditioning::noise_std`]).
//!
//! On simulated closed-loop records (a PD loop on an encoder with noise)
//! the intervals are conservative: the estimates' spread is about 0.4 of
//! the standard error, since the block means of a twice-differentiated
//! noise are negatively correlated between neighbouring blocks.
//!
//! Models linear in their parameters: [`Friction::Coulomb`] (with or
//! without offset) and [`Friction::AsymmetricCoulomb`].

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::equation_error::Column;
use super::model::stated_deadband;
use super::{Friction, ModelForm, OutputKind, RigidBodyParams};
use crate::conditioning::{central_difference, zero_phase_lowpass};
use crate::error::{IdentError, check_finite, check_same_length, check_ts};
use crate::fit_report::{FitReport, Stage};
use crate::least_squares::least_squares;
use crate::optimize::Termination;
use crate::uncertainty;

/// Settings of [`fit_idim`]; `None` fields take the documented defaults.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IdimSettings {
    /// Cut-off of the derivative filter `fc`, Hz.
    pub cutoff_hz: Option<f64>,
    /// Decimation factor `nd` (1: none).
    pub decimate: Option<usize>,
    /// Periods with the filtered `|w|` at or below this (rate unit) count as
    /// near rest; `None` is `max(3 σ_w, 0.02 max|w|)` (module docs).
    pub deadband: Option<f64>,
}

/// The result of [`fit_idim`].
#[derive(Debug, Clone, PartialEq)]
pub struct IdimFit {
    /// All parameters (those not in the form at their defaults).
    pub params: RigidBodyParams,
    /// The report: `rmse` is the residual RMS in torque units, `samples` the
    /// rows of the regression.
    pub report: FitReport,
    /// Standard errors of the parameter vector, `sqrt(σ² [(XᵀX)⁻¹]_ii)`.
    pub standard_errors: Vec<f64>,
    /// `100 ||u - û|| / ||u||` over the rows, %.
    pub relative_error: f64,
    /// The record's bandwidth `fb` the defaults came from, Hz.
    pub bandwidth_hz: f64,
    /// The derivative filter's cut-off `fc`, Hz.
    pub cutoff_hz: f64,
    /// The decimation factor `nd`.
    pub decimate: usize,
}

impl IdimFit {
    /// The settings that reproduce this fit's filter and decimation.
    pub fn settings(&self) -> IdimSettings {
        IdimSettings {
            cutoff_hz: Some(self.cutoff_hz),
            decimate: Some(self.decimate),
            deadband: None,
        }
    }
}

/// The filtered, decimated regression of a record.
struct Regression {
    columns: Vec<Vec<f64>>,
    torque: Vec<f64>,
    bandwidth_hz: f64,
    cutoff_hz: f64,
    decimate: usize,
}

fn std_dev(x: &[f64]) -> f64 {
    let n = x.len().max(1) as f64;
    let m = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n).sqrt()
}

/// The RMS frequency of the motion, Hz (see the module docs).
fn bandwidth(output: &[f64], kind: OutputKind, ts: f64) -> Result<f64, IdentError> {
    let smooth = zero_phase_lowpass(output, 0.1 / ts, ts)?;
    let d = central_difference(&smooth, ts);
    let (num, den) = match kind {
        OutputKind::Position => (std_dev(&d), std_dev(&smooth)),
        OutputKind::Velocity => (std_dev(&central_difference(&d, ts)), std_dev(&d)),
    };
    Ok(num / (std::f64::consts::TAU * den.max(f64::MIN_POSITIVE)))
}

fn columns_of(form: ModelForm) -> Result<Vec<Column>, IdentError> {
    form.check_identifiable()?;
    if form.has_stribeck() {
        return Err(IdentError::setting(
            "friction",
            match form.friction {
                Friction::Stribeck => "stribeck",
                _ => "asymmetric stribeck",
            },
            "the inverse-model least squares needs a model linear in its parameters (coulomb, symmetric or asymmetric): fit the Stribeck model by simulation error, started from it",
        ));
    }
    Ok(Column::of(form))
}

impl Regression {
    fn new(
        torque: &[f64],
        output: &[f64],
        kind: OutputKind,
        ts: f64,
        cols: &[Column],
        s: &IdimSettings,
    ) -> Result<Self, IdentError> {
        let ts = check_ts(ts)?;
        check_same_length(("torque", torque), ("output", output))?;
        check_finite("torque", torque)?;
        check_finite("output", output)?;
        let n = torque.len();
        if n < super::MIN_SAMPLES {
            return Err(IdentError::TooFewSamples {
                what: "rigid-body record".to_owned(),
                found: n,
                needed: super::MIN_SAMPLES,
            });
        }
        let fs = 1.0 / ts;
        let fb = bandwidth(output, kind, ts)?;
        let cutoff = match s.cutoff_hz {
            Some(c) => c,
            None => (40.0 * fb).min(0.1 * fs).max(2.0 * fb),
        };
        if !(cutoff.is_finite() && cutoff > 0.0 && cutoff < 0.5 * fs) {
            return Err(IdentError::setting(
                "cutoff_hz",
                crate::error::Num(cutoff),
                format!("must be in (0, {}) Hz, below Nyquist", 0.5 * fs),
            ));
        }
        let nd = match s.decimate {
            Some(0) => return Err(IdentError::setting("decimate", 0, "must be at least 1")),
            Some(d) => d,
            None => ((0.5 * fs / cutoff).ceil() as usize).max(1),
        };
        // Rate per sample, from the filtered output.
        let f = zero_phase_lowpass(output, cutoff, ts)?;
        let w = match kind {
            OutputKind::Position => central_difference(&f, ts),
            OutputKind::Velocity => f,
        };
        let mid: Vec<f64> = (0..n - 1).map(|k| 0.5 * (w[k] + w[k + 1])).collect();
        let acc: Vec<f64> = (0..n - 1).map(|k| (w[k + 1] - w[k]) / ts).collect();
        let deadband = stated_deadband(s.deadband, || {
            let peak = mid.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            (3.0 * crate::conditioning::noise_std(&mid)).max(0.02 * peak)
        })?;
        let mut raw = vec![acc];
        raw.extend(cols.iter().map(|c| {
            mid.iter()
                .map(|v| c.value(*v, 1.0, 2.0))
                .collect::<Vec<f64>>()
        }));
        // Periods near rest, widened by the derivative filter's reach
        // (`1/fc` either side), and the filter's edges are left out.
        // At most the record: a reach beyond it excludes nothing more.
        let reach = ((1.0 / (cutoff * ts)).ceil() as usize).min(n);
        let mut excluded = vec![false; n - 1];
        for (k, w) in mid.iter().enumerate() {
            if w.abs() <= deadband {
                let lo = k.saturating_sub(reach);
                let hi = (k + reach + 1).min(n - 1);
                excluded[lo..hi].fill(true);
            }
        }
        let edge = (3 * reach).min((n - 1) / 10);
        excluded[..edge].fill(true);
        excluded[n - 1 - edge..].fill(true);
        // Parallel decimation: both sides averaged over blocks of `nd`
        // periods, a block kept only if none of its periods is excluded.
        let mut columns = vec![Vec::new(); raw.len()];
        let mut u = Vec::new();
        for start in (0..n - 1).step_by(nd) {
            let end = (start + nd).min(n - 1);
            if end - start < nd || excluded[start..end].iter().any(|e| *e) {
                continue;
            }
            let mean = |x: &[f64]| x[start..end].iter().sum::<f64>() / nd as f64;
            for (c, r) in columns.iter_mut().zip(&raw) {
                c.push(mean(r));
            }
            u.push(mean(torque));
        }
        Ok(Regression {
            columns,
            torque: u,
            bandwidth_hz: fb,
            cutoff_hz: cutoff,
            decimate: nd,
        })
    }
}

/// IDIM-LS fit of `form` (see the module docs) to a record: the torque per
/// period (held), and the position or rate per sample.
pub fn fit_idim(
    torque: &[f64],
    output: &[f64],
    kind: OutputKind,
    ts: f64,
    form: ModelForm,
    settings: &IdimSettings,
) -> Result<IdimFit, IdentError> {
    let t0 = Instant::now();
    let cols = columns_of(form)?;
    {
        use crate::excitation::{Role, check_varies};
        check_finite("torque", torque)?;
        check_finite("output", output)?;
        check_varies("torque", Role::Input, torque)?;
        check_varies("output", Role::Output, output)?;
    }
    if form.is_asymmetric() {
        let w = zero_phase_lowpass(output, 0.1 / ts, ts)?;
        let w = match kind {
            OutputKind::Position => central_difference(&w, ts),
            OutputKind::Velocity => w,
        };
        super::RigidBodyData::new(torque.to_vec(), w, ts)?.check_directions(0.0, 10)?;
    }
    let reg = Regression::new(torque, output, kind, ts, &cols, settings)?;
    let names = form.names();
    let needed = names.len() + 10;
    if reg.torque.len() < needed {
        return Err(IdentError::TooFewSamples {
            what: format!(
                "decimated rows with the axis moving (decimation {}, cut-off {} Hz)",
                reg.decimate, reg.cutoff_hz
            ),
            found: reg.torque.len(),
            needed,
        });
    }
    let fit = least_squares(&reg.columns, &reg.torque, &names)?;
    let m = fit.rows;
    let p = names.len();
    let t = uncertainty::t95((m - p).max(1) as f64);
    let se: Vec<f64> = (0..p).map(|i| fit.standard_error(i)).collect();
    let norm = reg.torque.iter().map(|v| v * v).sum::<f64>().sqrt();
    let relative_error = 100.0 * fit.ssr.sqrt() / norm.max(f64::MIN_POSITIVE);
    // The coefficients `[J, c...]` are the parameter vector itself.
    let params = RigidBodyParams::from_vector(form, &fit.coefficients, &RigidBodyParams::default());
    let secs = t0.elapsed().as_secs_f64();
    let report = FitReport {
        model: "rigid-body".to_owned(),
        objective: format!(
            "idim-ls(cutoff {:.4} Hz, decimation {})",
            reg.cutoff_hz, reg.decimate
        ),
        parameters: names
            .iter()
            .map(|s| (*s).to_owned())
            .zip(fit.coefficients.iter().copied())
            .collect(),
        ci95: names
            .iter()
            .zip(fit.coefficients.iter().zip(&se))
            .map(|(n, (c, s))| ((*n).to_owned(), [c - t * s, c + t * s]))
            .collect(),
        ci_method: "least squares, sigma^2 (X^T X)^-1 from the residual variance, Student t"
            .to_owned(),
        rmse: fit.rmse(),
        samples: m,
        evaluations: 1,
        seconds: secs,
        termination: Termination::ClosedForm,
        stages: vec![Stage {
            solver: "idim-ls".to_owned(),
            cost: fit.rmse(),
            iterations: 0,
            evaluations: 1,
            termination: Termination::ClosedForm,
            seconds: secs,
        }],
        warnings: Vec::new(),
    };
    Ok(IdimFit {
        params,
        report,
        standard_errors: se,
        relative_error,
        bandwidth_hz: reg.bandwidth_hz,
        cutoff_hz: reg.cutoff_hz,
        decimate: reg.decimate,
    })
}

/// Cross-validation by the inverse model: the relative error
/// `100 ||u - û|| / ||u||` % of the torque that `params` predict on another
/// record, through the filter and decimation of `settings` (for the figure
/// of a fit, its own: [`IdimFit::settings`]).
pub fn idim_relative_error(
    params: &RigidBodyParams,
    form: ModelForm,
    settings: &IdimSettings,
    torque: &[f64],
    output: &[f64],
    kind: OutputKind,
    ts: f64,
) -> Result<f64, IdentError> {
    let cols = columns_of(form)?;
    let s = *settings;
    let reg = Regression::new(torque, output, kind, ts, &cols, &s)?;
    let theta = params.to_vector(form);
    let mut ssr = 0.0;
    let mut norm = 0.0;
    for (r, u) in reg.torque.iter().enumerate() {
        let pred: f64 = reg
            .columns
            .iter()
            .zip(&theta)
            .map(|(c, th)| c[r] * th)
            .sum();
        ssr += (u - pred) * (u - pred);
        norm += u * u;
    }
    if reg.torque.is_empty() {
        return Err(IdentError::TooFewSamples {
            what: "validation rows with the axis moving".to_owned(),
            found: 0,
            needed: 1,
        });
    }
    Ok(100.0 * ssr.sqrt() / norm.sqrt().max(f64::MIN_POSITIVE))
}

#[cfg(test)]
mod tests {
    use super::*;

    use super::super::demo::axis;

    fn coulomb_offset() -> ModelForm {
        ModelForm {
            friction: Friction::Coulomb,
            offset: true,
        }
    }

    /// `fit_idim` on a position record sampled at 1 kHz, default settings.
    fn fit_position(u: &[f64], q: &[f64], form: ModelForm) -> Result<IdimFit, IdentError> {
        fit_position_with(u, q, form, &IdimSettings::default())
    }

    /// `fit_idim` on a position record sampled at 1 kHz.
    fn fit_position_with(
        u: &[f64],
        q: &[f64],
        form: ModelForm,
        settings: &IdimSettings,
    ) -> Result<IdimFit, IdentError> {
        fit_idim(u, q, OutputKind::Position, 1e-3, form, settings)
    }

    /// The inverse model's relative error of `params` on a second position
    /// record, with the filter and decimation of `fit`.
    fn relative_error_on(
        params: &RigidBodyParams,
        form: ModelForm,
        fit: &IdimFit,
        u: &[f64],
        q: &[f64],
    ) -> Result<f64, IdentError> {
        idim_relative_error(
            params,
            form,
            &fit.settings(),
            u,
            q,
            OutputKind::Position,
            1e-3,
        )
    }

    #[test]
    fn idim_ls_recovers_a_noise_free_axis_with_its_offset() {
        let p = axis();
        let (u, q) = super::super::demo::pd_record(&p, 20_000, 0.0, 1);
        let r = fit_position(&u, &q, coulomb_offset()).unwrap();
        let truth = p.to_vector(coulomb_offset());
        for ((name, v), t) in r.report.parameters.iter().zip(&truth) {
            assert!((v / t - 1.0).abs() < 0.01, "{name}: {v} vs {t}");
        }
        assert_eq!(r.report.termination, Termination::ClosedForm);
        assert!(r.relative_error < 1.0, "{} %", r.relative_error);
        // Defaults from the record: fc = 40 fb (fb about 0.6 Hz for these
        // tones), nd = ceil(fs / (2 fc)).
        assert!((0.3..1.5).contains(&r.bandwidth_hz), "{}", r.bandwidth_hz);
        assert!((r.cutoff_hz - 40.0 * r.bandwidth_hz).abs() < 1e-9);
        assert_eq!(r.decimate, (500.0 / r.cutoff_hz).ceil() as usize);
    }

    #[test]
    fn idim_ls_intervals_cover_the_truth_on_noisy_replicates() {
        // 40 replicates, encoder noise 2e-4 deg fed back through the PD loop.
        // At 95 % coverage, 40 intervals contain the truth 34 times or more
        // with probability 0.986 (binomial), per parameter.
        let p = axis();
        let form = coulomb_offset();
        let truth = p.to_vector(form);
        let mut hits = [0usize; 4];
        let mut est = vec![Vec::new(); 4];
        let mut se = [0.0; 4];
        let reps = 40;
        for seed in 1..=reps {
            let (u, q) = super::super::demo::pd_record(&p, 10_000, 2e-4, seed);
            let r = fit_position(&u, &q, form).unwrap();
            for (i, (_, [lo, hi])) in r.report.ci95.iter().enumerate() {
                if (*lo..=*hi).contains(&truth[i]) {
                    hits[i] += 1;
                }
                est[i].push(r.report.parameters[i].1);
                se[i] += r.standard_errors[i];
            }
            // The interval is the estimate ± t95 × its standard error.
            let t = uncertainty::t95((r.report.samples - 4) as f64);
            let [lo, hi] = r.report.ci95[3].1;
            assert!((hi - lo - 2.0 * t * r.standard_errors[3]).abs() < 1e-12);
        }
        // Measured: 40 of 40 for each parameter. The intervals are
        // conservative: the replicates' spread is 0.34 to 0.40 of the mean
        // standard error (the block means of a twice-differentiated noise are
        // negatively correlated between neighbouring blocks, which
        // sigma^2 (X^T X)^-1 does not know), checked below to stay within
        // [0.2, 1.1] so that the intervals keep their information.
        for (i, h) in hits.iter().enumerate() {
            assert!(*h >= 34, "{}: {h} of {reps}", form.names()[i]);
        }
        for i in 0..4 {
            let m = est[i].iter().sum::<f64>() / reps as f64;
            let sd =
                (est[i].iter().map(|v| (v - m).powi(2)).sum::<f64>() / (reps - 1) as f64).sqrt();
            let ratio = sd / (se[i] / reps as f64);
            assert!(
                (0.2..1.1).contains(&ratio),
                "{}: spread/se {ratio}",
                form.names()[i]
            );
        }
    }

    #[test]
    fn a_cutoff_far_below_the_record_leaves_no_rows_instead_of_overflowing() {
        // 1/(fc ts) is far beyond usize: the filter's reach is capped at the
        // record, every row is excluded, and the fit says so.
        let p = axis();
        let (u, q) = super::super::demo::pd_record(&p, 2_000, 0.0, 1);
        let settings = IdimSettings {
            cutoff_hz: Some(1e-300),
            decimate: Some(1),
            deadband: None,
        };
        let r = fit_position_with(&u, &q, coulomb_offset(), &settings);
        assert!(r.is_err(), "{:?}", r.map(|f| f.params));
    }

    #[test]
    fn cross_validation_by_the_inverse_model() {
        let p = axis();
        let form = coulomb_offset();
        let (u, q) = super::super::demo::pd_record(&p, 10_000, 2e-4, 3);
        let r = fit_position(&u, &q, form).unwrap();
        let (u2, q2) = super::super::demo::pd_record(&p, 8_000, 2e-4, 4);
        let e = relative_error_on(&r.params, form, &r, &u2, &q2).unwrap();
        // As good on the second record as on the first, within a factor 1.5.
        assert!(
            e < 1.5 * r.relative_error && e > r.relative_error / 1.5,
            "{e} vs {}",
            r.relative_error
        );
        // A model without its offset predicts worse.
        let biased = RigidBodyParams {
            offset: 0.0,
            ..r.params
        };
        let worse = relative_error_on(&biased, form, &r, &u2, &q2).unwrap();
        assert!(worse > 2.0 * e, "{worse} vs {e}");
    }

    #[test]
    fn the_asymmetric_law_is_recovered_and_a_stribeck_law_refused() {
        let p = RigidBodyParams {
            coulomb_pos: 0.12,
            static_pos: 0.12,
            viscous_neg: 3e-3,
            offset: 0.0,
            ..axis()
        };
        let form = ModelForm::new(Friction::AsymmetricCoulomb);
        let (u, q) = super::super::demo::pd_record(&p, 20_000, 0.0, 1);
        let r = fit_position(&u, &q, form).unwrap();
        for ((name, v), t) in r.report.parameters.iter().zip(p.to_vector(form)) {
            assert!((v / t - 1.0).abs() < 0.01, "{name}: {v} vs {t}");
        }
        let e = fit_position(&u, &q, ModelForm::new(Friction::Stribeck)).unwrap_err();
        assert!(
            matches!(&e, IdentError::InvalidSetting { name, .. } if name == "friction"),
            "{e}"
        );
        let e = fit_position_with(
            &u,
            &q,
            form,
            &IdimSettings {
                decimate: Some(0),
                ..IdimSettings::default()
            },
        )
        .unwrap_err();
        assert!(
            matches!(&e, IdentError::InvalidSetting { name, .. } if name == "decimate"),
            "{e}"
        );
    }
}

//! `ispkit sensor-study`: which sensor chain makes MRAC pay off on this
//! platform? Each shipped chain (`scenarios/chains/`) on every gimbal, the
//! platform recalibrated on the PI and PI + NFFCS rows with it, and the four
//! rows at MRAC periods of 1, 2, 5 and 10 ms
//! ([`ispkit_paper::sensor_study`]). Writes `sensor-study.md` and
//! `sensor-study.json` into `--out`.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use ispkit_paper::calibration::CalibrationSettings;
use ispkit_paper::paper;
use ispkit_paper::sensor_study::{
    CHAIN_FILES, Chain, MRAC_DIVIDERS, SensorStudy, chains, sensor_study,
};

use crate::exit::BadInput;

/// Arguments of `ispkit sensor-study`.
#[derive(Debug, Args)]
pub struct SensorStudyArgs {
    /// The platform (default: the built-in paper platform).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Chain files to compare instead of the shipped three (each a `name`,
    /// a `description` and a `[sensors]` table).
    #[arg(long = "chain")]
    chains: Vec<PathBuf>,
    /// Folder for sensor-study.md and sensor-study.json.
    #[arg(long, default_value = "docs")]
    out: PathBuf,
    /// Calibration tolerance, points of isolation.
    #[arg(long, default_value_t = CalibrationSettings::default().tolerance)]
    tolerance: f64,
    /// Most outer evaluations of each chain's calibration.
    #[arg(long, default_value_t = CalibrationSettings::default().max_evaluations)]
    max_evaluations: usize,
    /// MRAC periods to run, in velocity-loop periods (1 ms each on the paper
    /// platform).
    #[arg(long, value_delimiter = ',', default_values_t = MRAC_DIVIDERS)]
    mrac_dividers: Vec<u32>,
    /// Print the JSON on standard output as well.
    #[arg(long)]
    json: bool,
}

/// Runs `ispkit sensor-study`.
pub fn run(args: &SensorStudyArgs) -> anyhow::Result<()> {
    let planned = ["sensor-study.json", "sensor-study.md"].map(String::from);
    let summary = Some(crate::out_path::Summary::SensorStudy);
    crate::out_path::OutDir::preflight(&args.out, "sensor-study", summary, &planned)?;
    let (platform, base) = crate::reproduce::platform(args.scenario.as_deref())?;
    let list: Vec<Chain> = if args.chains.is_empty() {
        chains().map_err(crate::reproduce::procedure_error)?
    } else {
        args.chains
            .iter()
            .map(|p| {
                let text = ispkit_sim::file::read_text(p, ispkit_sim::file::TEXT_LIMIT)
                    .with_context(|| format!("reading {}", p.display()))
                    .map_err(BadInput::new)?;
                Chain::from_toml(&text, &p.display().to_string())
                    .map_err(crate::reproduce::procedure_error)
            })
            .collect::<anyhow::Result<_>>()?
    };
    let settings = CalibrationSettings {
        tolerance: args.tolerance,
        max_evaluations: args.max_evaluations,
        ..CalibrationSettings::default()
    };
    let mut progress = crate::reproduce::Terminal::new(args.json);
    let study = sensor_study(
        &platform,
        &base,
        &list,
        &args.mrac_dividers,
        &settings,
        &mut progress,
    )
    .map_err(crate::reproduce::procedure_error)?;
    let out = crate::out_path::OutDir::open(&args.out, "sensor-study", summary, &planned)?;
    let json = serde_json::to_string_pretty(&study)?;
    let files: Vec<String> = if args.chains.is_empty() {
        CHAIN_FILES
            .iter()
            .map(|(f, _)| format!("scenarios/chains/{f}"))
            .collect()
    } else {
        args.chains
            .iter()
            .map(|p| p.display().to_string())
            .collect()
    };
    out.write("sensor-study.md", &markdown(&study, &files, args))?;
    // The summary last: it names the folder's files as the study's.
    out.write("sensor-study.json", &json)?;
    out.finish()?;
    if args.json {
        crate::outln!("{json}")?;
    } else {
        crate::out!("{}", table(&study, false))?;
        if !crate::progress::quiet() {
            crate::progress::diagnostic(format_args!(
                "wrote {} and {}",
                args.out.join("sensor-study.md").display(),
                args.out.join("sensor-study.json").display()
            ));
        }
    }
    Ok(())
}

fn pct(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.2}")
    } else {
        "-".into()
    }
}

/// The table of the four rows by chain and MRAC period: on each chain's
/// recalibrated platform, or (`as_given`) on the platform as given.
fn table(s: &SensorStudy, as_given: bool) -> String {
    let mut t = String::new();
    // The columns before the four isolation figures: the chain's own, then
    // the MRAC period (the paper's row leaves them blank).
    let leading: &[&str] = if as_given {
        &["chain", "MRAC period ms"]
    } else {
        &[
            "chain",
            "calibrated",
            "kp V/(deg/s)",
            "crossover Hz",
            "friction level",
            "MRAC period ms",
        ]
    };
    let columns = [
        leading,
        &[
            "PI %",
            "PI+NFFCS %",
            "PA-MRAC %",
            "RLS-MRAC %",
            "b0",
            "s0(0)",
        ],
    ]
    .concat();
    let _ = writeln!(t, "| {} |", columns.join(" | "));
    let _ = writeln!(t, "|{}", "---|".repeat(columns.len()));
    let _ = writeln!(
        t,
        "| paper |{} {} | {} | {} | {} | | |",
        " |".repeat(leading.len() - 1),
        paper::printed_percent(s.paper.pi),
        paper::printed_percent(s.paper.pi_nffcs),
        paper::printed_percent(s.paper.pa_mrac),
        paper::printed_percent(s.paper.rls_mrac)
    );
    for c in &s.chains {
        let r = &c.calibration.result;
        let periods = if as_given {
            &c.periods_as_given
        } else {
            &c.periods
        };
        for (i, p) in periods.iter().enumerate() {
            let head = match (i, as_given) {
                (0, true) => format!("| {} |", c.name),
                (0, false) => format!(
                    "| {} | {} | {:.4} | {:.2} | {:.3} |",
                    c.name,
                    if c.calibration.converged {
                        "yes".to_owned()
                    } else {
                        format!("NO ({:?})", c.calibration.termination)
                    },
                    r.kp,
                    c.loop_crossover_hz,
                    r.friction_level
                ),
                (_, true) => "| |".into(),
                (_, false) => "| | | | | |".into(),
            };
            let _ = writeln!(
                t,
                "{head} {} | {} | {} | {} | {} | {:.4} | {:.4} |",
                p.mrac_period_ms,
                pct(p.rows.pi),
                pct(p.rows.pi_nffcs),
                pct(p.rows.pa_mrac),
                pct(p.rows.rls_mrac),
                p.b0,
                p.s0
            );
        }
    }
    t
}

/// Where both MRAC rows beat PI + NFFCS on the same sensors: the MRAC
/// periods (ms) of `periods`, each with the better law's isolation.
fn pays_off(periods: &[ispkit_paper::sensor_study::PeriodRows]) -> String {
    let hits: Vec<String> = periods
        .iter()
        .filter(|p| p.rows.pa_mrac < p.rows.pi_nffcs && p.rows.rls_mrac < p.rows.pi_nffcs)
        .map(|p| {
            format!(
                "{} ms ({:.2} % against {:.2} %)",
                p.mrac_period_ms,
                p.rows.pa_mrac.min(p.rows.rls_mrac),
                p.rows.pi_nffcs
            )
        })
        .collect();
    if hits.is_empty() {
        "at no period".into()
    } else {
        format!("at {}", hits.join(", "))
    }
}

/// The answer, computed from the tables: where both laws beat PI + NFFCS.
fn answer(s: &SensorStudy) -> String {
    let mut m = String::new();
    let _ = writeln!(
        m,
        "## Where MRAC pays off\n\nBoth laws (PA and RLS) below PI + NFFCS on the same sensors, as measured in the tables below:\n"
    );
    for c in &s.chains {
        let _ = writeln!(
            m,
            "- **{}**: on the platform as given {}; recalibrated (crossover {:.2} Hz{}) {}.",
            c.name,
            pays_off(&c.periods_as_given),
            c.loop_crossover_hz,
            if c.calibration.converged {
                ""
            } else {
                ", calibration not converged"
            },
            pays_off(&c.periods)
        );
    }
    m.push('\n');
    m
}

fn markdown(s: &SensorStudy, files: &[String], args: &SensorStudyArgs) -> String {
    let mut m = String::new();
    let _ = writeln!(
        m,
        "# Sensor study: which sensor chain makes MRAC pay off?\n"
    );
    let _ = writeln!(
        m,
        "Regenerate with `cargo run --release -p ispkit -- sensor-study --out {}` (ispkit {}; {} experiments per row, {:.0} s on two cores). \
Each chain ({}) is put on every gimbal of the paper platform (the gyro is the platform's), \
the platform's two calibrated values (kp with ki = 40 kp, and the friction level) are \
re-derived on the PI ({} %) and PI + NFFCS ({} %) rows with that chain (`ispkit calibrate`, \
tolerance {} points), the NFFCS is the calibration's own velocity-loop fit, and then, for each \
MRAC period, Table I is re-identified at that period and the four rows are run on the same \
sensors, filters and environment draws. Nothing is tuned on an MRAC row: they are predictions \
of the model, beside the paper's.\n",
        args.out.display(),
        env!("CARGO_PKG_VERSION"),
        s.experiments,
        s.seconds,
        files
            .iter()
            .map(|f| format!("`{f}`"))
            .collect::<Vec<_>>()
            .join(", "),
        paper::printed::PI,
        paper::printed::PI_NFFCS,
        args.tolerance
    );
    m.push_str(&answer(s));
    let _ = writeln!(
        m,
        "## Each chain recalibrated\n\nThe friction level is relative to the platform's; the crossover is the velocity loop's at the calibrated kp, `kp Ke (180/pi) / (2 pi J)` (published rate loops: 10-50 Hz). A chain whose calibration did not converge is shown at its closest evaluation.\n"
    );
    m.push_str(&table(s, false));
    let _ = writeln!(
        m,
        "\n## Each chain on the platform as given\n\nThe platform's own calibration and compensator, only the chain (and its observer filters) changed: what swapping the sensors on this platform gives.\n"
    );
    m.push_str(&table(s, true));
    let _ = writeln!(m, "\n## The chains\n");
    for c in &s.chains {
        let r = &c.calibration.result;
        let _ = writeln!(
            m,
            "- **{}**: {} Calibration: {} after {} evaluations ({:.0} s, {:?}): PI {:.2} %, PI + NFFCS {:.2} %.",
            c.name,
            c.description,
            if c.calibration.converged {
                "converged"
            } else {
                "NOT converged"
            },
            c.calibration.evaluations.len(),
            c.calibration.seconds,
            c.calibration.termination,
            r.pi_percent,
            r.pi_nffcs_percent
        );
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use ispkit_paper::sensor_study::PeriodRows;
    use ispkit_paper::what_if::RowIsolation;

    fn at(ms: f64, nffcs: f64, pa: f64, rls: f64) -> PeriodRows {
        PeriodRows {
            mrac_period_ms: ms,
            rows: RowIsolation {
                pi: 23.0,
                pi_nffcs: nffcs,
                pa_mrac: pa,
                rls_mrac: rls,
            },
            b0: 0.1,
            s0: 0.9,
        }
    }

    #[test]
    fn mrac_pays_off_only_where_both_laws_beat_the_nffcs() {
        let p = [
            at(1.0, 13.0, 800.0, 790.0),
            at(2.0, 13.0, 2.5, 400.0),
            at(5.0, 13.0, 4.9, 5.9),
            at(10.0, 13.0, 9.0, f64::NAN),
        ];
        // 1 ms: both diverge; 2 ms: RLS does; 10 ms: RLS has no figure.
        assert_eq!(pays_off(&p), "at 5 ms (4.90 % against 13.00 %)");
        assert_eq!(pays_off(&p[..2]), "at no period");
    }

    #[test]
    fn both_tables_head_with_the_papers_row_as_the_written_study_does() {
        let study = SensorStudy {
            paper: RowIsolation {
                pi: paper::PI,
                pi_nffcs: paper::PI_NFFCS,
                pa_mrac: paper::PA_MEAN,
                rls_mrac: paper::RLS_MEAN,
            },
            experiments: 1,
            chains: Vec::new(),
            seconds: 0.0,
        };
        let written = include_str!("../../../docs/sensor-study.md");
        for as_given in [false, true] {
            let head = table(&study, as_given);
            let lines: Vec<&str> = head.lines().collect();
            assert_eq!(lines.len(), 3, "{head}");
            let at = written
                .lines()
                .position(|l| l == lines[0])
                .unwrap_or_else(|| panic!("no header {:?} in docs/sensor-study.md", lines[0]));
            let expected: Vec<&str> = written.lines().skip(at).take(3).collect();
            assert_eq!(lines, expected);
        }
    }
}

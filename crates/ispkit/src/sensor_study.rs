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
    #[arg(long, default_value_t = 0.25)]
    tolerance: f64,
    /// Most outer evaluations of each chain's calibration.
    #[arg(long, default_value_t = 12)]
    max_evaluations: usize,
    /// Print the JSON on standard output as well.
    #[arg(long)]
    json: bool,
}

/// Runs `ispkit sensor-study`.
pub fn run(a: &SensorStudyArgs) -> anyhow::Result<()> {
    let (platform, base) = crate::reproduce::platform(a.scenario.as_deref())?;
    let list: Vec<Chain> = if a.chains.is_empty() {
        chains().map_err(crate::reproduce::procedure_error)?
    } else {
        a.chains
            .iter()
            .map(|p| {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("reading {}", p.display()))
                    .map_err(BadInput::new)?;
                Chain::from_toml(&text, &p.display().to_string())
                    .map_err(crate::reproduce::procedure_error)
            })
            .collect::<anyhow::Result<_>>()?
    };
    let settings = CalibrationSettings {
        targets: [paper::PI, paper::PI_NFFCS],
        tolerance: a.tolerance,
        max_evaluations: a.max_evaluations,
    };
    let mut progress = crate::reproduce::Terminal::new(a.json);
    let study = sensor_study(
        &platform,
        &base,
        &list,
        &MRAC_DIVIDERS,
        &settings,
        &mut progress,
    )
    .map_err(crate::reproduce::procedure_error)?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let json = serde_json::to_string_pretty(&study)?;
    let jp = a.out.join("sensor-study.json");
    std::fs::write(&jp, &json).with_context(|| format!("writing {}", jp.display()))?;
    let mp = a.out.join("sensor-study.md");
    let files: Vec<String> = if a.chains.is_empty() {
        CHAIN_FILES
            .iter()
            .map(|(f, _)| format!("scenarios/chains/{f}"))
            .collect()
    } else {
        a.chains.iter().map(|p| p.display().to_string()).collect()
    };
    std::fs::write(&mp, markdown(&study, &files, a))
        .with_context(|| format!("writing {}", mp.display()))?;
    if a.json {
        println!("{json}");
    } else {
        print!("{}", table(&study));
        if !crate::progress::quiet() {
            eprintln!("wrote {} and {}", mp.display(), jp.display());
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

/// The table of the four rows by chain and MRAC period.
fn table(s: &SensorStudy) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "| chain | kp V/(deg/s) | friction level | calibrated | MRAC period ms | PI % | PI+NFFCS % | PA-MRAC % | RLS-MRAC % | b0 | s0(0) |"
    );
    let _ = writeln!(t, "|---|---|---|---|---|---|---|---|---|---|---|");
    let _ = writeln!(
        t,
        "| paper | | | | | {} | {} | {} | {} | | |",
        s.paper.pi, s.paper.pi_nffcs, s.paper.pa_mrac, s.paper.rls_mrac
    );
    for c in &s.chains {
        let r = &c.calibration.result;
        for (i, p) in c.periods.iter().enumerate() {
            let head = if i == 0 {
                format!(
                    "| {} | {:.4} | {:.3} | {} |",
                    c.name,
                    r.kp,
                    r.friction_level,
                    if c.calibration.converged { "yes" } else { "NO" }
                )
            } else {
                "| | | | |".into()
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

fn markdown(s: &SensorStudy, files: &[String], a: &SensorStudyArgs) -> String {
    let mut m = String::new();
    let _ = writeln!(
        m,
        "# Sensor study: which sensor chain makes MRAC pay off?\n"
    );
    let _ = writeln!(
        m,
        "Generated by `ispkit sensor-study --out {}` (ispkit {}; {} experiments per row, {:.0} s). \
Each chain ({}) is put on every gimbal of the paper platform (the gyro is the platform's), \
the platform's two calibrated values (kp with ki = 40 kp, and the friction level) are \
re-derived on the PI ({} %) and PI + NFFCS ({} %) rows with that chain (`ispkit calibrate`, \
tolerance {} points), the NFFCS is the calibration's own velocity-loop fit, and then, for each \
MRAC period, Table I is re-identified at that period and the four rows are run on the same \
sensors, filters and environment draws. Nothing is tuned on an MRAC row: they are predictions \
of the model, beside the paper's.\n",
        a.out.display(),
        env!("CARGO_PKG_VERSION"),
        s.experiments,
        s.seconds,
        files
            .iter()
            .map(|f| format!("`{f}`"))
            .collect::<Vec<_>>()
            .join(", "),
        paper::PI,
        paper::PI_NFFCS,
        a.tolerance
    );
    m.push_str(&table(s));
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

//! `ispkit reproduce`: the paper's procedure ([`ispkit_paper`]) on the
//! default platform (built in) or a scenario, with every table beside the
//! paper's, and its HTML report.

use std::path::{Path, PathBuf};

use clap::Args;
use ispkit_paper::general_process::Table1Fit;
use ispkit_paper::{Plan, Progress, Reproduction, paper};
use ispkit_sim::scenario::Scenario;

use crate::exit::BadInput;
use crate::numbers::readable;
use crate::run::Workers;

/// Arguments of `ispkit reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// The platform (default: the built-in paper platform, the shipped
    /// scenarios/paper-platform.toml; `ispkit scenario default
    /// --paper-platform DIR` writes it out for editing).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Fewer experiments and shorter runs (a smoke test).
    #[arg(long)]
    quick: bool,
    /// Folder for the HTML report, its figures and their CSV.
    #[arg(long, default_value = "reproduce")]
    out: PathBuf,
    /// Print the results as JSON on standard output.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    workers: Workers,
}

/// The command line's view of the procedure's progress: step lines on
/// standard error (unless `--quiet` or `--json`), details with `-v`, a bar
/// for the velocity-loop fit on a terminal.
pub(crate) struct Terminal {
    silent: bool,
    bar: Option<indicatif::ProgressBar>,
}

impl Terminal {
    pub(crate) fn new(silent: bool) -> Self {
        Terminal { silent, bar: None }
    }
}

impl Progress for Terminal {
    fn step(&mut self, index: usize, of: usize, what: &str) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        if !crate::progress::quiet() && !self.silent {
            crate::progress::diagnostic(format_args!("{index}/{of} {what} ..."));
        }
    }
    fn note(&mut self, message: &str) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        if !crate::progress::quiet() && !self.silent {
            crate::progress::diagnostic(format_args!("{message}"));
        }
    }
    fn detail(&mut self, message: &str) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        crate::verbose!("{message}");
    }
    fn fit(&mut self, done: f64) {
        let silent = self.silent;
        let bar = self
            .bar
            .get_or_insert_with(|| crate::progress::bar(1000, "fit", silent));
        bar.set_position((done * 1000.0) as u64);
    }
}

/// The platform of `--scenario`, or the built-in one, and its folder.
pub(crate) fn platform(scenario: Option<&Path>) -> anyhow::Result<(Scenario, PathBuf)> {
    match scenario {
        Some(p) => {
            let s = Scenario::read(p).map_err(BadInput::new)?;
            crate::verbose!("read {}", p.display());
            Ok((s, p.parent().unwrap_or(Path::new(".")).to_path_buf()))
        }
        None => Ok((
            ispkit_paper::platform::default_platform().map_err(BadInput::new)?,
            PathBuf::from("."),
        )),
    }
}

/// A procedure error, with bad input marked for exit code 2.
pub(crate) fn procedure_error(e: ispkit_paper::PaperError) -> anyhow::Error {
    if e.is_bad_input() {
        BadInput::new(e).into()
    } else {
        e.into()
    }
}

fn ci(f: &Table1Fit, key: &str) -> String {
    f.estimates.ci95.get(key).map_or_else(
        || "-".into(),
        |c| format!("[{}, {}]", readable(c[0]), readable(c[1])),
    )
}

fn print_tables(r: &Reproduction) -> Result<(), crate::exit::OutputError> {
    crate::outln!("\nSensor chain (--json: sensor_chain, each with its figures and source)")?;
    for e in &r.sensor_chain {
        let signal = e.signal.split(':').next().unwrap_or(&e.signal);
        crate::outln!("  {signal:<8} {}", e.part_class)?;
    }
    let velocity_fit = &r.velocity_loop;
    crate::outln!("\nSection II.A  velocity-loop model (24 parameters)   paper      ispkit")?;
    crate::outln!(
        "  RMSE, deg/s                                 {:>10} {:>10.4}",
        paper::printed::VELOCITY_LOOP_RMSE,
        velocity_fit.rmse_deg_s
    )?;
    crate::outln!(
        "  RMSE, % of input amplitude                  {:>10} {:>10.2}",
        paper::printed::VELOCITY_LOOP_RMSE_PERCENT,
        velocity_fit.rmse_percent_of_input
    )?;
    let v: Vec<String> = velocity_fit
        .validation_rmse_deg_s
        .iter()
        .map(|x| format!("{x:.4}"))
        .collect();
    crate::outln!(
        "  verified on {} further records (RMSE, deg/s): {}; input delay {} period(s)",
        v.len(),
        v.join(" "),
        velocity_fit.delay
    )?;
    crate::outln!(
        "  steady-state friction against the simulator's truth: RMS error {:.1} % of its static level",
        velocity_fit.curve_error_percent
    )?;
    if !velocity_fit.fixed_parameters.is_empty() {
        // One entry per family and value (every sub-movement shares them).
        let mut names: Vec<String> = Vec::new();
        for f in &velocity_fit.fixed_parameters {
            let family = f.name.rsplit('.').next().unwrap_or(&f.name);
            let n = velocity_fit
                .fixed_parameters
                .iter()
                .filter(|g| g.name.ends_with(family) && g.value.to_bits() == f.value.to_bits())
                .count();
            let item = format!("{family} = {} ({n}x)", f.value);
            if !names.contains(&item) {
                names.push(item);
            }
        }
        crate::outln!(
            "  held at stated values (the record does not place them; reasons in --json): {}",
            names.join(", ")
        )?;
    }
    for w in &velocity_fit.warnings {
        crate::outln!("  warning: {w}")?;
    }
    let t = &r.table1;
    crate::outln!(
        "\nTable I  general controlled process, Eq. (19), at the MRAC period {} ms",
        t.mrac_period_ms
    )?;
    crate::outln!(
        "  {:<12} {:>12} {:>14} {:>30} {:>14}",
        "",
        "paper",
        "GA, output err",
        "95 % interval",
        "one-step LS"
    )?;
    let (g, o) = (&t.simulation_ga, &t.one_step);
    let labels = ["a+", "b+", "a-", "b-", "RMSE deg/s", "b0", "s0(0)"];
    let rows = labels
        .into_iter()
        .zip(paper::printed::TABLE1)
        .zip(g.estimates.rows().into_iter().zip(o.estimates.rows()));
    for ((n, p), ((key, a), (_, b))) in rows {
        let mark = if g.on_bound(key) {
            " (on its bound)"
        } else {
            ""
        };
        crate::outln!(
            "  {n:<12} {p:>12} {:>14} {:>30} {:>14}{mark}",
            readable(a),
            if key.is_empty() {
                "-".into()
            } else {
                ci(g, key)
            },
            readable(b)
        )?;
    }
    crate::outln!("  {}", g.s0_rule)?;
    for w in &g.warnings {
        crate::outln!("  warning (GA): {w}")?;
    }
    for w in &o.warnings {
        crate::outln!("  warning (one-step): {w}")?;
    }
    crate::outln!("  the MRAC rows with each fit's b0 and s0(0):")?;
    for m in &r.mrac_by_fit {
        crate::outln!(
            "    {:<11} b0 {} s0(0) {}: PA {:.2} %, RLS {:.2} %, start-up peak |w1| {:.3} deg/s",
            m.fit,
            readable(m.b0),
            readable(m.s0),
            m.pa_percent,
            m.rls_percent,
            m.startup_peak_deg_s
        )?;
    }
    let tr = &r.tracking_simulation;
    crate::outln!(
        "\nSection III.D  tracking simulation, compensation halved, MRAC at {} ms   paper   ispkit   diff",
        tr.mrac_period_ms
    )?;
    for (name, p, printed, o) in [
        (
            "PA-MRAC isolation %",
            paper::TRACKING[0],
            paper::printed::TRACKING[0],
            tr.pa_isolation_percent,
        ),
        (
            "RLS-MRAC isolation %",
            paper::TRACKING[1],
            paper::printed::TRACKING[1],
            tr.rls_isolation_percent,
        ),
    ] {
        crate::outln!("  {name:<24} {printed:>36} {o:>8.2} {:>+6.2}", o - p)?;
    }
    crate::outln!(
        "  (the identified model as the plant, as the paper; on the simulated platform: PA {:.2} %, RLS {:.2} %)",
        tr.platform_isolation_percent[0],
        tr.platform_isolation_percent[1]
    )?;
    crate::outln!(
        "  RMS tracking error over the same window: PA {:.3} %, RLS {:.3} % of the turbulence's RMS; Eq. (1) takes the maximum",
        tr.rms_percent[0],
        tr.rms_percent[1]
    )?;
    crate::outln!(
        "  first 60 ms: peak error PA {:.3}, RLS {:.3} deg/s; settled after PA {:.0} ms, RLS {:.0} ms (paper: RLS faster, larger initial error)",
        tr.initial_error_deg_s[0],
        tr.initial_error_deg_s[1],
        tr.convergence_ms[0],
        tr.convergence_ms[1]
    )?;
    crate::outln!(
        "\nTables II-III  isolation %, {} experiments each      paper   ispkit     diff  start-up peak |w1| deg/s",
        r.rows.pi.experiments.len()
    )?;
    for (name, row) in [
        ("PI", &r.rows.pi),
        ("PI+NFFCS", &r.rows.pi_nffcs),
        ("PA-MRAC", &r.rows.pa_mrac),
        ("RLS-MRAC", &r.rows.rls_mrac),
    ] {
        crate::outln!(
            "  {name:<10} {:>36} {:>8.2} {:>+8.2} {:>10.3}",
            paper::printed_percent(row.paper_percent),
            row.isolation_percent,
            row.isolation_percent - row.paper_percent,
            row.startup_peak_deg_s
        )?;
        let each: Vec<String> = row.experiments.iter().map(|v| format!("{v:.2}")).collect();
        crate::outln!(
            "             experiments 0-{}: {}",
            each.len().saturating_sub(1),
            each.join(" ")
        )?;
    }
    crate::outln!(
        "  improvement of PI+NFFCS over PI: paper {} %, ispkit {:.2} %",
        paper::printed::NFFCS_IMPROVEMENT,
        r.nffcs_improvement_percent
    )?;
    crate::outln!(
        "  improvement over PI+NFFCS: PA paper {} %, ispkit {:.2} %; RLS paper {} %, ispkit {:.2} %",
        paper::printed::MRAC_IMPROVEMENT[0],
        r.improvement_over_nffcs_percent[0],
        paper::printed::MRAC_IMPROVEMENT[1],
        r.improvement_over_nffcs_percent[1]
    )?;
    let w = r.s0_statistics.window_s;
    crate::outln!(
        "\nSection IV.F  s0 statistics over t in [{}, {}] s   max        min      range   std, normalized to mean 1",
        w[0],
        w[1]
    )?;
    let fmt = |v: [f64; 4]| {
        format!(
            "{:>12.4} {:>10.4} {:>10.4} {:>11.3}",
            v[0], v[1], v[2], v[3]
        )
    };
    let p = |v: [&str; 4]| format!("{:>12} {:>10} {:>10} {:>11}", v[0], v[1], v[2], v[3]);
    let ours = |s: Option<ispkit_sim::experiment::S0Statistics>| {
        s.map_or([f64::NAN; 4], |s| [s.max, s.min, s.range, s.normalized_std])
    };
    crate::outln!("  {:<12} {}", "PA paper", p(paper::printed::S0_PA))?;
    crate::outln!("  {:<12} {}", "PA ispkit", fmt(ours(r.s0_statistics.pa)))?;
    crate::outln!("  {:<12} {}", "RLS paper", p(paper::printed::S0_RLS))?;
    crate::outln!("  {:<12} {}", "RLS ispkit", fmt(ours(r.s0_statistics.rls)))?;
    if !r.what_if.is_empty() {
        crate::outln!(
            "\nWhat-ifs, each on all four rows (isolation %)   PI   PI+NFFCS   PA-MRAC   RLS-MRAC"
        )?;
        let base = &r.rows;
        crate::outln!(
            "  {:<44} {:>6.2} {:>10.2} {:>9.2} {:>10.2}",
            "as run",
            base.pi.isolation_percent,
            base.pi_nffcs.isolation_percent,
            base.pa_mrac.isolation_percent,
            base.rls_mrac.isolation_percent
        )?;
        for w in &r.what_if {
            // A description longer than its column gets a line of its own,
            // the numbers below it in their columns.
            let label = if w.change.chars().count() > 44 {
                crate::outln!("  {}", w.change)?;
                ""
            } else {
                w.change.as_str()
            };
            crate::outln!(
                "  {:<44} {:>6.2} {:>10.2} {:>9.2} {:>10.2}",
                label,
                w.rows.pi,
                w.rows.pi_nffcs,
                w.rows.pa_mrac,
                w.rows.rls_mrac
            )?;
        }
    }
    crate::outln!("\nreproduced in {:.1} s", r.seconds)?;
    Ok(())
}

/// Runs `ispkit reproduce`.
pub fn run(args: &ReproduceArgs) -> anyhow::Result<()> {
    let planned = ["index.html", "reproduce.json", "identified-model.toml"].map(String::from);
    crate::out_path::OutDir::preflight(&args.out, "reproduce", None, &planned)?;
    let (platform, base) = platform(args.scenario.as_deref())?;
    let mut plan = if args.quick {
        Plan::quick()
    } else {
        Plan::full(&platform)
    };
    plan.threads = args.workers.threads;
    let out = crate::out_path::OutDir::open(&args.out, "reproduce", None, &planned)?;
    let mut progress = Terminal::new(args.json);
    let (reproduction, runs) = ispkit_paper::reproduce(
        &platform,
        &base,
        &plan,
        &ispkit_paper::reproduction::default_changes().map_err(procedure_error)?,
        &mut progress,
    )
    .map_err(procedure_error)?;
    out.write_model("identified-model.toml", &runs.model)?;
    crate::reproduce_report::write(&out, &reproduction, &runs)?;
    out.finish()?;
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&reproduction)?)?;
    } else {
        print_tables(&reproduction)?;
        crate::outln!("report: {}", args.out.join("index.html").display())?;
    }
    Ok(())
}

//! How the velocity-loop fit and the PI + NFFCS row vary with the friction
//! level around the default platform (the calibration's Broyden iteration
//! needs them smooth): the fit with the parameters the Eq. (20) record does
//! not identify held at stated values (the default plan), and, with
//! `--free`, every coordinate searched and the Stribeck velocity capped at
//! half the record's largest rate (the former settings).
//!
//! ```text
//! cargo run --release -p ispkit-paper --example fit_smoothness [-- --free]
//! ```

use std::path::Path;

use ispkit_ident::velocity_loop::FixedCoordinates;
use ispkit_paper::calibration::{candidate, evaluate};
use ispkit_paper::velocity_loop::identify_velocity_loop;
use ispkit_paper::{Plan, Silent};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let free = std::env::args().any(|a| a == "--free");
    let base = ispkit_paper::platform::default_platform()?;
    let mut plan = Plan::full(&base);
    if free {
        plan.fit_fixed = FixedCoordinates::default();
        plan.fit_stribeck_reach = 0.5;
    }
    let kp = base.controller.pi.kp;
    let ratio = base.controller.pi.ki / kp;
    println!("level  left.Tc  right.Tc  curve_err%  at_bounds  fit_rmse  fit_s  pi_nffcs%");
    for f in [0.9, 0.95, 1.0, 1.05, 1.1] {
        let s = candidate(&base, kp, ratio, f);
        let (_, report, _) = identify_velocity_loop(&s, Path::new("."), &plan, &mut Silent)?;
        let (e, _) = evaluate(&s, Path::new("."), &plan, f, &mut Silent)?;
        let p = |n: &str| {
            report
                .parameters
                .iter()
                .find(|x| x.0 == n)
                .map_or(f64::NAN, |x| x.1)
        };
        println!(
            "{f:5.2}  {:.5}  {:.5}  {:9.2}  {:9}  {:.5}  {:5.1}  {:.3}",
            p("pos_left.coulomb"),
            p("pos_right.coulomb"),
            report.curve_error_percent,
            report.parameters_at_bounds.len(),
            report.rmse_deg_s,
            report.seconds,
            e.pi_nffcs_percent
        );
    }
    Ok(())
}

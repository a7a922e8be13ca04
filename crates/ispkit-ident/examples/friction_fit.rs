//! A friction model fitted to a log: a rigid body `J w' = K_e v - Tf(w)`
//! with a Stribeck curve plus viscous friction, from the control voltage `v`
//! and the rate `w` of the shipped IDENT-1 record (a closed-loop run on a
//! still carrier). Least squares gives the start, Levenberg-Marquardt then
//! minimizes the simulation error over 50-sample segments; the intervals are
//! 95 %.
//!
//! ```sh
//! cargo run --release -p ispkit-ident --example friction_fit
//! ```

use std::path::Path;

use ispkit_data::Table;
use ispkit_ident::rigid_body::{
    self, FitSettings, Friction, ModelForm, Objective, OutputKind, RigidBodyData,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let log = Table::read_csv(&Path::new(env!("CARGO_MANIFEST_DIR")).join("data/ident1.csv"))?;
    // Torque = 0.6 N m/V times the voltage; the rate in deg/s; Ts = 1 ms.
    let data = RigidBodyData::from_columns(
        log.column("v")?,
        0.6,
        log.column("w")?,
        OutputKind::Velocity,
        1e-3,
        20.0,
    )?;
    let form = ModelForm::new(Friction::Stribeck);
    let bounds = rigid_body::default_bounds(&data, form)?;
    let settings = FitSettings {
        objective: Objective::Segmented {
            length: 50,
            start_at_rest: true,
        },
        ..FitSettings::default()
    };
    let fit = rigid_body::fit(&data, form, &bounds, &settings)?;

    let r = &fit.report;
    for ((name, value), (_, [lo, hi])) in r.parameters.iter().zip(&r.ci95) {
        println!("{name:>18} {value:>12.5e}   95 % [{lo:.5e}, {hi:.5e}]");
    }
    println!(
        "RMSE {:.4} deg/s over {} samples, {} evaluations, {:.2} s",
        r.rmse, r.samples, r.evaluations, r.seconds
    );
    // In the columns' units (N m, deg/s); the inertia in SI:
    let p = &fit.params;
    println!("J = {:.5} kg m^2", p.inertia.to_degrees());
    // The fitted curve at a few rates (deg/s -> N m).
    for w in [-20.0, -1.0, -0.2, 0.2, 1.0, 20.0] {
        println!("Tf({w:>5} deg/s) = {:+.4} N m", p.friction(w));
    }
    Ok(())
}

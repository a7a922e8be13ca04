//! Open-loop replay of IDENT-1 is chaotic in the parameters (IDENT1.md):
//! the replay RMSE at the truth and at the truth perturbed by 1e-12.
//!
//! `cargo run --release -p ispkit-ident --example open_loop_chaos`

use ispkit_ident::ident1;
use ispkit_ident::optimize::Problem;
use ispkit_ident::rigid_body::{Objective, RigidBodyData};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let data = ident1::record()?;
    let x = ident1::from_si(&ident1::TRUTH_SI);
    for n in [3000usize, 6000, 12000] {
        let d = RigidBodyData::new(
            data.torque()[..n].to_vec(),
            data.velocity()[..n].to_vec(),
            ident1::TS,
        )?;
        let p = ident1::problem(
            &d,
            Objective::OpenLoop {
                start_at_rest: true,
            },
        )?;
        let base = p.cost(&x);
        let worst = (0..6)
            .flat_map(|i| {
                [1.0 + 1e-12, 1.0 - 1e-12].map(|f| {
                    let mut y = x.to_vec();
                    y[i] *= f;
                    p.cost(&y)
                })
            })
            .fold(0.0f64, f64::max);
        println!(
            "{n} samples: open-loop RMSE at the truth {base:.4} deg/s; at the truth x (1 ± 1e-12), up to {worst:.4} deg/s"
        );
    }
    Ok(())
}

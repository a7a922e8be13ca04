//! Writes a closed-loop record of the demonstration axis
//! ([`ispkit_ident::rigid_body::demo`]): columns `t` (s), `u` (N m) and `q`
//! (deg, with encoder noise 2e-4 deg), as CSV or, for a `.mat` name, as a
//! compressed MATLAB version 7 MAT-file.
//!
//! ```text
//! cargo run -p ispkit-ident --example demo_axis -- FILE [SAMPLES] [SEED]
//! ```

use std::process::ExitCode;

use ispkit_data::Table;
use ispkit_ident::rigid_body::demo;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(file) = args.first() else {
        eprintln!("usage: demo_axis FILE [SAMPLES] [SEED]");
        return ExitCode::from(2);
    };
    let parse = |i: usize, default: u64| -> Option<u64> {
        args.get(i).map_or(Some(default), |s| s.parse().ok())
    };
    let (Some(n), Some(seed)) = (parse(1, 25_000), parse(2, 1)) else {
        eprintln!("demo_axis: SAMPLES and SEED must be whole numbers");
        return ExitCode::from(2);
    };
    let n = n as usize;
    let (u, q) = demo::pd_record(&demo::axis(), n, 2e-4, seed);
    let mut t = Table::with_columns(&["t", "u", "q"]);
    for k in 0..n {
        t.push_row(&[k as f64 * 1e-3, u[k], q[k]]);
    }
    let path = std::path::Path::new(file);
    let written = if path.extension().is_some_and(|e| e == "mat") {
        std::fs::File::create(path)
            .and_then(|f| ispkit_data::mat::write_mat(&t, std::io::BufWriter::new(f), true))
            .map_err(|e| e.to_string())
    } else {
        t.write_csv_file(path).map_err(|e| e.to_string())
    };
    match written {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("demo_axis: {}: {e}", path.display());
            ExitCode::FAILURE
        }
    }
}

//! IDENT-1, the identification benchmark (`docs/benchmarks/IDENT1.md`): the CB-1
//! plant in closed loop with the CB-1 PI on a still carrier, tracking the
//! command of Eq. (20) for 12 s; six unknowns of the friction integrator
//! fitted by the segmented simulation error with `M = 50`.
//!
//! The record ships with the crate (`data/ident1.csv`, embedded):
//! columns `t` (s), `v` (V, applied during period `k`), `w` (gyro rate at the
//! start of period `k` plus Gaussian noise of std 0.01 deg/s, not fed back).
//!
//! Units: the fit works in the units of the columns (torque `0.6 v` N m,
//! rate deg/s), so the parameters `inertia`, `stribeck_velocity` and
//! `viscous` come out in N m s²/deg, deg/s and N m s/deg; [`to_si`] and
//! [`from_si`] convert to and from the SI values IDENT1.md states.
//!
//! The objective is the letter of IDENT1.md: classic RK4 with 10 substeps
//! per 1 ms period, `v` held; the model rate starts at 0 at `k = 0` (scored)
//! and is reset to the measured `w(k)` at every `k > 0` with
//! `k mod 50 = 0` (not scored); RMSE in deg/s over the other samples. At the
//! truth it is 0.017388 deg/s.
//!
//! Pure open-loop replay (no resets) is chaotic in the parameters: IDENT1.md
//! measured a relative change of 1e-12 moving the RMSE from 0.01 to 1.5 deg/s.

use std::f64::consts::PI;
use std::path::Path;

use rand_distr::StandardNormal;

use crate::error::IdentError;
use crate::optimize::Bounds;
use crate::rigid_body::{
    self, FitSettings, Friction, ModelForm, Objective, RigidBodyData, RigidBodyFit, RigidBodyParams,
};

/// The shipped record, `t,v,w`, 12000 rows.
pub const DATA_CSV: &str = include_str!("../data/ident1.csv");

/// Motor and amplifier constant `Ke`, N m/V (known).
pub const KE: f64 = 0.6;
/// Control period, s.
pub const TS: f64 = 1e-3;
/// RK4 substeps per period.
pub const SUBSTEPS: usize = 10;
/// Segment length `M`.
pub const SEGMENT: usize = 50;
/// Number of periods.
pub const PERIODS: usize = 12_000;
/// Std of the gyro noise in the record, deg/s.
pub const NOISE_STD: f64 = 0.01;
/// The segmented RMSE at the truth, deg/s, as IDENT1.md states it (6 digits).
pub const RMSE_AT_TRUTH: f64 = 0.017388;
/// The best peer's RMSE (CMA-ES), deg/s.
pub const BEST_PEER_RMSE: f64 = 0.017002;

/// Parameter names, in the order of the parameter vector.
pub const NAMES: [&str; 6] = [
    "inertia",
    "coulomb",
    "static",
    "stribeck_velocity",
    "exponent",
    "viscous",
];

/// The truth in SI: `J` kg m², `Tc` N m, `Tsf` N m, `ws` rad/s, `δ`, `Bv` N m s/rad.
pub const TRUTH_SI: [f64; 6] = [0.05, 0.04, 0.06, 0.01, 2.0, 0.02];

/// Bounds in SI, as IDENT1.md gives them.
pub const BOUNDS_SI: [(f64, f64); 6] = [
    (0.01, 0.2),
    (0.0, 0.2),
    (0.0, 0.3),
    (0.001, 0.1),
    (0.5, 3.0),
    (0.0, 0.1),
];

const D2R: f64 = PI / 180.0;

/// The factor from SI to the columns' units, per parameter (`π/180` for
/// inertia and viscous, `180/π` for the Stribeck velocity, 1 otherwise).
pub const fn si_to_columns() -> [f64; 6] {
    [D2R, 1.0, 1.0, 1.0 / D2R, 1.0, D2R]
}

/// SI values → the columns' units.
pub fn from_si(si: &[f64; 6]) -> [f64; 6] {
    let f = si_to_columns();
    std::array::from_fn(|i| si[i] * f[i])
}

/// The columns' units → SI.
pub fn to_si(x: &[f64]) -> [f64; 6] {
    let f = si_to_columns();
    std::array::from_fn(|i| x.get(i).copied().unwrap_or(f64::NAN) / f[i])
}

/// The model form: symmetric Stribeck, no offset.
pub fn form() -> ModelForm {
    ModelForm::new(Friction::Stribeck)
}

/// The objective: segmented, `M = 50`, started at rest.
pub fn objective() -> Objective {
    Objective::Segmented {
        length: SEGMENT,
        start_at_rest: true,
    }
}

/// The truth, in the columns' units.
pub fn truth() -> RigidBodyParams {
    RigidBodyParams::from_vector(form(), &from_si(&TRUTH_SI), &RigidBodyParams::default())
}

/// IDENT1.md's bounds, converted to the columns' units.
pub fn bounds() -> Bounds {
    let f = si_to_columns();
    let spec: Vec<(&str, f64, f64)> = (0..6)
        .map(|i| (NAMES[i], BOUNDS_SI[i].0 * f[i], BOUNDS_SI[i].1 * f[i]))
        .collect();
    Bounds::trusted(&spec)
}

/// Reads a record with columns `v` and `w` (and `t`, checked for a 1 ms
/// period) from CSV text; `name` is used in messages.
pub fn read(text: &str, name: &str) -> Result<RigidBodyData, IdentError> {
    let table = ispkit_data::Table::from_reader(text.as_bytes(), Path::new(name))?;
    let ts = crate::error::sample_time_of("t", table.column("t")?)?;
    if (ts - TS).abs() > 1e-9 {
        return Err(IdentError::setting("t", ts, "IDENT-1 is sampled at 1 ms"));
    }
    let v = table.column("v")?;
    let w = table.column("w")?;
    RigidBodyData::from_columns(v, KE, w, rigid_body::OutputKind::Velocity, TS, 1.0)
}

/// The shipped record.
pub fn record() -> Result<RigidBodyData, IdentError> {
    read(DATA_CSV, "ident1.csv")
}

/// The record regenerated: the CB-1 plant (`J ω' = Ke v - Tf(ω)`, rad/s,
/// classic RK4 with 10 substeps, `v` held) with parameters `plant_si`, in
/// closed loop with the CB-1 PI (`e = r - w1m`, `I += e Ts`,
/// `v = clamp(0.5 e + 20 I, ±10 V)`, `r` = Eq. (20)) on a still carrier; the
/// logged rate is the true rate at the start of each period plus Gaussian
/// noise of std `noise_std` deg/s from the ChaCha8 stream of `noise_seed`
/// (not fed back). Returns `(v, w)`.
///
/// With the truth, `v` equals the shipped record's bit for bit (the noise,
/// drawn by another generator, differs).
pub fn simulate(plant_si: &[f64; 6], noise_std: f64, noise_seed: u64) -> (Vec<f64>, Vec<f64>) {
    use rand::RngExt as _;
    let [j, tc, tsf, ws, delta, bv] = *plant_si;
    let tf = |w: f64| {
        let s = ispkit_core::math::signum0(w);
        (tc + (tsf - tc) * (-(w.abs() / ws).powf(delta)).exp()) * s + bv * w
    };
    let h = TS / SUBSTEPS as f64;
    let mut rng = ispkit_data::seed::rng(noise_seed);
    let (mut w, mut integral) = (0.0f64, 0.0f64);
    let mut vs = Vec::with_capacity(PERIODS);
    let mut ws_out = Vec::with_capacity(PERIODS);
    for k in 0..PERIODS {
        let t = k as f64 * TS;
        let r = crate::signal::eq20(t);
        let w1m = w / D2R;
        let e = r - w1m;
        integral += e * TS;
        let v = (0.5 * e + 20.0 * integral).clamp(-10.0, 10.0);
        let z: f64 = rng.sample(StandardNormal);
        vs.push(v);
        ws_out.push(w1m + noise_std * z);
        let f = |w: f64| (KE * v - tf(w)) / j;
        for _ in 0..SUBSTEPS {
            w = rigid_body::kernel::rk4_step(f, w, h);
        }
    }
    (vs, ws_out)
}

/// A replicate of the record with fresh noise (`noise_seed`), the truth as plant.
pub fn replicate(noise_seed: u64) -> Result<RigidBodyData, IdentError> {
    let (v, w) = simulate(&TRUTH_SI, NOISE_STD, noise_seed);
    let torque: Vec<f64> = v.iter().map(|x| x * KE).collect();
    RigidBodyData::new(torque, w, TS)
}

/// The settings IDENT-1 is solved with: [`FitSettings::default`] (the
/// integral equation-error start, Levenberg–Marquardt with 1 % central
/// differences, the surrogate polish, bias-aware intervals) with the IDENT-1
/// objective.
pub fn settings() -> FitSettings {
    FitSettings {
        objective: objective(),
        substeps: SUBSTEPS,
        ..FitSettings::default()
    }
}

/// Solves IDENT-1 on `data` (the shipped record or a replicate).
pub fn fit(data: &RigidBodyData) -> Result<RigidBodyFit, IdentError> {
    rigid_body::fit(data, form(), &bounds(), &settings())
}

/// The simulation-error problem of IDENT-1 on `data` scored by `objective`:
/// its form and bounds, RK4 with its substeps, no other parameters.
pub fn problem(
    data: &RigidBodyData,
    objective: Objective,
) -> Result<rigid_body::SimulationError, IdentError> {
    rigid_body::SimulationError::new(
        data,
        form(),
        objective,
        bounds(),
        SUBSTEPS,
        RigidBodyParams::default(),
    )
}

/// The segmented RMSE (deg/s) of `data` at parameters `x` (columns' units).
pub fn rmse(data: &RigidBodyData, x: &[f64]) -> Result<f64, IdentError> {
    let p = problem(data, objective())?;
    Ok(crate::optimize::Problem::cost(&p, x))
}

//! The whole controller in one step: velocity loop, notch, bound, NFFCS,
//! MRAC with its adaptive law and safeguards, observer and supervisor
//! (`ispkit_core::controller`, Figs. 1 and 5, Eqs. (7), (18), (21)).

use core::ffi::c_char;

use ispkit_core::controller::{Controller, Measurements};
use ispkit_core::friction::ImprovedStribeckConfig;

use crate::block;
use crate::error::Failure;
use crate::opaque::{self, opaque_storage};
use crate::params::ispkit_controller_params;
use crate::status::ISPKIT_STATUS_NOT_RUN;

/// The controller the C interface runs: the compensator is an improved
/// Stribeck model (every model a scenario can name).
pub type CoreController = Controller<ImprovedStribeckConfig>;

/// The whole controller as its C functions drive it (the blocks' own
/// [`block::Block`] implementations are in `block.rs`).
impl block::Block for CoreController {
    fn reset(&mut self) {
        CoreController::reset(self);
    }
    fn status_bits(&self) -> u32 {
        u32::from(self.output().status.bits())
    }
}

/// Size of an `ispkit_controller` in 64-bit words (it may grow between versions:
/// compile against the header of the library you link).
pub const ISPKIT_CONTROLLER_WORDS: usize = 160;

/// Caller-owned storage of a whole controller: no heap.
///
/// A complete type of fixed size whose fields are private: declare it
/// `static` (or on the stack, zero-initialized with `= {0}`) and initialize
/// it with its `_init` function before any other call.
/// Zeroed or failed storage makes every call a no-op that reports
/// `ISPKIT_STATUS_NOT_RUN`.
#[repr(C)]
pub struct ispkit_controller {
    opaque: [u64; ISPKIT_CONTROLLER_WORDS],
}

opaque_storage!(ispkit_controller, CoreController, 0x6973_706b_6374_726c);

/// `w_obs` is given: it replaces the observer's estimate (which then does
/// not run), as `ispkit replay controller` does with a log's `w_obs` column.
/// A non-finite `w_obs` is ignored and the observer runs.
pub const ISPKIT_INPUT_W_OBS: u32 = 1;

/// What the controller reads at one period, in the controller's units.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[allow(non_snake_case)]
pub struct ispkit_inputs {
    /// Gyro rate of the IAG relative to inertial space `w1`, deg/s.
    pub w1: f64,
    /// IAG rate relative to its carrier (resolver) `w2_hat`, deg/s.
    pub w2: f64,
    /// IAG angle (resolver) `theta2_hat`, deg.
    pub theta2: f64,
    /// Inner elevation gimbal angle `th_e`, deg.
    pub theta_e: f64,
    /// Outer elevation gimbal angle `th_E`, deg.
    pub theta_E: f64,
    /// OAG rate relative to the carrier `w2A_hat`, deg/s.
    pub w2a: f64,
    /// Observed turbulence, deg/s, used when `flags & ISPKIT_INPUT_W_OBS`.
    pub w_obs: f64,
    /// `ISPKIT_INPUT_W_OBS` or 0.
    pub flags: u32,
}

impl ispkit_inputs {
    /// The measured values, as the core's controller reads them.
    #[inline(always)]
    pub fn measurements(&self) -> Measurements {
        Measurements {
            w1: self.w1,
            w2: self.w2,
            theta2: self.theta2,
            theta_e: self.theta_e,
            theta_big_e: self.theta_E,
            w2a: self.w2a,
        }
    }

    /// `w_obs` when `flags` says it is given (`ISPKIT_INPUT_W_OBS`), else
    /// `None`: the observer runs.
    #[inline(always)]
    pub fn given_w_obs(&self) -> Option<f64> {
        (self.flags & ISPKIT_INPUT_W_OBS != 0).then_some(self.w_obs)
    }
}

/// What the controller computed at one period: the columns of
/// `ispkit replay controller`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ispkit_outputs {
    /// Control voltage to the amplifier, V (bounded).
    pub v: f64,
    /// MRAC output, the velocity-loop command, deg/s (`u_ref` in the other modes).
    pub u: f64,
    /// Friction feed-forward voltage, V.
    pub ff: f64,
    /// Observed turbulence, deg/s (0 unless MRAC).
    pub w_obs: f64,
    /// Adaptive parameter `s0` (0 unless MRAC).
    pub s0: f64,
    /// Weight of the supervisor's fallback loop, in `[0, 1]`: the `fallback`
    /// column of `ispkit replay controller`.
    pub fallback_weight: f64,
    /// 1 while the fallback loop has any weight (`fallback_weight > 0`), else 0.
    pub fallback: u32,
    /// Union of the `ISPKIT_STATUS_*` flags of every block that ran.
    pub status: u32,
}

/// Validates `p` for the velocity-loop period `ts_s` (s) and builds the
/// controller at rest in `*c`, as `ispkit replay controller` does: first
/// the compensator model (`compensator.curve.*`), then each block under its
/// scenario path (`controller.pi.*`, ...), then `controller.u_ref` and
/// `controller.mrac_divider`. On failure `*c` is left uninitialized.
///
/// Returns `ISPKIT_OK` or a negative `ISPKIT_ERR_*` code, with a message in
/// `err` naming the field and its accepted range.
///
/// # Safety
/// `c` is NULL or valid for writes of an `ispkit_controller`; `p` is NULL or
/// points to an `ispkit_controller_params`; `err` is NULL or valid for
/// `err_len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_controller_init(
    c: *mut ispkit_controller,
    p: *const ispkit_controller_params,
    ts_s: f64,
    err: *mut c_char,
    err_len: usize,
) -> i32 {
    // SAFETY: forwarded from the caller.
    unsafe { block::init(c, "c", p, err, err_len, |p| build(p, ts_s)) }
}

/// The validation and build of [`ispkit_controller_init`].
pub(crate) fn build(p: &ispkit_controller_params, ts_s: f64) -> Result<CoreController, Failure> {
    crate::sample_time(ts_s)?;
    let (params, curve) = p.to_core()?;
    let model = curve
        .try_build()
        .map_err(Failure::core("compensator.curve"))?;
    validate(&params, ts_s)?;
    params
        .try_build(ts_s, model)
        .map_err(Failure::core("controller"))
}

/// Each block under its scenario path, in the order of
/// `ispkit_sim::scenario::validate_controller`.
fn validate(c: &ispkit_core::controller::ControllerParams, ts: f64) -> Result<(), Failure> {
    use ispkit_core::adaptive_law::LawParams;
    c.pi.try_build(ts).map_err(Failure::core("controller.pi"))?;
    if let Some(n) = &c.notch {
        n.try_build(ts).map_err(Failure::core("controller.notch"))?;
    }
    c.nffcs
        .try_build(ts)
        .map_err(Failure::core("controller.nffcs"))?;
    c.mrac
        .try_build()
        .map_err(Failure::core("controller.mrac"))?;
    match &c.law {
        LawParams::Projection(p) => p
            .try_build()
            .map(|_| ())
            .map_err(Failure::core("controller.law.projection")),
        LawParams::Rls(p) => p
            .try_build()
            .map(|_| ())
            .map_err(Failure::core("controller.law.rls")),
    }?;
    c.observer
        .try_build(ts)
        .map_err(Failure::core("controller.observer"))?;
    c.supervisor
        .try_build(ts)
        .map_err(Failure::core("controller.supervisor"))?;
    Ok(())
}

/// Back to rest (integrator, filters, `s0(0)`, supervisor); the settings stay.
/// Does nothing on a NULL or uninitialized `c`.
///
/// # Safety
/// `c` is NULL or valid for reads and writes of an `ispkit_controller`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_controller_reset(c: *mut ispkit_controller) {
    // SAFETY: forwarded from the caller.
    unsafe { block::reset(c) }
}

/// One velocity-loop period (`ispkit_core::controller::Controller::update`):
/// PI on `e = u_ref - w1` (Fig. 1), with NFFCS; or, in MRAC mode, the observer
/// (Eq. (18), bypassed when `in->flags & ISPKIT_INPUT_W_OBS`), the MRAC on
/// `w2c = w2 + w2a` with reference `u_ref - w_obs` (Eq. (21)) and the velocity
/// loop on `e = u - w2c` (Fig. 5); the notch on `e`, then the bounded PI.
///
/// Never fails: non-finite inputs are held by the blocks and flagged. A NULL
/// `c` or `in`, or a `c` that was not initialized, writes zero outputs with
/// `ISPKIT_STATUS_NOT_RUN`; a NULL `out` makes the call do nothing.
///
/// # Safety
/// `c` is NULL or valid for reads and writes of an `ispkit_controller`; `in`
/// is NULL or points to an `ispkit_inputs`; `out` is NULL or valid for
/// writes of an `ispkit_outputs`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_controller_step(
    c: *mut ispkit_controller,
    r#in: *const ispkit_inputs,
    out: *mut ispkit_outputs,
) {
    // SAFETY: `out` is NULL or valid for writes (caller).
    let Some(out) = (unsafe { out.as_mut() }) else {
        return;
    };
    // SAFETY: forwarded from the caller.
    let controller = unsafe { opaque::value_mut(c) };
    // SAFETY: `in` is NULL or points to inputs (caller).
    let input = unsafe { r#in.as_ref() };
    *out = match (controller, input) {
        (Some(c), Some(i)) => step(c, i),
        _ => ispkit_outputs {
            status: ISPKIT_STATUS_NOT_RUN,
            ..ispkit_outputs::default()
        },
    };
}

/// The Rust side of [`ispkit_controller_step`].
#[inline(always)]
pub fn step(c: &mut CoreController, i: &ispkit_inputs) -> ispkit_outputs {
    let o = c.update(&i.measurements(), i.given_w_obs());
    ispkit_outputs {
        v: o.v,
        u: o.u,
        ff: o.ff,
        w_obs: o.w_obs,
        s0: o.s0,
        fallback_weight: o.fallback,
        fallback: u32::from(o.fallback > 0.0),
        status: u32::from(o.status.bits()),
    }
}

/// Fills `*p` with the defaults: CB-1's controller in PI + NFFCS mode (the
/// default of a scenario's `[controller]` table), the CB-1 friction curve as
/// the compensator, `ts_s = 1e-3`.
///
/// # Safety
/// `p` is NULL or valid for writes of an `ispkit_controller_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_controller_params_default(p: *mut ispkit_controller_params) -> i32 {
    // SAFETY: `p` is NULL or valid for writes (caller).
    unsafe { block::write_default(p, default_params()) }
}

/// The defaults of [`ispkit_controller_params_default`].
pub fn default_params() -> ispkit_controller_params {
    use ispkit_core::friction::{ImprovedStribeckParams, StribeckParams};
    ispkit_controller_params::new(
        &ispkit_core::controller::ControllerParams::default(),
        &ImprovedStribeckParams::uniform(StribeckParams::default()),
        1e-3,
    )
}

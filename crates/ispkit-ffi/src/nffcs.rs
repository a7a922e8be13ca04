//! The nonlinear friction feed-forward compensation (Section II.B, Fig. 1):
//! `ff(k) = ff(k-1) + alpha (gamma Tf(w2_hat, theta2_hat) / Ke - ff(k-1))`
//! with the compensator's improved Stribeck model `Tf`.

use core::ffi::c_char;

use ispkit_core::feedforward::Nffcs;
use ispkit_core::friction::ImprovedStribeckConfig;

use crate::block;
use crate::error::Failure;
use crate::opaque::opaque_storage;
use crate::params::{ispkit_compensator_params, ispkit_nffcs_params};

/// Size of an `ispkit_nffcs` in 64-bit words (it may grow between versions:
/// compile against the header of the library you link).
pub const ISPKIT_NFFCS_WORDS: usize = 56;

/// Caller-owned storage of an NFFCS with its friction model.
///
/// A complete type of fixed size whose fields are private: declare it
/// `static` (or on the stack, zero-initialized with `= {0}`) and initialize
/// it with its `_init` function before any other call.
/// Zeroed or failed storage makes every call a no-op that reports
/// `ISPKIT_STATUS_NOT_RUN`.
#[repr(C)]
pub struct ispkit_nffcs {
    opaque: [u64; ISPKIT_NFFCS_WORDS],
}

opaque_storage!(
    ispkit_nffcs,
    Nffcs<ImprovedStribeckConfig>,
    0x6973_706b_6666_6373
);

/// The defaults: CB-1's feed-forward, `gamma = 0.9`, `Ke = 0.6 N m/V`,
/// `alpha = 0.2`. Returns `ISPKIT_ERR_NULL` for a NULL `p`.
///
/// # Safety
/// `p` is NULL or valid for writes of an `ispkit_nffcs_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_nffcs_params_default(p: *mut ispkit_nffcs_params) -> i32 {
    let d = ispkit_core::feedforward::NffcsParams::default().into();
    // SAFETY: `p` is NULL or valid for writes (caller).
    unsafe { block::write_default(p, d) }
}

/// The default compensator model: CB-1's friction curve in all four
/// sub-movements, no bias. Returns `ISPKIT_ERR_NULL` for a NULL `m`.
///
/// # Safety
/// `m` is NULL or valid for writes of an `ispkit_compensator_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_compensator_params_default(
    m: *mut ispkit_compensator_params,
) -> i32 {
    use ispkit_core::friction::{ImprovedStribeckParams, StribeckParams};
    let d = ImprovedStribeckParams::uniform(StribeckParams::default()).into();
    // SAFETY: `m` is NULL or valid for writes (caller).
    unsafe { block::write_default(m, d) }
}

/// Validates `p` for sample time `ts_s` (s) and the friction model `model`,
/// and builds the compensator at rest in `*b`; errors name the field as
/// `nffcs.gamma`, `compensator.pos_left.coulomb`, ...
///
/// # Safety
/// `b` NULL or valid for writes of an `ispkit_nffcs`; `p` and `model` NULL or
/// valid; `err` NULL or valid for `err_len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_nffcs_init(
    b: *mut ispkit_nffcs,
    p: *const ispkit_nffcs_params,
    model: *const ispkit_compensator_params,
    ts_s: f64,
    err: *mut c_char,
    err_len: usize,
) -> i32 {
    // SAFETY: `model` is NULL or valid (caller).
    let model = unsafe { model.as_ref() };
    let build = |p: &ispkit_nffcs_params| {
        let model = model.ok_or(Failure::Null("model"))?;
        crate::sample_time(ts_s)?;
        let curve = model
            .to_core()
            .try_build()
            .map_err(Failure::core("compensator"))?;
        let config = p
            .to_core("nffcs.smoothing.kind")?
            .try_build(ts_s)
            .map_err(Failure::core("nffcs"))?;
        Ok(Nffcs::new(config, curve))
    };
    // SAFETY: forwarded from the caller.
    unsafe { block::init(b, "b", p, err, err_len, build) }
}

/// Back to rest (output 0). Does nothing on a NULL or uninitialized `b`.
///
/// # Safety
/// `b` is NULL or valid for reads and writes of an `ispkit_nffcs`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_nffcs_reset(b: *mut ispkit_nffcs) {
    // SAFETY: forwarded from the caller.
    unsafe { block::reset(b) }
}

/// One period: the compensation voltage (V) from the relative rate `w2`
/// (deg/s) and the gimbal angle `theta2` (deg). `*status` (if not NULL)
/// receives the flags; a NULL or uninitialized `b` returns 0 with
/// `ISPKIT_STATUS_NOT_RUN`.
///
/// # Safety
/// `b` NULL or valid for reads and writes of an `ispkit_nffcs`; `status`
/// NULL or valid for writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_nffcs_update(
    b: *mut ispkit_nffcs,
    w2: f64,
    theta2: f64,
    status: *mut u32,
) -> f64 {
    // SAFETY: forwarded from the caller.
    unsafe { block::update(b, status, |n: &mut Nffcs<_>| n.update(w2, theta2)) }
}

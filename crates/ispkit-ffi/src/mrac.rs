//! The discrete-time direct MRAC with either adaptive law (Eqs. (7)-(13), 21):
//! `u(k) = -(1/b0) [s0(k) w2(k) - r(k)]`, `s0` adapted by the improved
//! projection algorithm (Eqs. (10)-(11)) or the fading-memory RLS (Eq. (13)) on
//! the prediction error `w2(k) - b0 u(k-1) - w2(k-1) s0(k-1)`.

use core::ffi::c_char;

use ispkit_core::adaptive_law::{AdaptiveLaw, Law, LawParams};
use ispkit_core::mrac::Mrac;

use crate::block;
use crate::error::Failure;
use crate::opaque::{self, opaque_storage};
use crate::params::{ispkit_law_params, ispkit_mrac_params};

/// Size of an `ispkit_mrac` in 64-bit words (it may grow between versions:
/// compile against the header of the library you link).
pub const ISPKIT_MRAC_WORDS: usize = 32;

/// Caller-owned storage of an MRAC with its adaptive law.
///
/// A complete type of fixed size whose fields are private: declare it
/// `static` (or on the stack, zero-initialized with `= {0}`) and initialize
/// it with its `_init` function before any other call.
/// Zeroed or failed storage makes every call a no-op that reports
/// `ISPKIT_STATUS_NOT_RUN`.
#[repr(C)]
pub struct ispkit_mrac {
    opaque: [u64; ISPKIT_MRAC_WORDS],
}

opaque_storage!(ispkit_mrac, Mrac<Law>, 0x6973_706b_6d72_6163);

/// The defaults: `b0 = 1`, no bound on `u` (CB-1). Returns `ISPKIT_ERR_NULL`
/// for a NULL `p`.
///
/// # Safety
/// `p` is NULL or valid for writes of an `ispkit_mrac_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_mrac_params_default(p: *mut ispkit_mrac_params) -> i32 {
    let d = ispkit_core::mrac::MracParams::default().into();
    // SAFETY: `p` is NULL or valid for writes (caller).
    unsafe { block::write_default(p, d) }
}

/// The defaults of a law of kind `kind` (`ISPKIT_LAW_PROJECTION`: the paper's
/// `lambda = 0.99`, `rho(0) = 1`; `ISPKIT_LAW_RLS`: `lambda = 0.95`,
/// `P(0) = 1000`), `s0(0) = 0`, the deployment safeguards. Returns
/// `ISPKIT_ERR_NULL` for a NULL `p`, `ISPKIT_ERR_INVALID_CHOICE` for another
/// kind.
///
/// # Safety
/// `p` is NULL or valid for writes of an `ispkit_law_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_law_params_default(p: *mut ispkit_law_params, kind: u32) -> i32 {
    use ispkit_core::adaptive_law::{ProjectionParams, RlsParams};
    let d = match kind {
        crate::params::ISPKIT_LAW_PROJECTION => LawParams::Projection(ProjectionParams::default()),
        crate::params::ISPKIT_LAW_RLS => LawParams::Rls(RlsParams::default()),
        _ => return crate::error::ISPKIT_ERR_INVALID_CHOICE,
    };
    // SAFETY: `p` is NULL or valid for writes (caller).
    unsafe { block::write_default(p, d.into()) }
}

/// Validates `p` and `law` and builds the MRAC at `k = 0` in `*b`; errors
/// name the field as `mrac.b0`, `law.projection.lambda`, `law.rls.p0`, ...
///
/// # Safety
/// `b` NULL or valid for writes of an `ispkit_mrac`; `p` and `law` NULL or
/// valid; `err` NULL or valid for `err_len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_mrac_init(
    b: *mut ispkit_mrac,
    p: *const ispkit_mrac_params,
    law: *const ispkit_law_params,
    err: *mut c_char,
    err_len: usize,
) -> i32 {
    // SAFETY: `law` is NULL or valid (caller).
    let law = unsafe { law.as_ref() };
    let build = |p: &ispkit_mrac_params| {
        let law = law.ok_or(Failure::Null("law"))?.to_core("law.kind")?;
        let config = p.to_core().try_build().map_err(Failure::core("mrac"))?;
        let law = match &law {
            LawParams::Projection(_) => law.try_build().map_err(Failure::core("law.projection")),
            LawParams::Rls(_) => law.try_build().map_err(Failure::core("law.rls")),
        }?;
        Ok(Mrac::new(config, law))
    };
    // SAFETY: forwarded from the caller.
    unsafe { block::init(b, "b", p, err, err_len, build) }
}

/// Back to `k = 0`, the law's `s0(0)` and gain included. Does nothing on a
/// NULL or uninitialized `b`.
///
/// # Safety
/// `b` is NULL or valid for reads and writes of an `ispkit_mrac`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_mrac_reset(b: *mut ispkit_mrac) {
    // SAFETY: forwarded from the caller.
    unsafe { block::reset(b) }
}

/// One MRAC period, Eq. (7)/(21): the command `u(k)` (deg/s) from the
/// measured rate `w2(k)` and the reference `r(k)` (deg/s): `r = -w` when
/// tracking (Eq. (7)), `r = u_ref - w_obs` in the isolation system (Eq. (21)).
/// `*status` (if not NULL) receives the flags, the law's included; a NULL or
/// uninitialized `b` returns 0 with `ISPKIT_STATUS_NOT_RUN`.
///
/// # Safety
/// `b` NULL or valid for reads and writes of an `ispkit_mrac`; `status` NULL
/// or valid for writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_mrac_update(
    b: *mut ispkit_mrac,
    w2: f64,
    r: f64,
    status: *mut u32,
) -> f64 {
    // SAFETY: forwarded from the caller.
    unsafe { block::update(b, status, |m: &mut Mrac<Law>| m.update(w2, r)) }
}

/// The current estimate `s0(k)`; NaN for a NULL or uninitialized `b`.
///
/// # Safety
/// `b` is NULL or valid for reads of an `ispkit_mrac`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_mrac_s0(b: *const ispkit_mrac) -> f64 {
    // SAFETY: forwarded from the caller.
    unsafe { opaque::value(b) }.map_or(f64::NAN, |m| m.s0())
}

/// The law's gain: `rho(k)` (PA) or `P(k)` (RLS); NaN for a NULL or
/// uninitialized `b`.
///
/// # Safety
/// `b` is NULL or valid for reads of an `ispkit_mrac`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_mrac_gain(b: *const ispkit_mrac) -> f64 {
    // SAFETY: forwarded from the caller.
    unsafe { opaque::value(b) }.map_or(f64::NAN, |m| m.law().gain())
}

//! The PI controller with its bound of control quantity and anti-windup
//! (Fig. 1): `v = clamp(kp e + ki I + ff, v_min, v_max)`, `I += ts e`.

use core::ffi::c_char;

use ispkit_core::pi::Pi;

use crate::block;
use crate::error::Failure;
use crate::opaque::opaque_storage;
use crate::params::ispkit_pi_params;

/// Size of an `ispkit_pi` in 64-bit words (it may grow between versions:
/// compile against the header of the library you link).
pub const ISPKIT_PI_WORDS: usize = 16;

/// Caller-owned storage of a PI controller.
///
/// A complete type of fixed size whose fields are private: declare it
/// `static` (or on the stack, zero-initialized with `= {0}`) and initialize
/// it with its `_init` function before any other call.
/// Zeroed or failed storage makes every call a no-op that reports
/// `ISPKIT_STATUS_NOT_RUN`.
#[repr(C)]
pub struct ispkit_pi {
    opaque: [u64; ISPKIT_PI_WORDS],
}

opaque_storage!(ispkit_pi, Pi, 0x6973_706b_5f70_6931);

/// The defaults: CB-1's PI, `kp = 0.5 V/(deg/s)`, `ki = 20 V/deg`, bound
/// `±10 V`, conditional anti-windup. Returns `ISPKIT_ERR_NULL` for a NULL `p`.
///
/// # Safety
/// `p` is NULL or valid for writes of an `ispkit_pi_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_pi_params_default(p: *mut ispkit_pi_params) -> i32 {
    // SAFETY: `p` is NULL or valid for writes (caller).
    unsafe { block::write_default(p, ispkit_core::pi::PiParams::default().into()) }
}

/// Validates `p` for sample time `ts_s` (s) and builds the PI at rest in
/// `*b`; errors name the field as `pi.kp`, ...
///
/// # Safety
/// `b` NULL or valid for writes of an `ispkit_pi`; `p` NULL or valid; `err`
/// NULL or valid for `err_len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_pi_init(
    b: *mut ispkit_pi,
    p: *const ispkit_pi_params,
    ts_s: f64,
    err: *mut c_char,
    err_len: usize,
) -> i32 {
    let build = |p: &ispkit_pi_params| {
        crate::sample_time(ts_s)?;
        let params = p.to_core("pi.anti_windup")?;
        Ok(Pi::new(
            params.try_build(ts_s).map_err(Failure::core("pi"))?,
        ))
    };
    // SAFETY: forwarded from the caller.
    unsafe { block::init(b, "b", p, err, err_len, build) }
}

/// Back to rest (zero integral). Does nothing on a NULL or uninitialized `b`.
///
/// # Safety
/// `b` is NULL or valid for reads and writes of an `ispkit_pi`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_pi_reset(b: *mut ispkit_pi) {
    // SAFETY: forwarded from the caller.
    unsafe { block::reset(b) }
}

/// One period: the bounded voltage `v` (V) from the error `e` (deg/s) and
/// the feed-forward `ff` (V). `*status` (if not NULL) receives the flags;
/// a NULL or uninitialized `b` returns 0 with `ISPKIT_STATUS_NOT_RUN`.
///
/// # Safety
/// `b` is NULL or valid for reads and writes of an `ispkit_pi`; `status` is
/// NULL or valid for writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_pi_update(
    b: *mut ispkit_pi,
    e: f64,
    ff: f64,
    status: *mut u32,
) -> f64 {
    // SAFETY: forwarded from the caller.
    unsafe { block::update(b, status, |pi: &mut Pi| pi.update(e, ff)) }
}

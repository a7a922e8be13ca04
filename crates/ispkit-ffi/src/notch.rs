//! The notch filter on the velocity error (Fig. 1): a biquad from the
//! analog notch `(s^2 + 2 zeta_z w0 s + w0^2) / (s^2 + 2 zeta_p w0 s + w0^2)`,
//! bilinear transform pre-warped at the centre.

use core::ffi::c_char;

use ispkit_core::filter::Notch;

use crate::block;
use crate::error::Failure;
use crate::opaque::opaque_storage;
use crate::params::ispkit_notch_params;

/// Size of an `ispkit_notch` in 64-bit words (it may grow between versions:
/// compile against the header of the library you link).
pub const ISPKIT_NOTCH_WORDS: usize = 16;

/// Caller-owned storage of a notch filter.
///
/// A complete type of fixed size whose fields are private: declare it
/// `static` (or on the stack, zero-initialized with `= {0}`) and initialize
/// it with its `_init` function before any other call.
/// Zeroed or failed storage makes every call a no-op that reports
/// `ISPKIT_STATUS_NOT_RUN`.
#[repr(C)]
pub struct ispkit_notch {
    opaque: [u64; ISPKIT_NOTCH_WORDS],
}

opaque_storage!(ispkit_notch, Notch, 0x6973_706b_6e74_6368);

/// The defaults: the paper platform's notch on its 180 Hz structural mode,
/// 60 Hz wide, 20 dB deep. Returns `ISPKIT_ERR_NULL` for a NULL `p`.
///
/// # Safety
/// `p` is NULL or valid for writes of an `ispkit_notch_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_notch_params_default(p: *mut ispkit_notch_params) -> i32 {
    let d = ispkit_notch_params {
        center_hz: 180.0,
        width_hz: 60.0,
        depth_db: 20.0,
    };
    // SAFETY: `p` is NULL or valid for writes (caller).
    unsafe { block::write_default(p, d) }
}

/// Validates `p` for sample time `ts_s` (s) and builds the filter at rest in
/// `*b`; errors name the field as `notch.center_hz`, ...
///
/// # Safety
/// `b` NULL or valid for writes of an `ispkit_notch`; `p` NULL or valid;
/// `err` NULL or valid for `err_len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_notch_init(
    b: *mut ispkit_notch,
    p: *const ispkit_notch_params,
    ts_s: f64,
    err: *mut c_char,
    err_len: usize,
) -> i32 {
    let build = |p: &ispkit_notch_params| {
        crate::sample_time(ts_s)?;
        let config = p
            .to_core()
            .try_build(ts_s)
            .map_err(Failure::core("notch"))?;
        Ok(Notch::new(config))
    };
    // SAFETY: forwarded from the caller.
    unsafe { block::init(b, "b", p, err, err_len, build) }
}

/// Back to rest. Does nothing on a NULL or uninitialized `b`.
///
/// # Safety
/// `b` is NULL or valid for reads and writes of an `ispkit_notch`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_notch_reset(b: *mut ispkit_notch) {
    // SAFETY: forwarded from the caller.
    unsafe { block::reset(b) }
}

/// One sample `x -> y` (a non-finite `x` holds the state, flagged).
/// `*status` (if not NULL) receives the flags; a NULL or uninitialized `b`
/// returns 0 with `ISPKIT_STATUS_NOT_RUN`.
///
/// # Safety
/// `b` NULL or valid for reads and writes of an `ispkit_notch`; `status`
/// NULL or valid for writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_notch_update(
    b: *mut ispkit_notch,
    x: f64,
    status: *mut u32,
) -> f64 {
    // SAFETY: forwarded from the caller.
    unsafe { block::update(b, status, |n: &mut Notch| n.update(x)) }
}

//! The streaming isolation meter, Eq. (1): `phi = max|w1| / max|w|` over a
//! window of stable operation.

use core::ffi::c_char;

use ispkit_core::Error;
use ispkit_core::isolation::{IsolationMeter, IsolationParams};

use crate::block;
use crate::error::{Failure, ISPKIT_ERR_NO_RESULT, ISPKIT_ERR_NULL, ISPKIT_OK};
use crate::opaque::{self, opaque_storage};

/// Size of an `ispkit_isolation` in 64-bit words (it may grow between versions:
/// compile against the header of the library you link).
pub const ISPKIT_ISOLATION_WORDS: usize = 20;

/// Caller-owned storage of an isolation meter.
///
/// A complete type of fixed size whose fields are private: declare it
/// `static` (or on the stack, zero-initialized with `= {0}`) and initialize
/// it with its `_init` function before any other call.
/// Zeroed or failed storage makes every call a no-op that reports
/// `ISPKIT_STATUS_NOT_RUN`.
#[repr(C)]
pub struct ispkit_isolation {
    opaque: [u64; ISPKIT_ISOLATION_WORDS],
}

opaque_storage!(ispkit_isolation, IsolationMeter, 0x6973_706b_6973_6f6c);

/// `length` of a window that runs to the end of the record.
pub const ISPKIT_ISOLATION_UNTIL_END: u64 = u64::MAX;

/// The measurement window, in samples.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ispkit_isolation_params {
    /// Samples skipped before measuring (the transient).
    pub settle: u64,
    /// Samples measured, `>= 1`, or `ISPKIT_ISOLATION_UNTIL_END`.
    pub length: u64,
}

/// Eq. (1) with the window and extrema it used.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ispkit_isolation_report {
    /// Isolation `phi`, a fraction (not %); NaN when there is none yet.
    pub phi: f64,
    /// `rms(w1) / rms(w)` over the same samples; NaN when not finite.
    pub rms_ratio: f64,
    /// `|w1|_max`, in the unit of the inputs.
    pub max_w1: f64,
    /// `|w|_max`, in the unit of the inputs.
    pub max_w: f64,
    /// Samples measured.
    pub samples: u64,
    /// Non-finite samples skipped inside the window.
    pub rejected: u64,
}

/// The defaults: no transient, to the end of the record. Returns
/// `ISPKIT_ERR_NULL` for a NULL `p`.
///
/// # Safety
/// `p` is NULL or valid for writes of an `ispkit_isolation_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_isolation_params_default(p: *mut ispkit_isolation_params) -> i32 {
    let d = ispkit_isolation_params {
        settle: 0,
        length: ISPKIT_ISOLATION_UNTIL_END,
    };
    // SAFETY: `p` is NULL or valid for writes (caller).
    unsafe { block::write_default(p, d) }
}

/// A sample count that must fit the platform's `usize`.
fn samples(field: &'static str, n: u64) -> Result<usize, Failure> {
    usize::try_from(n).map_err(|_| Failure::Core {
        prefix: "isolation",
        error: Error::OutOfRange {
            field,
            value: n as f64,
            min: 0.0,
            max: usize::MAX as f64,
            inclusive: true,
        },
    })
}

/// Validates the window and builds an empty meter in `*b`; errors name the
/// field as `isolation.length`, ...
///
/// # Safety
/// `b` NULL or valid for writes of an `ispkit_isolation`; `p` NULL or valid;
/// `err` NULL or valid for `err_len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_isolation_init(
    b: *mut ispkit_isolation,
    p: *const ispkit_isolation_params,
    err: *mut c_char,
    err_len: usize,
) -> i32 {
    let build = |p: &ispkit_isolation_params| {
        let length = match p.length {
            ISPKIT_ISOLATION_UNTIL_END => None,
            n => Some(samples("length", n)?),
        };
        let params = IsolationParams {
            settle: samples("settle", p.settle)?,
            length,
        };
        let config = params.try_build().map_err(Failure::core("isolation"))?;
        Ok(IsolationMeter::new(config))
    };
    // SAFETY: forwarded from the caller.
    unsafe { block::init(b, "b", p, err, err_len, build) }
}

/// Forgets everything measured. Does nothing on a NULL or uninitialized `b`.
///
/// # Safety
/// `b` is NULL or valid for reads and writes of an `ispkit_isolation`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_isolation_reset(b: *mut ispkit_isolation) {
    // SAFETY: forwarded from the caller.
    unsafe { block::reset(b) }
}

/// Offers one sample: `w1` the platform's inertial rate, `w` the carrier's
/// turbulence, same unit. `*status` (if not NULL) receives the flags; a NULL
/// or uninitialized `b` only reports `ISPKIT_STATUS_NOT_RUN`.
///
/// # Safety
/// `b` NULL or valid for reads and writes of an `ispkit_isolation`; `status`
/// NULL or valid for writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_isolation_update(
    b: *mut ispkit_isolation,
    w1: f64,
    w: f64,
    status: *mut u32,
) {
    // SAFETY: forwarded from the caller.
    unsafe { block::update(b, status, |m: &mut IsolationMeter| m.update(w1, w)) }
}

/// Eq. (1) so far into `*report`. Returns `ISPKIT_OK`, `ISPKIT_ERR_NO_RESULT`
/// (nothing measured yet, or `|w|_max = 0`: `phi` is NaN, the counts are
/// filled) or `ISPKIT_ERR_NULL` (`b` NULL or uninitialized, or `report` NULL).
///
/// # Safety
/// `b` NULL or valid for reads of an `ispkit_isolation`; `report` NULL or
/// valid for writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_isolation_result(
    b: *const ispkit_isolation,
    report: *mut ispkit_isolation_report,
) -> i32 {
    // SAFETY: forwarded from the caller.
    let meter = unsafe { opaque::value(b) };
    // SAFETY: `report` is NULL or valid for writes (caller).
    let out = unsafe { report.as_mut() };
    let (Some(m), Some(out)) = (meter, out) else {
        return ISPKIT_ERR_NULL;
    };
    let phi = m.isolation();
    *out = ispkit_isolation_report {
        phi: phi.unwrap_or(f64::NAN),
        rms_ratio: m.rms_ratio().unwrap_or(f64::NAN),
        max_w1: m.max_w1(),
        max_w: m.max_w(),
        samples: m.samples() as u64,
        rejected: m.rejected() as u64,
    };
    if phi.is_some() {
        ISPKIT_OK
    } else {
        ISPKIT_ERR_NO_RESULT
    }
}

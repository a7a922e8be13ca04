//! The turbulence observer, Eq. (18): `w_obs = (w1 - w2_hat) /
//! (cos th_e cos th_E - sin th_e sin th_E) - w2A_hat`, each measured value
//! filtered first.

use core::ffi::c_char;

use ispkit_core::observer::{Observer, ObserverInput};

use crate::block;
use crate::error::Failure;
use crate::opaque::opaque_storage;
use crate::params::{ObserverFields, ispkit_observer_params};
use crate::status::ISPKIT_STATUS_NOT_RUN;

/// Size of an `ispkit_observer` in 64-bit words (it may grow between versions:
/// compile against the header of the library you link).
pub const ISPKIT_OBSERVER_WORDS: usize = 32;

/// Caller-owned storage of a turbulence observer.
///
/// A complete type of fixed size whose fields are private: declare it
/// `static` (or on the stack, zero-initialized with `= {0}`) and initialize
/// it with its `_init` function before any other call.
/// Zeroed or failed storage makes every call a no-op that reports
/// `ISPKIT_STATUS_NOT_RUN`.
#[repr(C)]
pub struct ispkit_observer {
    opaque: [u64; ISPKIT_OBSERVER_WORDS],
}

opaque_storage!(ispkit_observer, Observer, 0x6973_706b_6f62_7372);

/// One sample of the observer's measured values.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[allow(non_snake_case)]
pub struct ispkit_observer_input {
    /// Gyro rate `w1`, deg/s.
    pub w1: f64,
    /// IAG resolver rate `w2_hat`, deg/s.
    pub w2: f64,
    /// IEG angle `th_e`, deg.
    pub theta_e: f64,
    /// OEG angle `th_E`, deg.
    pub theta_E: f64,
    /// OAG resolver rate `w2A_hat`, deg/s.
    pub w2a: f64,
}

/// The defaults: Eq. (18) as printed (no filters), `min_denominator = 0.1`,
/// `output_bound = 1000 deg/s`. Returns `ISPKIT_ERR_NULL` for a NULL `p`.
///
/// # Safety
/// `p` is NULL or valid for writes of an `ispkit_observer_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_observer_params_default(p: *mut ispkit_observer_params) -> i32 {
    let d = ispkit_core::observer::ObserverParams::default().into();
    // SAFETY: `p` is NULL or valid for writes (caller).
    unsafe { block::write_default(p, d) }
}

/// Validates `p` for sample time `ts_s` (s) and builds the observer at rest
/// in `*b`; errors name the field as `observer.w1_filter.alpha`, ...
///
/// # Safety
/// `b` NULL or valid for writes of an `ispkit_observer`; `p` NULL or valid;
/// `err` NULL or valid for `err_len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_observer_init(
    b: *mut ispkit_observer,
    p: *const ispkit_observer_params,
    ts_s: f64,
    err: *mut c_char,
    err_len: usize,
) -> i32 {
    let build = |p: &ispkit_observer_params| {
        crate::sample_time(ts_s)?;
        let params = p.to_core(&ObserverFields {
            kinds: [
                "observer.w1_filter.kind",
                "observer.w2_filter.kind",
                "observer.w2a_filter.kind",
                "observer.theta_e_filter.kind",
                "observer.theta_big_e_filter.kind",
            ],
        })?;
        let config = params.try_build(ts_s).map_err(Failure::core("observer"))?;
        Ok(Observer::new(config))
    };
    // SAFETY: forwarded from the caller.
    unsafe { block::init(b, "b", p, err, err_len, build) }
}

/// Back to rest. Does nothing on a NULL or uninitialized `b`.
///
/// # Safety
/// `b` is NULL or valid for reads and writes of an `ispkit_observer`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_observer_reset(b: *mut ispkit_observer) {
    // SAFETY: forwarded from the caller.
    unsafe { block::reset(b) }
}

/// One sample: `w_obs` (deg/s), Eq. (18). `*status` (if not NULL) receives
/// the flags; a NULL `b`, `in` or uninitialized `b` returns 0 with
/// `ISPKIT_STATUS_NOT_RUN`.
///
/// # Safety
/// `b` NULL or valid for reads and writes of an `ispkit_observer`; `in` NULL
/// or valid; `status` NULL or valid for writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_observer_update(
    b: *mut ispkit_observer,
    r#in: *const ispkit_observer_input,
    status: *mut u32,
) -> f64 {
    // SAFETY: `in` is NULL or valid (caller).
    let Some(i) = (unsafe { r#in.as_ref() }) else {
        // SAFETY: forwarded from the caller.
        unsafe { block::write_status(status, ISPKIT_STATUS_NOT_RUN) };
        return 0.0;
    };
    let input = ObserverInput {
        w1: i.w1,
        w2: i.w2,
        theta_e: i.theta_e,
        theta_big_e: i.theta_E,
        w2a: i.w2a,
    };
    // SAFETY: forwarded from the caller.
    unsafe { block::update(b, status, |o: &mut Observer| o.update(&input)) }
}

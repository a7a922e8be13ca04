#![doc = include_str!("../README.md")]
#![cfg_attr(not(feature = "std"), no_std)]
// The exported types carry their C names (`ispkit_controller`, ...), so that
// the generated header reads as C.
#![allow(non_camel_case_types)]

pub mod controller;
pub mod error;
pub mod isolation;
pub mod mrac;
pub mod nffcs;
pub mod notch;
pub mod observer;
mod opaque;
pub mod params;
pub mod pi;
pub mod scenario;
pub mod status;

use error::Failure;
use ispkit_core::Error;
use opaque::Opaque;

/// Checks a sample time in seconds: finite and positive, as the core does.
pub(crate) fn sample_time(ts_s: f64) -> Result<(), Failure> {
    let error = if !ts_s.is_finite() {
        Error::NonFinite("ts_s")
    } else if ts_s <= 0.0 {
        Error::OutOfRange {
            field: "ts_s",
            value: ts_s,
            min: 0.0,
            max: f64::INFINITY,
            inclusive: false,
        }
    } else {
        return Ok(());
    };
    Err(Failure::Core { prefix: "", error })
}

/// The common body of every `_init`: NULL checks, the storage marked
/// uninitialized, then built by `build` from the parameters.
///
/// # Safety
/// `storage` NULL or valid for writes of `S`; `params` NULL or valid.
pub(crate) unsafe fn init<S: Opaque, P>(
    storage: *mut S,
    params: *const P,
    build: impl FnOnce(&P) -> Result<S::Value, Failure>,
) -> Result<(), Failure> {
    if storage.is_null() {
        return Err(Failure::Null("b"));
    }
    // SAFETY: non-NULL and valid for writes (caller).
    unsafe { opaque::clear(storage) };
    // SAFETY: NULL or valid (caller).
    let params = unsafe { params.as_ref() }.ok_or(Failure::Null("p"))?;
    let value = build(params)?;
    // SAFETY: non-NULL and valid for writes (caller).
    unsafe { opaque::put(storage, value) };
    Ok(())
}

/// Writes a `_params_default` result.
///
/// # Safety
/// `p` NULL or valid for writes of `T`.
pub(crate) unsafe fn write_default<T>(p: *mut T, value: T) -> i32 {
    // SAFETY: NULL or valid for writes (caller).
    match unsafe { p.as_mut() } {
        Some(p) => {
            *p = value;
            error::ISPKIT_OK
        }
        None => error::ISPKIT_ERR_NULL,
    }
}

/// Writes an `_update`'s flags where the caller asked for them.
///
/// # Safety
/// `status` NULL or valid for writes.
pub(crate) unsafe fn write_status(status: *mut u32, bits: u32) {
    // SAFETY: NULL or valid for writes (caller).
    if let Some(s) = unsafe { status.as_mut() } {
        *s = bits;
    }
}

#[cfg(all(not(feature = "std"), not(test), feature = "panic-handler"))]
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    loop {}
}

#![doc = include_str!("../README.md")]
#![cfg_attr(not(feature = "std"), no_std)]
// The exported types carry their C names (`ispkit_controller`, ...), so that
// the generated header reads as C.
#![allow(non_camel_case_types)]

mod block;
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

#[cfg(all(not(feature = "std"), not(test), feature = "panic-handler"))]
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    loop {}
}

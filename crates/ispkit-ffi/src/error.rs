//! Return codes and the error messages written into the caller's buffer.
//!
//! Every fallible function returns [`ISPKIT_OK`] (0) or one of the negative
//! codes below, and writes a message into `err` (at most `err_len` bytes,
//! always NUL-terminated, cut short if it does not fit; `err` may be NULL).
//! A core validation error reads exactly as the Rust validation's: the
//! field's scenario path, then the core message with the accepted range,
//! e.g. "`controller.pi.kp`: `kp` = -1 is outside the accepted range [0, inf)".

use core::ffi::c_char;
use core::fmt::{self, Write};

use ispkit_core::Error;

/// Success.
pub const ISPKIT_OK: i32 = 0;
/// A required pointer argument was NULL.
pub const ISPKIT_ERR_NULL: i32 = -1;
/// A field is NaN or infinite.
pub const ISPKIT_ERR_NON_FINITE: i32 = -2;
/// A field lies outside its accepted range.
pub const ISPKIT_ERR_OUT_OF_RANGE: i32 = -3;
/// Two fields contradict each other (e.g. `v_min >= v_max`).
pub const ISPKIT_ERR_INCONSISTENT: i32 = -4;
/// A selector field (`mode`, `kind`, `anti_windup`) has no such value.
pub const ISPKIT_ERR_INVALID_CHOICE: i32 = -5;
/// A scenario or model file could not be read or parsed.
pub const ISPKIT_ERR_SCENARIO: i32 = -6;
/// The call needs the `std` feature, which this build of the library lacks.
pub const ISPKIT_ERR_UNSUPPORTED: i32 = -7;
/// A result is not available yet (the isolation meter has measured nothing).
pub const ISPKIT_ERR_NO_RESULT: i32 = -8;

/// Why a call was refused.
#[derive(Debug)]
pub(crate) enum Failure {
    /// A core block rejected its parameters; `prefix` is the block's path.
    Core { prefix: &'static str, error: Error },
    /// A selector field has a value that selects nothing.
    Choice {
        field: &'static str,
        value: u32,
        accepted: &'static str,
    },
    /// A required pointer was NULL.
    Null(&'static str),
    /// A scenario could not be read (its message names file and key).
    #[cfg(feature = "std")]
    Scenario(std::string::String),
    /// A call that needs `std`.
    #[cfg(not(feature = "std"))]
    Unsupported(&'static str),
}

impl Failure {
    /// A core error under the scenario path `prefix` ("" for none).
    pub(crate) fn core(prefix: &'static str) -> impl Fn(Error) -> Failure {
        move |error| Failure::Core { prefix, error }
    }

    /// The return code.
    pub(crate) fn code(&self) -> i32 {
        match self {
            Failure::Core { error, .. } => match error {
                Error::NonFinite(_) => ISPKIT_ERR_NON_FINITE,
                Error::OutOfRange { .. } => ISPKIT_ERR_OUT_OF_RANGE,
                Error::Inconsistent { .. } => ISPKIT_ERR_INCONSISTENT,
            },
            Failure::Choice { .. } => ISPKIT_ERR_INVALID_CHOICE,
            Failure::Null(_) => ISPKIT_ERR_NULL,
            #[cfg(feature = "std")]
            Failure::Scenario(_) => ISPKIT_ERR_SCENARIO,
            #[cfg(not(feature = "std"))]
            Failure::Unsupported(_) => ISPKIT_ERR_UNSUPPORTED,
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            // The form of `ispkit_sim::SimError::core`: "`prefix.field`: message".
            Failure::Core { prefix, error } => {
                // The core message names the field inside its block.
                let field = match *error {
                    Error::NonFinite(field) => field,
                    Error::OutOfRange { field, .. } => field,
                    Error::Inconsistent { field, .. } => field,
                };
                if prefix.is_empty() {
                    write!(f, "{error}")
                } else {
                    write!(f, "`{prefix}.{field}`: {error}")
                }
            }
            Failure::Choice {
                field,
                value,
                accepted,
            } => write!(f, "`{field}` = {value} is not one of {accepted}"),
            Failure::Null(argument) => write!(f, "`{argument}` is a NULL pointer"),
            #[cfg(feature = "std")]
            Failure::Scenario(message) => f.write_str(message),
            #[cfg(not(feature = "std"))]
            Failure::Unsupported(call) => {
                write!(f, "`{call}` needs the library's `std` feature")
            }
        }
    }
}

/// A C buffer being filled: keeps one byte for the NUL, drops what does not
/// fit (at a character boundary, so the text stays UTF-8).
struct Buffer<'a> {
    bytes: &'a mut [u8],
    used: usize,
}

impl Write for Buffer<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = self.bytes.len().saturating_sub(1).saturating_sub(self.used);
        let mut n = s.len().min(room);
        while !s.is_char_boundary(n) {
            n -= 1;
        }
        if let (Some(dst), Some(src)) = (
            self.bytes.get_mut(self.used..self.used + n),
            s.as_bytes().get(..n),
        ) {
            dst.copy_from_slice(src);
            self.used += n;
        }
        Ok(())
    }
}

/// Writes `message` into the caller's buffer `err` of `err_len` bytes
/// (nothing when `err` is NULL or `err_len` is 0).
///
/// # Safety
/// `err` is NULL or valid for writes of `err_len` bytes.
pub(crate) unsafe fn write_message(err: *mut c_char, err_len: usize, message: &dyn fmt::Display) {
    if err.is_null() || err_len == 0 {
        return;
    }
    // SAFETY: the caller guarantees `err` is valid for `err_len` bytes; u8
    // and c_char have the same size and any bit pattern is valid for both.
    let bytes = unsafe { core::slice::from_raw_parts_mut(err.cast::<u8>(), err_len) };
    let mut buffer = Buffer { bytes, used: 0 };
    let _ = write!(buffer, "{message}");
    let end = buffer.used;
    if let Some(b) = buffer.bytes.get_mut(end) {
        *b = 0;
    }
}

/// Turns a result into a return code, writing the message (or an empty
/// string on success).
///
/// # Safety
/// As [`write_message`].
pub(crate) unsafe fn finish(result: Result<(), Failure>, err: *mut c_char, err_len: usize) -> i32 {
    match result {
        Ok(()) => {
            // SAFETY: forwarded from the caller.
            unsafe { write_message(err, err_len, &"") };
            ISPKIT_OK
        }
        Err(f) => {
            // SAFETY: forwarded from the caller.
            unsafe { write_message(err, err_len, &f) };
            f.code()
        }
    }
}

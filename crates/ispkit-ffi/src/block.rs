//! The bodies every block's C functions share: `_params_default` writes the
//! defaults, `_init` checks its pointers and builds the block into its
//! storage, `_reset` and `_update` run an initialized block and do nothing
//! (`ISPKIT_STATUS_NOT_RUN`) on a NULL or uninitialized one. Each block's
//! file keeps what is its own: its parameters, its build, its inputs.

use core::ffi::c_char;

use ispkit_core::adaptive_law::Law;
use ispkit_core::feedforward::Nffcs;
use ispkit_core::filter::Notch;
use ispkit_core::friction::ImprovedStribeckConfig;
use ispkit_core::isolation::IsolationMeter;
use ispkit_core::mrac::Mrac;
use ispkit_core::observer::Observer;
use ispkit_core::pi::Pi;

use crate::error::{self, Failure, finish};
use crate::opaque::{self, Opaque};
use crate::status::ISPKIT_STATUS_NOT_RUN;

/// A core block as its C functions drive it.
pub(crate) trait Block {
    /// Back to rest; the settings stay.
    fn reset(&mut self);
    /// The flags of the last period, as the `ISPKIT_STATUS_*` bits.
    fn status_bits(&self) -> u32;
}

/// Implements [`Block`] by the block's own `reset` and `status`.
macro_rules! block {
    ($($block:ty),+ $(,)?) => {
        $(impl Block for $block {
            fn reset(&mut self) {
                <$block>::reset(self);
            }
            fn status_bits(&self) -> u32 {
                u32::from(<$block>::status(self).bits())
            }
        })+
    };
}

block!(
    Pi,
    Notch,
    Nffcs<ImprovedStribeckConfig>,
    Mrac<Law>,
    Observer,
    IsolationMeter,
);

/// Writes a `_params_default` result: `ISPKIT_OK`, or `ISPKIT_ERR_NULL`
/// for a NULL `p`.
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

/// The body of every `_init`: NULL checks (the storage's argument is named
/// `storage_name` in the message), the storage marked uninitialized, then
/// built by `build` from the parameters; the return code, with the message
/// in `err`. On failure the storage is left uninitialized.
///
/// # Safety
/// `storage` NULL or valid for writes of `S`; `params` NULL or valid; `err`
/// NULL or valid for `err_len` bytes.
pub(crate) unsafe fn init<S: Opaque, P>(
    storage: *mut S,
    storage_name: &'static str,
    params: *const P,
    err: *mut c_char,
    err_len: usize,
    build: impl FnOnce(&P) -> Result<S::Value, Failure>,
) -> i32 {
    let result = (|| {
        if storage.is_null() {
            return Err(Failure::Null(storage_name));
        }
        // SAFETY: non-NULL and valid for writes (caller).
        unsafe { opaque::clear(storage) };
        // SAFETY: NULL or valid (caller).
        let params = unsafe { params.as_ref() }.ok_or(Failure::Null("p"))?;
        let value = build(params)?;
        // SAFETY: non-NULL and valid for writes (caller).
        unsafe { opaque::put(storage, value) };
        Ok(())
    })();
    // SAFETY: forwarded from the caller.
    unsafe { finish(result, err, err_len) }
}

/// The body of every `_reset`: the block back to rest; nothing on a NULL or
/// uninitialized storage.
///
/// # Safety
/// `storage` NULL or valid for reads and writes of `S`.
pub(crate) unsafe fn reset<S: Opaque>(storage: *mut S)
where
    S::Value: Block,
{
    // SAFETY: forwarded from the caller.
    if let Some(block) = unsafe { opaque::value_mut(storage) } {
        block.reset();
    }
}

/// The body of every `_update`: one period `run` of the block, its flags
/// into `*status` (if not NULL); a NULL or uninitialized storage runs
/// nothing and returns zero with `ISPKIT_STATUS_NOT_RUN`.
///
/// # Safety
/// `storage` NULL or valid for reads and writes of `S`; `status` NULL or
/// valid for writes.
pub(crate) unsafe fn update<S: Opaque, R: Default>(
    storage: *mut S,
    status: *mut u32,
    run: impl FnOnce(&mut S::Value) -> R,
) -> R
where
    S::Value: Block,
{
    // SAFETY: forwarded from the caller.
    let (out, bits) = match unsafe { opaque::value_mut(storage) } {
        Some(block) => {
            let out = run(block);
            (out, block.status_bits())
        }
        None => (R::default(), ISPKIT_STATUS_NOT_RUN),
    };
    // SAFETY: forwarded from the caller.
    unsafe { write_status(status, bits) };
    out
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

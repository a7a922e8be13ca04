//! Caller-owned storage for a block: a C struct of fixed size whose bytes hold
//! a tag and the Rust value, so firmware can allocate it statically.

use core::mem::{MaybeUninit, align_of, needs_drop, size_of};

/// A C storage type and the Rust value it holds.
///
/// # Safety
/// `Self` must be a `#[repr(C)]` struct of plain words (any bit pattern
/// valid), owned by the caller, that the Rust side alone reads and writes.
pub(crate) unsafe trait Opaque: Sized {
    /// The value stored.
    type Value;
    /// The tag of an initialized storage of this type.
    const TAG: u64;
}

/// The layout inside the storage: the tag, then the value.
#[repr(C)]
struct Slot<T> {
    tag: u64,
    value: MaybeUninit<T>,
}

/// Checked at compile time, for every storage type used: the value fits and
/// is aligned, and it needs no destructor (the caller frees the bytes).
const fn check<S: Opaque>() {
    assert!(size_of::<Slot<S::Value>>() <= size_of::<S>());
    assert!(align_of::<Slot<S::Value>>() <= align_of::<S>());
    assert!(!needs_drop::<S::Value>());
}

/// Stores `value` in `*storage` and marks it initialized.
///
/// # Safety
/// `storage` is non-NULL, aligned and valid for writes of `S`.
pub(crate) unsafe fn put<S: Opaque>(storage: *mut S, value: S::Value) {
    const { check::<S>() };
    let slot = storage.cast::<Slot<S::Value>>();
    // SAFETY: the slot fits in and is aligned like `S` (checked above), and
    // `storage` is valid for writes of `S`.
    unsafe {
        (*slot).value = MaybeUninit::new(value);
        (*slot).tag = S::TAG;
    }
}

/// Marks `*storage` uninitialized (a failed `_init` leaves it so).
///
/// # Safety
/// As [`put`].
pub(crate) unsafe fn clear<S: Opaque>(storage: *mut S) {
    const { check::<S>() };
    let slot = storage.cast::<Slot<S::Value>>();
    // SAFETY: as in `put`; only the tag word is written.
    unsafe { (*slot).tag = 0 };
}

/// The slot in `*storage`, or `None` when `storage` is NULL or was not
/// initialized by a successful `_init`.
///
/// # Safety
/// `storage` is NULL or aligned and valid for reads of `S`; its bytes were
/// zeroed (static storage) or written by this library (an `_init`).
unsafe fn initialized<S: Opaque>(storage: *const S) -> Option<*const Slot<S::Value>> {
    const { check::<S>() };
    if storage.is_null() {
        return None;
    }
    let slot = storage.cast::<Slot<S::Value>>();
    // SAFETY: `storage` is valid (caller); the tag is a plain word at offset 0.
    if unsafe { (*slot).tag } != S::TAG {
        return None;
    }
    Some(slot)
}

/// The value in `*storage`, or `None` when `storage` is NULL or was not
/// initialized by a successful `_init`.
///
/// # Safety
/// `storage` is NULL or aligned and valid for reads and writes of `S`, with
/// no other reference to it alive; its bytes were zeroed (static storage) or
/// written by this library (an `_init`).
pub(crate) unsafe fn value_mut<'a, S: Opaque>(storage: *mut S) -> Option<&'a mut S::Value> {
    // SAFETY: forwarded from the caller.
    let slot = unsafe { initialized(storage) }?.cast_mut();
    // SAFETY: the tag is only set by `put`, right after writing a value; the
    // pointer is `storage`, valid for writes (caller).
    Some(unsafe { (*slot).value.assume_init_mut() })
}

/// Read-only [`value_mut`].
///
/// # Safety
/// As [`value_mut`], for reads.
pub(crate) unsafe fn value<'a, S: Opaque>(storage: *const S) -> Option<&'a S::Value> {
    // SAFETY: forwarded from the caller.
    let slot = unsafe { initialized(storage) }?;
    // SAFETY: as in `value_mut`.
    Some(unsafe { (*slot).value.assume_init_ref() })
}

/// Declares that the C storage struct `$name` holds a `$value`.
macro_rules! opaque_storage {
    ($name:ident, $value:ty, $tag:literal) => {
        // SAFETY: a `#[repr(C)]` array of u64, owned by the caller and
        // written only through `crate::opaque`.
        unsafe impl $crate::opaque::Opaque for $name {
            type Value = $value;
            const TAG: u64 = $tag;
        }
    };
}
pub(crate) use opaque_storage;

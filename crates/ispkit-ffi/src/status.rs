//! Status flags of a step, as the core raises them (`ispkit_core::Status`),
//! and one of the C interface's own.

use core::ffi::c_char;

/// An input was NaN or infinite; the block held its last good state.
pub const ISPKIT_STATUS_NON_FINITE_INPUT: u32 = 1;
/// A result would have overflowed or been NaN; the block held its last good state.
pub const ISPKIT_STATUS_NON_FINITE_RESULT: u32 = 1 << 1;
/// An output was clipped to its bound (the "bound of control quantity").
pub const ISPKIT_STATUS_SATURATED: u32 = 1 << 2;
/// An adaptive parameter was projected onto its configured set.
pub const ISPKIT_STATUS_PARAMETER_AT_BOUND: u32 = 1 << 3;
/// A covariance or gain was clipped to its configured bound.
pub const ISPKIT_STATUS_GAIN_BOUNDED: u32 = 1 << 4;
/// The prediction error lay inside the dead zone; adaptation paused.
pub const ISPKIT_STATUS_DEAD_ZONE: u32 = 1 << 5;
/// The observer's geometry was near singular (`cos(th_e + th_E)` near 0).
pub const ISPKIT_STATUS_SINGULAR: u32 = 1 << 6;
/// The call ran nothing: a NULL pointer, or a storage that no `_init`
/// initialized successfully. The outputs are zero.
pub const ISPKIT_STATUS_NOT_RUN: u32 = 1 << 15;

/// Every flag with its name, lowest bit first.
const NAMES: [(u32, &core::ffi::CStr); 8] = [
    (ISPKIT_STATUS_NON_FINITE_INPUT, c"non_finite_input"),
    (ISPKIT_STATUS_NON_FINITE_RESULT, c"non_finite_result"),
    (ISPKIT_STATUS_SATURATED, c"saturated"),
    (ISPKIT_STATUS_PARAMETER_AT_BOUND, c"parameter_at_bound"),
    (ISPKIT_STATUS_GAIN_BOUNDED, c"gain_bounded"),
    (ISPKIT_STATUS_DEAD_ZONE, c"dead_zone"),
    (ISPKIT_STATUS_SINGULAR, c"singular"),
    (ISPKIT_STATUS_NOT_RUN, c"not_run"),
];

/// The name of one status flag (`"saturated"`, ...), `"ok"` for 0, and
/// `"unknown"` for a value that is not exactly one known flag. The string
/// is static: never free it.
#[unsafe(no_mangle)]
pub extern "C" fn ispkit_status_name(status_bit: u32) -> *const c_char {
    if status_bit == 0 {
        return c"ok".as_ptr();
    }
    match NAMES.iter().find(|(bit, _)| *bit == status_bit) {
        Some((_, name)) => name.as_ptr(),
        None => c"unknown".as_ptr(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ispkit_core::Status;

    #[test]
    fn flags_are_the_cores_bits() {
        let core = [
            Status::NON_FINITE_INPUT,
            Status::NON_FINITE_RESULT,
            Status::SATURATED,
            Status::PARAMETER_AT_BOUND,
            Status::GAIN_BOUNDED,
            Status::DEAD_ZONE,
            Status::SINGULAR,
        ];
        for (s, (bit, _)) in core.iter().zip(NAMES) {
            assert_eq!(u32::from(s.bits()), bit);
        }
        // The C interface's own flag is none of the core's (a u16 set).
        assert!(ISPKIT_STATUS_NOT_RUN > u32::from(u16::MAX >> 1));
    }

    #[test]
    fn names_are_the_rust_constants_in_snake_case() {
        let name = |b| {
            // SAFETY: the function returns static NUL-terminated strings.
            unsafe { core::ffi::CStr::from_ptr(ispkit_status_name(b)) }
        };
        assert_eq!(name(0).to_bytes(), b"ok");
        assert_eq!(name(4).to_bytes(), b"saturated");
        assert_eq!(name(1 << 6).to_bytes(), b"singular");
        assert_eq!(name(1 << 15).to_bytes(), b"not_run");
        assert_eq!(name(3).to_bytes(), b"unknown");
        assert_eq!(name(1 << 7).to_bytes(), b"unknown");
    }
}

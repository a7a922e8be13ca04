//! Parameters from a scenario file, as `ispkit replay controller` reads them
//! (`std` builds only).

use core::ffi::{CStr, c_char};

use crate::error::{Failure, finish};
use crate::params::ispkit_controller_params;

/// Reads the scenario TOML at `scenario_path` and its compensator model (a
/// `[compensator]` curve, or the model file it names, relative to the
/// scenario's folder) into `*p`, with `p->ts_s` the scenario's `timing.ts`.
/// Nothing is validated here beyond the file's own checks:
/// `ispkit_controller_init` validates.
///
/// Returns `ISPKIT_OK`, `ISPKIT_ERR_NULL`, `ISPKIT_ERR_SCENARIO` (the message
/// names the file and key) or, in a library built without the `std` feature,
/// `ISPKIT_ERR_UNSUPPORTED`. On failure `*p` is unchanged.
///
/// # Safety
/// `scenario_path` is NULL or a NUL-terminated string; `p` is NULL or valid
/// for writes of an `ispkit_controller_params`; `err` is NULL or valid for
/// `err_len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ispkit_controller_params_from_scenario(
    scenario_path: *const c_char,
    p: *mut ispkit_controller_params,
    err: *mut c_char,
    err_len: usize,
) -> i32 {
    let result = (|| {
        if scenario_path.is_null() {
            return Err(Failure::Null("scenario_path"));
        }
        // SAFETY: `p` is NULL or valid for writes (caller).
        let p = unsafe { p.as_mut() }.ok_or(Failure::Null("p"))?;
        // SAFETY: non-NULL and NUL-terminated (caller).
        let path = unsafe { CStr::from_ptr(scenario_path) };
        *p = read(path)?;
        Ok(())
    })();
    // SAFETY: `err` is NULL or valid for `err_len` bytes (caller).
    unsafe { finish(result, err, err_len) }
}

#[cfg(feature = "std")]
fn read(path: &CStr) -> Result<ispkit_controller_params, Failure> {
    use ispkit_sim::scenario::Scenario;
    use std::path::Path;
    #[cfg(unix)]
    let path = {
        use std::os::unix::ffi::OsStrExt;
        Path::new(std::ffi::OsStr::from_bytes(path.to_bytes()))
    };
    #[cfg(not(unix))]
    let path = Path::new(
        path.to_str()
            .map_err(|_| Failure::Scenario("the scenario path is not UTF-8".into()))?,
    );
    let scenario = Scenario::read(path).map_err(|e| Failure::Scenario(e.to_string()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let curve = ispkit_sim::replay::compensator(&scenario, base)
        .map_err(|e| Failure::Scenario(e.to_string()))?;
    Ok(ispkit_controller_params::new(
        &scenario.controller,
        &curve,
        scenario.timing.ts,
    ))
}

#[cfg(not(feature = "std"))]
fn read(_path: &CStr) -> Result<ispkit_controller_params, Failure> {
    Err(Failure::Unsupported(
        "ispkit_controller_params_from_scenario",
    ))
}

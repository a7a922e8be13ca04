//! The committed header `include/ispkit.h` is what cbindgen generates from
//! the crate now; `UPDATE_HEADER=1` rewrites it.

#![allow(clippy::unwrap_used)]

use std::path::Path;

#[test]
fn committed_header_matches_the_generated_one() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml")).unwrap();
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .unwrap()
        .write(&mut generated);
    let generated = String::from_utf8(generated).unwrap();
    let path = crate_dir.join("include/ispkit.h");
    if std::env::var_os("UPDATE_HEADER").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/ispkit.h differs from what cbindgen generates; run \
         `UPDATE_HEADER=1 cargo test -p ispkit-ffi --test header` and commit it"
    );
    for name in [
        "ispkit_controller_init",
        "ispkit_controller_step",
        "ispkit_controller_params_from_scenario",
        "ispkit_status_name",
        "ISPKIT_CONTROLLER_WORDS",
        "ispkit_mrac_update",
    ] {
        assert!(generated.contains(name), "{name} missing from the header");
    }
}

//! The scenario key reference and the messages of out-of-range values, run
//! as a user runs them.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::path::Path;

/// The longest run of digits (with `.`) in `text`.
fn longest_number(text: &str) -> usize {
    text.split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .map(str::len)
        .max()
        .unwrap_or(0)
}

/// Asserts that the message `err` contains `fragment` and no number longer
/// than 30 characters.
#[track_caller]
fn assert_short_message(err: &str, fragment: &str) {
    assert!(err.contains(fragment), "{err}");
    assert!(longest_number(err) <= 30, "{err}");
}

#[test]
fn a_forgetting_factor_of_0_prints_a_short_readable_range() {
    let log = mrac_log();
    for law in ["pa", "rls"] {
        let err = ispkit_fails(&adaptive_law(law, "0", "0.9827", "0", &[arg(&log)]), 2);
        assert_short_message(&err, "`lambda` = 0 is outside the accepted range (0, 1]");
    }
}

#[test]
fn an_out_of_range_scenario_value_names_its_line_and_column() {
    // `kp = -1` on line 5, `supply_voltage` on line 3 of another file.
    let (_dir, file) = temp_file(
        "bad.toml",
        "name = \"bad\"\n\n[controller.pi]\nki = 1.0\nkp = -1\n",
    );
    let err = ispkit_fails(&["scenario", "check", file.to_str().unwrap()], 2);
    assert!(
        err.contains("bad.toml: line 5, column 1: `controller.pi.kp`: `kp` = -1 is outside the accepted range [0, inf)"),
        "{err}"
    );
    std::fs::write(
        &file,
        "[plant]\ninertia = 0.0204\nmotor = { torque_constant = 0.3, resistance = 4.5, supply_voltage = -1e300 }\n",
    )
    .unwrap();
    let err = ispkit_fails(&["run", file.to_str().unwrap()], 2);
    assert_short_message(
        &err,
        "line 3, column 52: `plant.motor.supply_voltage`: -1e300 must be a finite number greater than 0",
    );
}

#[test]
fn the_reference_reads_ranges_from_data_and_parses_no_error_text() {
    // The reference's code builds no experiment and reads no message.
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut text = std::fs::read_to_string(src.join("scenario_keys.rs")).unwrap();
    for f in std::fs::read_dir(src.join("scenario_keys")).unwrap() {
        text.push_str(&std::fs::read_to_string(f.unwrap().path()).unwrap());
    }
    for probe in [
        "Experiment",
        "SimError",
        "with_value",
        "is outside the",
        "must be",
        "parse::<f64>",
    ] {
        assert!(!text.contains(probe), "scenario_keys uses {probe:?}");
    }
    // And what it prints is the data's wording.
    let out = ispkit_ok(&["scenario", "keys"]);
    let keys = String::from_utf8(out.stdout).unwrap();
    let line = |p: &str| {
        keys.lines()
            .find(|l| l.starts_with(&format!("{p}  ")))
            .unwrap_or_else(|| panic!("{p} is not listed"))
            .to_owned()
    };
    assert!(line("controller.law.rls.lambda").contains("accepted (0, 1] "));
    assert!(line("controller.pi.kp").contains("accepted [0, inf) "));
    assert!(line("sensors.oag_resolver.converter.speed_ratio").contains("accepted [1, 128] "));
    assert!(line("environment.gyro_scale_std").contains("accepted [0, 1] "));
    assert!(longest_number(&keys.replace('"', " ")) <= 30);
}

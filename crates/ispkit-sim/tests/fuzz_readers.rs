//! Fuzzing of the readers of data files: the CSV tables (recorded profiles,
//! the logs `ispkit replay` and `ispkit identify` read) and model files (a
//! scenario's compensator), with generated inputs: random bytes, and valid
//! files with bytes overwritten, inserted or cut. Bounded: inputs of at most
//! a few kilobytes, a fixed number of cases (the readers are single passes,
//! so a case takes microseconds; no input can make them loop).
//!
//! Asserted: no panic; every rejection is an error whose message starts with
//! the file's name and says where (a line, a column or a key) or what (the
//! file is empty, has no rows); whatever is accepted is usable: a table has
//! rows of equal length under distinct names, a model either builds or names
//! the field that is out of range.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use ispkit_sim::Table;
use ispkit_sim::model::ModelFile;
use proptest::prelude::*;

const LOG: &str = "# a log as `ispkit replay` reads it\n\
t,w2,u,v\n\
0.000,0.0,0.0,0.0\n\
0.001,0.125,-0.5,1.25e-1\n\
0.002,0.250,-1.0,  2.5e-1\n\
\n\
0.003,-inf,NaN,0.375\n";

fn model_text() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-platform-model.toml"),
    )
    .unwrap()
}

/// Overwrites, inserts or cuts bytes of `base` as `edits` say.
fn mutate(base: &[u8], edits: &[(u8, usize, u8)]) -> Vec<u8> {
    let mut b = base.to_vec();
    for &(op, at, byte) in edits {
        let i = at % (b.len() + 1);
        match op % 3 {
            0 if i < b.len() => b[i] = byte,
            1 => b.insert(i, byte),
            _ if i < b.len() => {
                b.remove(i);
            }
            _ => b.push(byte),
        }
    }
    b
}

/// Bytes that CSV and TOML give meaning to, and a few others.
fn interesting() -> impl Strategy<Value = u8> {
    prop_oneof![
        Just(b','),
        Just(b'\n'),
        Just(b'"'),
        Just(b'#'),
        Just(b'='),
        Just(b'['),
        Just(b']'),
        Just(b'.'),
        Just(b'e'),
        Just(b'-'),
        Just(b'0'),
        Just(0u8),
        Just(0xFFu8),
        any::<u8>(),
    ]
}

fn edits() -> impl Strategy<Value = Vec<(u8, usize, u8)>> {
    proptest::collection::vec((any::<u8>(), any::<usize>(), interesting()), 1..12)
}

fn check_table(bytes: &[u8]) -> Result<(), TestCaseError> {
    match Table::from_reader(bytes, Path::new("fuzz.csv")) {
        Ok(t) => {
            prop_assert!(t.rows() > 0);
            let names = t.names();
            for (i, n) in names.iter().enumerate() {
                prop_assert!(!names[..i].contains(n), "duplicate column {n} accepted");
                prop_assert_eq!(t.column(n).unwrap().len(), t.rows());
            }
        }
        Err(e) => {
            let m = e.to_string();
            prop_assert!(m.starts_with("fuzz.csv"), "{}", m);
            prop_assert!(
                m.contains("line ") || m.contains("empty") || m.contains("no data rows"),
                "says neither where nor what: {}",
                m
            );
        }
    }
    Ok(())
}

fn check_model(bytes: &[u8]) -> Result<(), TestCaseError> {
    // A model file is text: `ModelFile::read` rejects invalid UTF-8 as an
    // I/O error naming the file; the parser sees the rest.
    let Ok(text) = std::str::from_utf8(bytes) else {
        return Ok(());
    };
    match ModelFile::from_toml(text, Path::new("fuzz-model.toml")) {
        Ok(m) => {
            if let Err(e) = m.friction.try_build() {
                // Out of range: the message names the field.
                let m = e.to_string();
                prop_assert!(m.contains('`'), "{}", m);
            }
        }
        Err(e) => {
            let m = e.to_string();
            prop_assert!(m.starts_with("fuzz-model.toml: "), "{}", m);
            prop_assert!(
                m.contains("line ") || m.contains("missing field"),
                "no place: {}",
                m
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn random_bytes_as_a_table(bytes in proptest::collection::vec(interesting(), 0..2048)) {
        check_table(&bytes)?;
    }

    #[test]
    fn mutated_logs(edits in edits()) {
        check_table(&mutate(LOG.as_bytes(), &edits))?;
    }

    #[test]
    fn random_bytes_as_a_model(bytes in proptest::collection::vec(interesting(), 0..2048)) {
        check_model(&bytes)?;
    }

    #[test]
    fn mutated_models(edits in edits()) {
        check_model(&mutate(model_text().as_bytes(), &edits))?;
    }
}

#[test]
fn the_unmutated_inputs_are_accepted() {
    let t = Table::from_reader(LOG.as_bytes(), Path::new("log.csv")).unwrap();
    assert_eq!(t.rows(), 4);
    // Non-finite samples are data, not a bad file.
    assert!(t.column("w2").unwrap()[3].is_infinite() && t.column("u").unwrap()[3].is_nan());
    let m = ModelFile::from_toml(&model_text(), Path::new("m.toml")).unwrap();
    m.friction.try_build().unwrap();
}

#[test]
fn a_model_that_is_not_text_is_rejected_with_its_name() {
    let dir = std::env::temp_dir().join(format!("ispkit-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("binary-model.toml");
    std::fs::write(&path, [0x6bu8, 0x69, 0xFF, 0xFE, 0x00, 0x3d]).unwrap();
    let e = ModelFile::read(&path).unwrap_err().to_string();
    assert!(
        e.contains("binary-model.toml") && e.contains("UTF-8"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

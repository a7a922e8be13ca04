//! What a merge of shards lacks: the parts that are missing or did not
//! finish, named for `merge` of campaigns and of sweeps alike.

use std::path::PathBuf;

use ispkit_sim::campaign::Missing;

use crate::exit::BadInput;

/// Refuses an incomplete merge (exit 2), naming what is missing from `what`
/// and the part folders that did not finish (without the file `file`);
/// with `partial`, says on standard error what the partial result lacks.
pub fn incomplete(
    what: &str,
    missing: Option<&Missing>,
    total: u64,
    items: &str,
    unfinished: &[PathBuf],
    file: &str,
    partial: bool,
) -> Result<(), BadInput> {
    let Some(missing) = missing else {
        for d in unfinished {
            crate::status!(
                "{}: no {file}, but every one of the {items} is in the other parts",
                d.display()
            );
        }
        return Ok(());
    };
    let mut lines = missing.describe(total, items);
    for d in unfinished {
        lines.push(format!(
            "{}: no {file} (its shard did not finish: rerun it)",
            d.display()
        ));
    }
    let present = total.saturating_sub(missing.experiments.len() as u64);
    let head = format!("{what} is incomplete: {present} of {total} {items} present");
    if partial {
        crate::status!(
            "{head}; merged what is there (a partial result):\n  {}",
            lines.join("\n  ")
        );
        return Ok(());
    }
    Err(BadInput::new(format!(
        "{head}:\n  {}\nrerun the missing shards with the same arguments and merge again, or merge what is there with --partial",
        lines.join("\n  ")
    )))
}

/// The error when no part of a merge finished: none of the folders
/// `unfinished` holds its `file`.
pub fn no_parts(unfinished: &[PathBuf], file: &str) -> BadInput {
    BadInput::new(format!(
        "no finished part to merge: no {file} in {}",
        unfinished
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    ))
}

//! Reading scenario and model files: regular files only, at most
//! [`TEXT_LIMIT`] bytes, and a syntax error
//! in a file that is not named `.toml` reported by its line and column
//! alone, without the line itself: pointed at `/etc/passwd`, the error must
//! not print its first line.

use std::path::Path;

use crate::error::SimError;
use ispkit_data::file::{TEXT_LIMIT, read_text};

/// Whether `path` is named as a TOML file (`.toml`, any case): its lines
/// may be shown in messages.
pub fn named_toml(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
}

/// The text of the scenario or model file `path`. A file not named `.toml`
/// must be TOML to be read further, and if it is not, the error names the
/// line and column only.
///
/// # Errors
///
/// [`SimError::Io`] if it is not a regular file, is larger than
/// [`TEXT_LIMIT`], is not UTF-8 or cannot be read; [`SimError::Parse`] for
/// a syntax error in a file not named `.toml`.
pub fn read_toml_text(path: &Path) -> Result<String, SimError> {
    let text = read_text(path, TEXT_LIMIT).map_err(|source| SimError::Io {
        file: path.to_owned(),
        source,
    })?;
    if !named_toml(path)
        && let Err(e) = text.parse::<toml::Table>()
    {
        let at = e.span().map_or_else(String::new, |span| {
            let before = text.get(..span.start).unwrap_or("");
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            format!("line {line}, column {column}: ")
        });
        return Err(SimError::Parse {
            file: path.to_owned(),
            message: format!(
                "{at}not TOML: {} (the file's lines are not shown, since it is not named .toml)",
                e.message().trim_end()
            ),
        });
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_not_named_toml_is_not_echoed() {
        let dir = std::env::temp_dir().join(format!("ispkit-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let secret = "root:x:0:0:root:/root:/bin/bash\n";
        let passwd = dir.join("passwd");
        std::fs::write(&passwd, secret).unwrap();
        let e = read_toml_text(&passwd).unwrap_err().to_string();
        assert!(!e.contains("root:x"), "{e}");
        assert!(e.contains("passwd: line 1, column 32: not TOML"), "{e}");
        // The same text named .toml is a scenario's mistake: its line is
        // for the parser to show.
        let named = dir.join("passwd.toml");
        std::fs::write(&named, secret).unwrap();
        assert_eq!(read_toml_text(&named).unwrap(), secret);
        // Valid TOML under any name is read.
        std::fs::write(&passwd, "name = \"x\"\n").unwrap();
        assert_eq!(read_toml_text(&passwd).unwrap(), "name = \"x\"\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

//! Opening input files: only regular files are read. A FIFO would block
//! the reader until a writer comes (forever, if none does), and a device
//! such as `/dev/zero` or `/dev/urandom` never ends; both are refused
//! before they are opened. Scenario, model and chain files are read whole
//! with a size limit ([`TEXT_LIMIT`]); logs have none (they may be large,
//! and are read as they stream in).

use std::io::{Error, ErrorKind, Read};
use std::path::Path;

/// The largest scenario, model or chain file read: 16 MiB, a thousand
/// times the largest shipped one, and far less than any memory.
pub const TEXT_LIMIT: u64 = 16 * 1024 * 1024;

/// What a file that is not a regular file is, for messages.
fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        return "a folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a regular file"
}

/// The error for a file that is not a regular one.
fn not_regular(meta: &std::fs::Metadata) -> Error {
    Error::new(
        ErrorKind::InvalidInput,
        format!(
            "{}, not a regular file: only regular files are read",
            kind_of(meta)
        ),
    )
}

/// Opens `path` for reading if it is a regular file (symbolic links
/// followed); anything else is refused before it is opened, so that a FIFO
/// does not block.
///
/// # Errors
///
/// The I/O error of the file (it does not exist, cannot be read), or
/// [`ErrorKind::InvalidInput`] for a folder, FIFO, device or socket.
pub fn open_regular(path: &Path) -> std::io::Result<std::fs::File> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(not_regular(&meta));
    }
    let file = std::fs::File::open(path)?;
    // The same check on what was opened (the path may have changed).
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(not_regular(&meta));
    }
    Ok(file)
}

/// Reads the regular file `path` whole as UTF-8 text, refusing one larger
/// than `limit` bytes (read through `take(limit + 1)`, so that a file that
/// grows while it is read is still bounded).
///
/// # Errors
///
/// As [`open_regular`]; [`ErrorKind::InvalidData`] for a file larger than
/// `limit` or not UTF-8.
pub fn read_text(path: &Path, limit: u64) -> std::io::Result<String> {
    let file = open_regular(path)?;
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(Error::new(
            ErrorKind::InvalidData,
            format!(
                "larger than {} MiB, the most a scenario, model or chain file may be",
                limit / (1024 * 1024)
            ),
        ));
    }
    String::from_utf8(bytes)
        .map_err(|_| Error::new(ErrorKind::InvalidData, "stream did not contain valid UTF-8"))
}

/// Reads the regular file `path` whole as bytes, without a size limit.
///
/// # Errors
///
/// As [`open_regular`].
pub fn read_bytes(path: &Path) -> std::io::Result<Vec<u8>> {
    let mut file = open_regular(path)?;
    let mut bytes = Vec::new();
    file.read_to_end(&mut bytes)?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_read_up_to_its_limit() {
        let dir = std::env::temp_dir().join(format!("ispkit-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.toml");
        std::fs::write(&p, "x = 1\n").unwrap();
        assert_eq!(read_text(&p, 6).unwrap(), "x = 1\n");
        let e = read_text(&p, 5).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::InvalidData);
        std::fs::write(&p, [0xff, 0xfe]).unwrap();
        assert_eq!(
            read_text(&p, 100).unwrap_err().kind(),
            ErrorKind::InvalidData
        );
        let e = read_text(&dir, 100).unwrap_err();
        assert_eq!(
            e.to_string(),
            "a folder, not a regular file: only regular files are read"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn devices_are_refused_before_they_are_read() {
        // /dev/zero never ends: reading it whole would take all memory.
        for dev in ["/dev/zero", "/dev/urandom"] {
            let e = read_text(Path::new(dev), TEXT_LIMIT).unwrap_err();
            assert_eq!(e.kind(), ErrorKind::InvalidInput, "{dev}");
            assert!(e.to_string().starts_with("a character device"), "{e}");
            assert!(read_bytes(Path::new(dev)).is_err());
        }
    }
}

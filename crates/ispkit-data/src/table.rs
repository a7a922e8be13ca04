//! Column tables read from and written to CSV: logs of real platforms,
//! recorded simulation signals, replay outputs.
//!
//! A table is a header line of column names and one row of numbers per
//! sample. Numbers are `f64` as Rust parses them, so `NaN` and `inf` are
//! accepted: a sensor fault in a log is data, not a malformed file. Every
//! rejection names the file, the line and the column.

use std::fmt::Write as _;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Why a table could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// The file could not be opened, read or written.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The file has no header line.
    #[error("{file}: the file is empty (expected a header line of column names)")]
    Empty {
        /// The file.
        file: PathBuf,
    },
    /// The header has no data rows below it.
    #[error("{file}: no data rows below the header")]
    NoRows {
        /// The file.
        file: PathBuf,
    },
    /// A column the caller needs is not in the header.
    #[error("{file}, line 1: missing column `{column}` (the header has: {available})")]
    MissingColumn {
        /// The file.
        file: PathBuf,
        /// The missing column.
        column: String,
        /// The header's columns, comma separated.
        available: String,
    },
    /// Two header columns have the same name.
    #[error("{file}, line 1: column `{column}` appears twice in the header")]
    DuplicateColumn {
        /// The file.
        file: PathBuf,
        /// The repeated name.
        column: String,
    },
    /// A field is not a number.
    #[error("{file}, line {line}, column {column} (`{name}`): cannot read {value:?} as a number")]
    Parse {
        /// The file.
        file: PathBuf,
        /// 1-based line number.
        line: u64,
        /// 1-based column number.
        column: usize,
        /// The column's name.
        name: String,
        /// The offending text.
        value: String,
    },
    /// A row has a different number of fields than the header.
    #[error("{file}, line {line}: {found} fields, but the header has {expected}")]
    Ragged {
        /// The file.
        file: PathBuf,
        /// 1-based line number.
        line: u64,
        /// Fields in this row.
        found: usize,
        /// Fields in the header.
        expected: usize,
    },
    /// The CSV syntax itself is broken (for example invalid UTF-8).
    #[error("{file}, line {line}: {message}")]
    Syntax {
        /// The file.
        file: PathBuf,
        /// 1-based line number (0 when unknown).
        line: u64,
        /// What the CSV reader reported.
        message: String,
    },
    /// A MAT-file could not be read as a log (see [`crate::mat`]).
    #[error("{file}: {message}")]
    Mat {
        /// The file.
        file: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A MAT-file of version 7.3 (HDF5), which is not read.
    #[error(
        "{file}: a MATLAB version 7.3 (HDF5) MAT-file, which ispkit does not read: save it as version 7 in MATLAB with `save(FILE, VARIABLES..., '-v7')`"
    )]
    MatVersion {
        /// The file.
        file: PathBuf,
    },
    /// A MAT-file's variable that is not a column of the log.
    #[error("{file}: variable `{variable}` is {reason}, so it is not a column of the log")]
    MatVariable {
        /// The file.
        file: PathBuf,
        /// The variable.
        variable: String,
        /// Why it is left out.
        reason: String,
    },
}

/// Columns of numbers with names.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    source: PathBuf,
    /// Variables of a MAT-file that are not columns, and why.
    skipped: Vec<(String, String)>,
}

impl Table {
    /// An empty table with the given column names.
    pub fn with_columns<S: AsRef<str>>(names: &[S]) -> Self {
        Table {
            names: names.iter().map(|s| s.as_ref().to_owned()).collect(),
            columns: vec![Vec::new(); names.len()],
            source: PathBuf::new(),
            skipped: Vec::new(),
        }
    }

    /// A table of the given columns (all of one length) read from `source`,
    /// with the variables left out of it and why.
    pub(crate) fn from_parts(
        names: Vec<String>,
        columns: Vec<Vec<f64>>,
        source: PathBuf,
        skipped: Vec<(String, String)>,
    ) -> Self {
        Table {
            names,
            columns,
            source,
            skipped,
        }
    }

    /// Reads a CSV file (header line, then rows of numbers).
    pub fn read_csv(path: &Path) -> Result<Self, TableError> {
        let file = crate::file::open_regular(path).map_err(|source| TableError::Io {
            file: path.to_owned(),
            source,
        })?;
        Self::from_reader(file, path)
    }

    /// Reads CSV text from any reader; `name` is used in messages.
    pub fn from_reader<R: Read>(reader: R, name: &Path) -> Result<Self, TableError> {
        let file = || name.to_owned();
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(reader);
        let mut records = rdr.records();
        let header = match records.next() {
            None => return Err(TableError::Empty { file: file() }),
            Some(r) => r.map_err(|e| syntax(name, &e))?,
        };
        let names: Vec<String> = header.iter().map(str::to_owned).collect();
        if names.iter().all(String::is_empty) {
            return Err(TableError::Empty { file: file() });
        }
        // Hashed: a header of 100,000 columns is checked at once.
        let mut seen = std::collections::HashSet::with_capacity(names.len());
        for n in &names {
            if !seen.insert(n.as_str()) {
                return Err(TableError::DuplicateColumn {
                    file: file(),
                    column: n.clone(),
                });
            }
        }
        let mut columns = vec![Vec::new(); names.len()];
        for record in records {
            let record = record.map_err(|e| syntax(name, &e))?;
            let line = record.position().map_or(0, |p| p.line());
            if record.len() == 1 && record.get(0).is_some_and(str::is_empty) {
                continue; // blank line
            }
            if record.len() != names.len() {
                return Err(TableError::Ragged {
                    file: file(),
                    line,
                    found: record.len(),
                    expected: names.len(),
                });
            }
            for (j, (field, col)) in record.iter().zip(columns.iter_mut()).enumerate() {
                let v: f64 = field.parse().map_err(|_| TableError::Parse {
                    file: file(),
                    line,
                    column: j + 1,
                    name: names.get(j).cloned().unwrap_or_default(),
                    value: field.to_owned(),
                })?;
                col.push(v);
            }
        }
        if columns.first().is_none_or(Vec::is_empty) {
            return Err(TableError::NoRows { file: file() });
        }
        Ok(Table {
            names,
            columns,
            source: name.to_owned(),
            skipped: Vec::new(),
        })
    }

    /// The most memory the numbers of the log `path` take once read
    /// whole, from its size alone, before it is read: a CSV number takes at
    /// least 2 bytes of the file (a digit and a separator) and 8 in memory,
    /// so at most 4 times the file's size; a MAT-file's numbers are stored
    /// as at most 8 bytes each, but a compressed one's size is known only
    /// once it is read (`None`), as is a file that cannot be looked at.
    pub fn memory_bound(path: &Path) -> Option<u64> {
        let size = std::fs::metadata(path).ok().filter(|m| m.is_file())?.len();
        let mat = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mat"));
        if mat { None } else { size.checked_mul(4) }
    }

    /// The memory the table's numbers take: 8 bytes each.
    pub fn bytes(&self) -> u64 {
        (self.rows() as u64)
            .saturating_mul(self.columns.len() as u64)
            .saturating_mul(8)
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// The column names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The column called `name`, or an error that lists the columns there are.
    pub fn column(&self, name: &str) -> Result<&[f64], TableError> {
        match self.names.iter().position(|n| n == name) {
            Some(i) => Ok(self.columns.get(i).map_or(&[][..], Vec::as_slice)),
            None => Err(match self.skipped.iter().find(|(v, _)| v == name) {
                Some((v, why)) => TableError::MatVariable {
                    file: self.source.clone(),
                    variable: v.clone(),
                    reason: why.clone(),
                },
                None => TableError::MissingColumn {
                    file: self.source.clone(),
                    column: name.to_owned(),
                    available: self.names.join(", "),
                },
            }),
        }
    }

    /// Reserves room for `rows` more rows in every column.
    pub fn reserve(&mut self, rows: usize) {
        for c in &mut self.columns {
            c.reserve(rows);
        }
    }

    /// Appends a row; its length must equal the number of columns (extra
    /// values are ignored, missing ones become NaN).
    pub fn push_row(&mut self, row: &[f64]) {
        for (j, col) in self.columns.iter_mut().enumerate() {
            col.push(row.get(j).copied().unwrap_or(f64::NAN));
        }
    }

    /// Writes the table as CSV. Numbers are written in Rust's shortest
    /// representation that reads back to the same `f64`.
    pub fn write_csv<W: Write>(&self, mut out: W) -> std::io::Result<()> {
        let mut line = self.names.join(",");
        line.push('\n');
        out.write_all(line.as_bytes())?;
        for i in 0..self.rows() {
            line.clear();
            for (j, col) in self.columns.iter().enumerate() {
                if j > 0 {
                    line.push(',');
                }
                let v = col.get(i).copied().unwrap_or(f64::NAN);
                let _ = write!(line, "{v}");
            }
            line.push('\n');
            out.write_all(line.as_bytes())?;
        }
        out.flush()
    }

    /// Writes the table to a file.
    pub fn write_csv_file(&self, path: &Path) -> Result<(), TableError> {
        let io = |source| TableError::Io {
            file: path.to_owned(),
            source,
        };
        let f = std::fs::File::create(path).map_err(io)?;
        self.write_csv(std::io::BufWriter::new(f)).map_err(io)
    }
}

fn syntax(name: &Path, e: &csv::Error) -> TableError {
    let line = e.position().map_or(0, |p| p.line());
    TableError::Syntax {
        file: name.to_owned(),
        line,
        message: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn read(text: &str) -> Result<Table, TableError> {
        Table::from_reader(text.as_bytes(), Path::new("log.csv"))
    }

    #[test]
    fn reads_columns_by_name() {
        let t = read("w2,u\n1,2\n3.5,-4e-3\n").unwrap();
        assert_eq!(t.rows(), 2);
        assert_eq!(t.column("u").unwrap(), &[2.0, -4e-3]);
    }

    #[test]
    fn faults_in_the_data_are_data() {
        let t = read("w1\nNaN\ninf\n-inf\n").unwrap();
        let c = t.column("w1").unwrap();
        assert!(c[0].is_nan() && c[1] == f64::INFINITY && c[2] == f64::NEG_INFINITY);
    }

    #[test]
    fn messages_name_file_line_and_column() {
        let e = read("w2,u\n1,2\n3,x\n").unwrap_err().to_string();
        assert_eq!(
            e,
            "log.csv, line 3, column 2 (`u`): cannot read \"x\" as a number"
        );
        let e = read("w2,u\n1,2\n").unwrap().column("theta").unwrap_err();
        assert_eq!(
            e.to_string(),
            "log.csv, line 1: missing column `theta` (the header has: w2, u)"
        );
        assert!(matches!(read(""), Err(TableError::Empty { .. })));
        assert!(matches!(read("a,b\n"), Err(TableError::NoRows { .. })));
        let e = read("a,b\n1,2\n3\n").unwrap_err().to_string();
        assert_eq!(e, "log.csv, line 3: 1 fields, but the header has 2");
        assert!(matches!(
            read("a,a\n1,2\n"),
            Err(TableError::DuplicateColumn { .. })
        ));
        let e = read("a,b\n1,\n").unwrap_err().to_string();
        assert!(e.contains("line 2, column 2"), "{e}");
    }

    #[test]
    fn memory_is_bounded_before_and_counted_after() {
        let dir = std::env::temp_dir().join(format!("ispkit-mem-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // The densest CSV: one-digit numbers, 2 bytes each; 8 in memory.
        let p = dir.join("log.csv");
        let text = "a,b\n1,2\n3,4\n";
        std::fs::write(&p, text).unwrap();
        let t = Table::read_csv(&p).unwrap();
        assert_eq!(t.bytes(), 4 * 8);
        assert_eq!(Table::memory_bound(&p), Some(4 * text.len() as u64));
        assert!(t.bytes() <= 4 * text.len() as u64);
        assert_eq!(Table::memory_bound(&dir.join("log.mat")), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_header_of_100000_columns_is_checked_for_repeats() {
        let names: Vec<String> = (0..100_000).map(|j| format!("c{j}")).collect();
        let ones = vec!["1"; names.len()].join(",");
        let t = read(&format!("{}\n{ones}\n", names.join(","))).unwrap();
        assert_eq!(t.names().len(), 100_000);
        assert_eq!(t.column("c99999").unwrap(), &[1.0]);
        // The last column repeats the first: found, and named.
        let mut dup = names.clone();
        dup[99_999] = "c0".to_owned();
        let e = read(&format!("{}\n{ones}\n", dup.join(","))).unwrap_err();
        assert_eq!(
            e.to_string(),
            "log.csv, line 1: column `c0` appears twice in the header"
        );
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_is_refused_not_waited_on() {
        let dir = std::env::temp_dir().join(format!("ispkit-fifo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("log.csv");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        // Opening a FIFO for reading blocks until a writer comes: refused first.
        let e = Table::read_csv(&fifo).unwrap_err();
        assert!(
            e.to_string()
                .contains("a FIFO (named pipe), not a regular file"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    proptest! {
        #[test]
        fn written_tables_read_back_bit_for_bit(rows in proptest::collection::vec((any::<f64>(), any::<f64>()), 1..50)) {
            let mut t = Table::with_columns(&["k", "s0"]);
            for (a, b) in &rows {
                t.push_row(&[*a, *b]);
            }
            let mut buf = Vec::new();
            t.write_csv(&mut buf).unwrap();
            let back = Table::from_reader(buf.as_slice(), Path::new("x")).unwrap();
            for (i, (a, b)) in rows.iter().enumerate() {
                let ka = back.column("k").unwrap()[i];
                let kb = back.column("s0").unwrap()[i];
                prop_assert!(ka.to_bits() == a.to_bits() || (ka.is_nan() && a.is_nan()));
                prop_assert!(kb.to_bits() == b.to_bits() || (kb.is_nan() && b.is_nan()));
            }
        }

        #[test]
        fn arbitrary_text_never_panics(text in ".{0,200}") {
            let _ = read(&text);
        }
    }
}

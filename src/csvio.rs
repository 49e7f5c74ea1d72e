//! CSV input with line-numbered errors, and whole-or-nothing file output.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A numeric CSV table read by column name, remembering each row's line number so that
/// every error can point at the line.
#[derive(Debug, Clone)]
pub struct NumericTable {
    name: String,
    columns: HashMap<String, Vec<f64>>,
    lines: Vec<u64>,
}

impl NumericTable {
    /// Parses `text` (with a header row). `required` columns must be present; `optional`
    /// columns are read when present; other columns are ignored. Every value read must be a
    /// finite number. `name` (usually the file path) is used in error messages.
    pub fn parse(text: &str, name: &str, required: &[&str], optional: &[&str]) -> Result<Self> {
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(text.as_bytes());
        let headers = rdr
            .headers()
            .map_err(|e| Error::csv(name, 1, "header", e.to_string()))?
            .clone();
        let mut index: Vec<(String, usize)> = Vec::new();
        for col in required {
            match headers.iter().position(|h| h == *col) {
                Some(i) => index.push(((*col).to_string(), i)),
                None => {
                    return Err(Error::csv(
                        name,
                        1,
                        "header",
                        format!(
                            "missing column '{col}' (required: {}; found: {})",
                            required.join(","),
                            headers.iter().collect::<Vec<_>>().join(",")
                        ),
                    ));
                }
            }
        }
        for col in optional {
            if let Some(i) = headers.iter().position(|h| h == *col) {
                index.push(((*col).to_string(), i));
            }
        }
        let mut columns: HashMap<String, Vec<f64>> =
            index.iter().map(|(c, _)| (c.clone(), Vec::new())).collect();
        let mut lines = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                Error::csv(name, line, "row", e.to_string())
            })?;
            let line = rec.position().map_or(0, |p| p.line());
            for (col, i) in &index {
                let raw = rec.get(*i).unwrap_or("");
                let v: f64 = raw.parse().map_err(|_| {
                    Error::csv(name, line, col.clone(), format!("not a number: '{raw}'"))
                })?;
                if !v.is_finite() {
                    return Err(Error::csv(
                        name,
                        line,
                        col.clone(),
                        format!("must be a finite number (got '{raw}')"),
                    ));
                }
                columns.get_mut(col).expect("indexed column").push(v);
            }
            lines.push(line);
        }
        if lines.is_empty() {
            return Err(Error::csv(name, 2, "row", "no data rows"));
        }
        Ok(NumericTable {
            name: name.to_string(),
            columns,
            lines,
        })
    }

    /// Number of data rows.
    pub fn rows(&self) -> usize {
        self.lines.len()
    }

    /// True when the optional column `col` was present.
    pub fn has(&self, col: &str) -> bool {
        self.columns.contains_key(col)
    }

    /// Value of `col` in row `row` (panics if the column was neither required nor present:
    /// check [`NumericTable::has`] for optional columns).
    pub fn get(&self, row: usize, col: &str) -> f64 {
        self.columns[col][row]
    }

    /// The whole column.
    pub fn column(&self, col: &str) -> &[f64] {
        &self.columns[col]
    }

    /// The file line of data row `row`.
    pub fn line(&self, row: usize) -> u64 {
        self.lines[row]
    }

    /// The name given at parse time.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Checks that `col` increases strictly, naming the first offending line.
    pub fn check_increasing(&self, col: &str) -> Result<()> {
        let v = self.column(col);
        for i in 1..v.len() {
            if v[i] <= v[i - 1] {
                return Err(Error::csv(
                    &self.name,
                    self.lines[i],
                    col,
                    format!(
                        "must increase strictly from row to row ({} follows {} on line {})",
                        v[i],
                        v[i - 1],
                        self.lines[i - 1]
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks that every value of `col` lies in `[lo, hi]`, naming the first offending line.
    pub fn check_range(&self, col: &str, lo: f64, hi: f64, unit: &str) -> Result<()> {
        for (i, &v) in self.column(col).iter().enumerate() {
            if !(lo..=hi).contains(&v) {
                return Err(Error::csv(
                    &self.name,
                    self.lines[i],
                    col,
                    format!("{v} is outside the allowed range [{lo}, {hi}] {unit}"),
                ));
            }
        }
        Ok(())
    }
}

/// Writes `bytes` to `path` whole or not at all: the data goes to a temporary file in the
/// same directory, is flushed and synced, then renamed over `path` (atomic on POSIX file
/// systems). An interrupted write leaves at most a stray `.tmp` file, never a truncated
/// output under the final name.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.write(bytes)?;
    f.commit()
}

/// A file written as it goes and still whole or not at all ([`write_atomic`] for output
/// too long to hold): the text goes to a temporary file `.NAME.PID.tmp` in the same
/// directory, [`AtomicFile::commit`] flushes, syncs and renames it over the final name;
/// dropped uncommitted (an error on the way), the temporary file is removed.
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    file: Option<std::io::BufWriter<std::fs::File>>,
}

impl AtomicFile {
    /// Creates the temporary file of `path`.
    pub fn create(path: &Path) -> Result<AtomicFile> {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let file_name = path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_else(|| "output".to_string());
        let tmp = dir.join(format!(".{file_name}.{}.tmp", std::process::id()));
        let file = std::fs::File::create(&tmp).map_err(|e| Error::io(path, &e))?;
        Ok(AtomicFile {
            path: path.to_path_buf(),
            tmp,
            file: Some(std::io::BufWriter::with_capacity(1 << 16, file)),
        })
    }

    /// Appends `bytes`.
    pub fn write(&mut self, bytes: &[u8]) -> Result<()> {
        let f = self.file.as_mut().expect("an uncommitted file");
        f.write_all(bytes).map_err(|e| Error::io(&self.path, &e))
    }

    /// Flushes and syncs the text and renames it over the final name.
    pub fn commit(mut self) -> Result<()> {
        let f = self.file.take().expect("an uncommitted file");
        let result = f
            .into_inner()
            .map_err(std::io::IntoInnerError::into_error)
            .and_then(|f| f.sync_all())
            .and_then(|()| std::fs::rename(&self.tmp, &self.path));
        result.map_err(|e| Error::io(&self.path, &e))
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        // Uncommitted, or the commit failed before the rename: nothing under the final
        // name, no stray temporary file.
        if self.tmp.exists() {
            self.file = None;
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Formats a float for CSV output: shortest representation that round-trips.
pub fn fmt_f64(v: f64) -> String {
    let mut buf = ryu_like(v);
    if buf == "-0" {
        buf = "0".to_string();
    }
    buf
}

fn ryu_like(v: f64) -> String {
    // Rust's `Display` for f64 prints the shortest string that round-trips.
    format!("{v}")
}

/// Formats a float with a fixed number of decimals (for human-facing columns).
pub fn fmt_fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    // Avoid "-0.000".
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

//! A small CSV reader for the demonstration formats: one header line, comma-separated cells,
//! `#` comment lines (`# key: value` lines become metadata), blank lines ignored. Cells are not
//! quoted (names and numbers only). Every error names the line and column.

use std::collections::BTreeMap;

use umbra_engine::Limits;

use super::FormatError;

/// A parsed table: metadata from comments, the header, and the data rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Table<'a> {
    /// `# key: value` comment lines, in order of appearance (later keys win).
    pub metadata: BTreeMap<String, String>,
    /// Column names, trimmed.
    pub header: Vec<&'a str>,
    /// 1-based line of the header.
    pub header_line: usize,
    /// Data rows.
    pub rows: Vec<Row<'a>>,
}

/// One data row.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Row<'a> {
    /// 1-based line number.
    pub line: usize,
    /// Cells with their 1-based start column.
    pub cells: Vec<(usize, &'a str)>,
}

impl Row<'_> {
    /// Parses cell `index` as a finite number.
    pub fn number(&self, index: usize, column_name: &str) -> Result<f64, FormatError> {
        let (column, text) = self.cells[index];
        match text.parse::<f64>() {
            Ok(value) if value.is_finite() => Ok(value),
            _ => Err(FormatError::new(self.line, column, format!("a finite number in column `{column_name}`"), text)),
        }
    }
}

/// Reads `text` as a table of at most [`Limits::max_csv_columns`] columns and
/// [`Limits::max_csv_rows`] rows (the caller checks the text's size).
pub(crate) fn parse<'a>(text: &'a str, limits: &Limits) -> Result<Table<'a>, FormatError> {
    let mut table = Table::default();
    let mut header_seen = false;
    for (index, raw_line) in text.lines().enumerate() {
        let line = index + 1;
        let trimmed = raw_line.trim();
        if trimmed.is_empty() {
            continue;
        }
        if let Some(comment) = trimmed.strip_prefix('#') {
            if let Some((key, value)) = comment.split_once(':') {
                let key = key.trim();
                if !key.is_empty() && !key.contains(' ') {
                    table.metadata.insert(key.to_owned(), value.trim().to_owned());
                }
            }
            continue;
        }
        let cells = split_cells(raw_line, limits.max_csv_columns).map_err(|column| {
            FormatError::new(line, column, format!("at most {} columns (max_csv_columns)", limits.max_csv_columns), "more")
        })?;
        if header_seen {
            if table.rows.len() >= limits.max_csv_rows {
                return Err(FormatError::new(line, 1, format!("at most {} data rows (max_csv_rows)", limits.max_csv_rows), "more"));
            }
            if cells.len() != table.header.len() {
                let column = cells.last().map_or(1, |(column, text)| column + text.len());
                return Err(FormatError::new(
                    line,
                    column,
                    format!("{} comma-separated cells (one per header column)", table.header.len()),
                    format!("{} cells", cells.len()),
                ));
            }
            table.rows.push(Row { line, cells });
        } else {
            for (column, name) in &cells {
                if name.is_empty() {
                    return Err(FormatError::new(line, *column, "a column name in the header", ""));
                }
                if table.header.contains(name) {
                    return Err(FormatError::new(line, *column, "unique column names", format!("a second `{name}`")));
                }
                table.header.push(name);
            }
            table.header_line = line;
            header_seen = true;
        }
    }
    if !header_seen {
        return Err(FormatError::new(1, 1, "a header line with column names", "no header"));
    }
    Ok(table)
}

/// The cells of a line with their 1-based start columns (in characters), in one pass; `Err`
/// gives the column where cell `max_cells + 1` starts.
fn split_cells(line: &str, max_cells: usize) -> Result<Vec<(usize, &str)>, usize> {
    let mut cells = Vec::new();
    let mut start = 0;
    // Characters before `start`.
    let mut start_column = 0;
    for (column, (position, character)) in line.char_indices().chain(std::iter::once((line.len(), ','))).enumerate() {
        if character == ',' {
            if cells.len() == max_cells {
                return Err(start_column + 1);
            }
            let raw = &line[start..position];
            let trimmed = raw.trim_start();
            let leading = raw[..raw.len() - trimmed.len()].chars().count();
            cells.push((start_column + leading + 1, raw.trim()));
            start = position + 1;
            start_column = column + 1;
        }
    }
    Ok(cells)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn reads_metadata_header_and_rows_with_columns() {
        let table = parse("# source: test\n\na, b\n1, 2\n", &Limits::default()).unwrap();
        assert_eq!(table.metadata["source"], "test");
        assert_eq!(table.header, ["a", "b"]);
        assert_eq!(table.rows[0].line, 4);
        assert_eq!(table.rows[0].cells, [(1, "1"), (4, "2")]);
    }

    #[test]
    fn wrong_cell_count_names_line_and_column() {
        let error = parse("a,b\n1,2,3\n", &Limits::default()).unwrap_err();
        assert_eq!((error.line, error.column), (2, 6));
        assert!(error.to_string().contains("2 comma-separated cells"), "{error}");
    }

    #[test]
    fn duplicate_header_is_an_error() {
        let error = parse("a,a\n", &Limits::default()).unwrap_err();
        assert_eq!((error.line, error.column), (1, 3));
    }

    #[test]
    fn rows_and_columns_are_limited() {
        let limits = Limits { max_csv_rows: 2, max_csv_columns: 3, ..Limits::default() };
        assert!(parse("a,b,c\n1,2,3\n4,5,6\n", &limits).is_ok());
        let rows = parse("a,b,c\n1,2,3\n4,5,6\n7,8,9\n", &limits).unwrap_err();
        assert_eq!((rows.line, rows.column), (4, 1));
        assert!(rows.to_string().contains("at most 2 data rows (max_csv_rows)"), "{rows}");
        let columns = parse("a,b,c,d\n", &limits).unwrap_err();
        assert_eq!((columns.line, columns.column), (1, 7));
        assert!(columns.to_string().contains("at most 3 columns (max_csv_columns)"), "{columns}");
    }

    #[test]
    fn bad_number_is_reported_at_its_cell() {
        let table = parse("a,b\n1,x\n", &Limits::default()).unwrap();
        let error = table.rows[0].number(1, "b").unwrap_err();
        assert_eq!((error.line, error.column), (2, 3));
        assert!(error.to_string().contains("finite number in column `b`"));
    }
}

//! The one Markdown table renderer of the reproduction. Each table of a part has a row type, a
//! struct of typed fields built by the measuring code, whose `Row::cells` formats it; a `Table` sets
//! those cells under a header of named, aligned columns and renders the `| a | b |` lines.
//!
//! Header names are escaped (`|` written `\|`); cells are written as given, as the results files
//! have always printed them (CLAIMS.md's cells name "|PS|" unescaped).

/// How a column's cells align: the header's alignment line says `---` (left) or `---:` (right).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    Left,
    Right,
}

/// A row of a table: its cells, one a column, formatted from its typed fields.
pub trait Row {
    fn cells(&self) -> Vec<String>;
}

/// A Markdown table: `| a | b |` lines, the header, its alignment line, then one line a row.
#[derive(Debug, Clone)]
pub struct Table {
    columns: Vec<(String, Align)>,
    rows: Vec<Vec<String>>,
}

/// A `|` in a header would end its cell: written `\|`.
pub fn escape(text: &str) -> String {
    text.replace('|', "\\|")
}

impl Table {
    /// A table of these columns (names as they read: a `|` in one is escaped) and no rows yet.
    pub fn new(columns: &[(&str, Align)]) -> Table {
        Table { columns: columns.iter().map(|&(name, align)| (name.to_string(), align)).collect(), rows: Vec::new() }
    }

    /// Adds a row of cells, written as given (a cell's text is its row's to format).
    ///
    /// # Panics
    /// Where the row has not one cell a column: a table of ragged rows is a bug of its part.
    pub fn push(&mut self, cells: Vec<String>) {
        let n = self.columns.len();
        assert_eq!(cells.len(), n, "a row of {} cells in a table of {n} columns", cells.len());
        self.rows.push(cells);
    }

    /// Adds a typed row.
    pub fn row(&mut self, row: &impl Row) {
        self.push(row.cells());
    }

    /// Adds typed rows, in order.
    pub fn rows<'a, R: Row + 'a>(mut self, rows: impl IntoIterator<Item = &'a R>) -> Table {
        for row in rows {
            self.row(row);
        }
        self
    }

    /// The header line, the alignment line and each row, every line ending in a newline.
    pub fn render(&self) -> String {
        let names: Vec<String> = self.columns.iter().map(|(name, _)| escape(name)).collect();
        let aligns: Vec<&str> = self
            .columns
            .iter()
            .map(|(_, align)| match align {
                Align::Left => "---",
                Align::Right => "---:",
            })
            .collect();
        let mut out = line(&names);
        out.push_str(&format!("|{}|\n", aligns.join("|")));
        for row in &self.rows {
            out.push_str(&line(row));
        }
        out
    }
}

fn line(cells: &[impl AsRef<str>]) -> String {
    let cells: Vec<&str> = cells.iter().map(AsRef::as_ref).collect();
    format!("| {} |\n", cells.join(" | "))
}

#[cfg(test)]
mod tests {
    use super::Align::{Left, Right};
    use super::*;

    struct Pair {
        name: &'static str,
        value: f64,
    }

    impl Row for Pair {
        fn cells(&self) -> Vec<String> {
            vec![self.name.to_string(), format!("{:.2}", self.value)]
        }
    }

    #[test]
    fn a_table_is_its_header_its_alignment_line_and_a_line_a_row() {
        let mut table = Table::new(&[("model", Left), ("seconds", Right)]);
        table.row(&Pair { name: "M1", value: 0.5 });
        table.push(vec!["M2".into(), "-".into()]);
        assert_eq!(table.render(), "| model | seconds |\n|---|---:|\n| M1 | 0.50 |\n| M2 | - |\n");
    }

    #[test]
    fn the_alignment_line_follows_each_column() {
        let table = Table::new(&[("a", Right), ("b", Left), ("c", Left), ("d", Right), ("e", Right)]);
        assert_eq!(table.render(), "| a | b | c | d | e |\n|---:|---|---|---:|---:|\n");
        let table = Table::new(&[("only", Left)]);
        assert_eq!(table.render(), "| only |\n|---|\n");
    }

    #[test]
    fn a_bar_in_a_header_is_escaped_and_a_cell_is_written_as_given() {
        let table = Table::new(&[("model", Left), ("full MDP |PS|", Right), ("|PF| exact", Right)])
            .rows(&[Cells(vec!["M1".into(), "3".into(), "a | b".into()])]);
        assert_eq!(
            table.render(),
            "| model | full MDP \\|PS\\| | \\|PF\\| exact |\n|---|---:|---:|\n| M1 | 3 | a | b |\n"
        );
        assert_eq!(escape("|PS|"), "\\|PS\\|");
        assert_eq!(escape("no bar"), "no bar");
    }

    #[test]
    #[should_panic(expected = "a row of 1 cells in a table of 2 columns")]
    fn a_ragged_row_is_refused() {
        Table::new(&[("a", Left), ("b", Left)]).push(vec!["x".into()]);
    }

    struct Cells(Vec<String>);

    impl Row for Cells {
        fn cells(&self) -> Vec<String> {
            self.0.clone()
        }
    }
}

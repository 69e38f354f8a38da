//! The header line of a recorded log: where the columns the recorder itself reads are.

use crate::touchlog::PositionUnit;

/// The `kind` of a touch of the locating stage.
pub const LOCATE_KIND: &str = "locate";

/// A header line as received, and the columns the recorder reads by name.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// The line as received (without its line ending).
    pub text: String,
    /// The field delimiter: the most frequent of `,`, `;` and tab on the line (`,` on a
    /// tie), as the reader chooses it.
    pub delimiter: char,
    /// Index of the `seq` column.
    pub seq: usize,
    /// Index of the `stylus` column.
    pub stylus: usize,
    /// Index of the `group` column.
    pub group: usize,
    /// Index of the `kind` column.
    pub kind: usize,
    /// The unit of the position columns (the unit of a located centre's answer).
    pub unit: PositionUnit,
}

impl Header {
    /// Reads the columns the recorder needs from a header line.
    ///
    /// # Errors
    /// A message when `seq`, `stylus`, `group` or `kind` is missing, or the positions are
    /// neither `x_m,…` nor `x_mm,…` (the reader checks the rest with the first row).
    pub fn parse(text: &str) -> Result<Header, String> {
        let count = |d: char| text.chars().filter(|&c| c == d).count();
        let (comma, semicolon, tab) = (count(','), count(';'), count('\t'));
        let delimiter = if semicolon > comma && semicolon >= tab {
            ';'
        } else if tab > comma && tab > semicolon {
            '\t'
        } else {
            ','
        };
        let names: Vec<String> = text
            .trim_start_matches('\u{FEFF}')
            .split(delimiter)
            .map(|n| n.trim().to_lowercase())
            .collect();
        let find = |name: &str| {
            names.iter().position(|n| n == name).ok_or_else(|| {
                format!(
                    "the header has no `{name}` column; the recorder needs seq, stylus, group and kind (protocol v1: `seq,stylus,group,kind,x_m,…`)"
                )
            })
        };
        let unit = if names.iter().any(|n| n == "x_m") {
            PositionUnit::Metre
        } else if names.iter().any(|n| n == "x_mm") {
            PositionUnit::Millimetre
        } else {
            return Err(
                "the header has no position columns (x_m,y_m,z_m or x_mm,y_mm,z_mm)".into(),
            );
        };
        Ok(Header {
            text: text.to_string(),
            delimiter,
            seq: find("seq")?,
            stylus: find("stylus")?,
            group: find("group")?,
            kind: find("kind")?,
            unit,
        })
    }

    /// The fields of a row (not unquoted: the protocol's rows carry no quotes).
    pub fn split<'a>(&self, row: &'a str) -> Vec<&'a str> {
        row.split(self.delimiter).collect()
    }

    /// Whether `other` is the same header (the same names in the same order, in any case
    /// and with any spaces around them).
    pub fn same_as(&self, other: &str) -> bool {
        let names = |t: &str| -> Vec<String> {
            t.split(self.delimiter)
                .map(|n| n.trim().to_lowercase())
                .collect()
        };
        names(&self.text) == names(other)
    }
}

/// Whether two rows say the same: field by field, equal text or equal numbers.
pub fn same_row(header: &Header, a: &str, b: &str) -> bool {
    let (fa, fb) = (header.split(a), header.split(b));
    fa.len() == fb.len()
        && fa.iter().zip(&fb).all(|(x, y)| {
            let (x, y) = (x.trim(), y.trim());
            x == y || matches!((x.parse::<f64>(), y.parse::<f64>()), (Ok(u), Ok(v)) if u == v)
        })
}

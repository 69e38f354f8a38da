//! The touch-log reader's fast path for the common case: plain lines without quotes,
//! split at the delimiter in one pass over the bytes (no csv record, no copy of a field).
//!
//! It reads the data rows exactly as the csv reader would for such text, and gives up
//! (`None`, the caller then reads the whole text the general way) on anything it does
//! not handle itself: a quote outside a comment line, a carriage return anywhere but
//! before a line feed, and every problem of a row, so that each error message (file,
//! line, column) is the general path's own.

use super::read::{Fields, LOCATE_KIND, Layout, RotationCache, parse_row};
use super::{ChunkRows, LabelHash, RowPlace, TouchLogBuilder};
use rayon::prelude::*;
use std::collections::HashMap;

/// One data line split at the delimiter: each field as written.
struct SplitLine<'t>(Vec<&'t str>);

impl Fields for SplitLine<'_> {
    #[inline]
    fn raw(&self, i: usize) -> &str {
        self.0[i]
    }
}

/// What ended a line's scan.
enum LineEnd {
    /// A line feed (or the end of the text) at this byte, after the line's text
    /// (a carriage return before the line feed excluded).
    At { text_end: usize, next: usize },
    /// A quote or a lone carriage return: not for the fast path.
    Quirk,
}

/// Splits the line at `start` into `fields` (cleared first), in one pass.
#[inline]
fn split_line<'t>(
    text: &'t str,
    start: usize,
    delimiter: u8,
    fields: &mut Vec<&'t str>,
) -> LineEnd {
    let bytes = text.as_bytes();
    fields.clear();
    let mut field_start = start;
    let mut i = start;
    while i < bytes.len() {
        let b = bytes[i];
        if b == delimiter {
            fields.push(&text[field_start..i]);
            field_start = i + 1;
        } else if b == b'\n' {
            break;
        } else if b == b'"' {
            return LineEnd::Quirk;
        } else if b == b'\r' {
            if bytes.get(i + 1) != Some(&b'\n') {
                return LineEnd::Quirk;
            }
            fields.push(&text[field_start..i]);
            return LineEnd::At {
                text_end: i,
                next: i + 2,
            };
        }
        i += 1;
    }
    fields.push(&text[field_start..i]);
    LineEnd::At {
        text_end: i,
        next: i + 1,
    }
}

/// Every byte 0x01.
const ONES: u64 = u64::from_le_bytes([0x01; 8]);
/// Every byte 0x80.
const HIGHS: u64 = u64::from_le_bytes([0x80; 8]);

/// The high bit of each byte of `word` that may equal the byte of `pattern` (a pattern
/// repeated in every byte): exact for the lowest such byte, possibly also set for a
/// higher byte after it (the caller checks each byte it is given).
#[inline]
fn candidates(word: u64, pattern: u64) -> u64 {
    let x = word ^ pattern;
    x.wrapping_sub(ONES) & !x & HIGHS
}

/// [`split_line`] for text without quotes and carriage returns (the caller checked):
/// the delimiters and the line feed are found eight bytes at a time.
#[inline]
fn split_plain_line<'t>(
    text: &'t str,
    start: usize,
    delimiter: u8,
    fields: &mut Vec<&'t str>,
) -> LineEnd {
    let bytes = text.as_bytes();
    let delimiters = ONES * u64::from(delimiter);
    let line_feeds = ONES * u64::from(b'\n');
    fields.clear();
    let mut field_start = start;
    let mut i = start;
    while i + 8 <= bytes.len() {
        let word = u64::from_le_bytes(bytes[i..i + 8].try_into().expect("eight bytes"));
        let mut hits = candidates(word, delimiters) | candidates(word, line_feeds);
        while hits != 0 {
            let at = i + (hits.trailing_zeros() / 8) as usize;
            hits &= hits - 1;
            let b = bytes[at];
            if b == delimiter {
                fields.push(&text[field_start..at]);
                field_start = at + 1;
            } else if b == b'\n' {
                fields.push(&text[field_start..at]);
                return LineEnd::At {
                    text_end: at,
                    next: at + 1,
                };
            }
        }
        i += 8;
    }
    // The last bytes of the text, one at a time.
    while i < bytes.len() {
        let b = bytes[i];
        if b == delimiter {
            fields.push(&text[field_start..i]);
            field_start = i + 1;
        } else if b == b'\n' {
            break;
        }
        i += 1;
    }
    fields.push(&text[field_start..i]);
    LineEnd::At {
        text_end: i,
        next: i + 1,
    }
}

/// The end of the comment line at `start` (as [`LineEnd`]), or a quirk for a lone
/// carriage return in it.
fn skip_line(bytes: &[u8], start: usize) -> LineEnd {
    let end = bytes[start..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(bytes.len(), |n| start + n);
    let body = &bytes[start..end];
    let body = body.strip_suffix(b"\r").unwrap_or(body);
    if body.contains(&b'\r') {
        return LineEnd::Quirk;
    }
    LineEnd::At {
        text_end: end,
        next: end + 1,
    }
}

/// Bytes of text one task reads: a piece ends at the first line end after this many.
pub(super) const PIECE_BYTES: usize = 1 << 18;

/// Pieces read at once (in parallel) before their rows go into the builder, in file
/// order: bounds the memory of rows read but not yet added.
pub(super) const PIECES_AT_ONCE: usize = 16;

/// The rows of a batch of pieces, in file order: each piece's rows and number of lines,
/// or `None` for a piece that needs the general path.
pub(super) type ReadPieces = Vec<Option<(ChunkRows, u64)>>;

/// How data text `data` can be read here: `Some(true)` without a carriage return (lines
/// split a word at a time, [`split_plain_line`]), `Some(false)` with one, `None` for a
/// quote (the general path; a quote after a carriage return is found by the line scan).
pub(super) fn plain_text(data: &[u8]) -> Option<bool> {
    match memchr::memchr2(b'"', b'\r', data) {
        Some(i) if data[i] == b'"' => None,
        Some(_) => Some(false),
        None => Some(true),
    }
}

/// Reads the pieces `[a, b)` of `text` on the rayon pool, in file order.
pub(super) fn read_pieces(
    text: &str,
    pieces: &[(usize, usize)],
    plain: bool,
    layout: &Layout,
) -> ReadPieces {
    pieces
        .par_iter()
        .map(|&(a, b)| read_piece(&text[a..b], plain, layout))
        .collect()
}

/// Adds pieces' rows to a builder in file order, counting the lines.
pub(super) struct RowAdder {
    /// The log so far.
    pub(super) builder: TouchLogBuilder,
    /// The line of the next piece's first line.
    line: u64,
    /// The rows added.
    pub(super) rows: usize,
}

impl RowAdder {
    /// An adder into `builder` whose first piece begins on line `line`.
    pub(super) fn new(builder: TouchLogBuilder, line: u64) -> Self {
        RowAdder {
            builder,
            line,
            rows: 0,
        }
    }

    /// Adds a batch's pieces in file order; false when one needs the general path.
    pub(super) fn add(&mut self, read: ReadPieces, layout: &Layout) -> bool {
        for piece in read {
            let Some((chunk, piece_lines)) = piece else {
                return false;
            };
            if self
                .builder
                .push_chunk(&chunk, self.line, layout.format)
                .is_err()
            {
                return false;
            }
            self.rows += chunk.len();
            self.line += piece_lines;
        }
        true
    }

    /// The builder, `None` when no row was added.
    pub(super) fn finish(self) -> Option<TouchLogBuilder> {
        (self.rows > 0).then_some(self.builder)
    }
}

/// Reads the data rows of `text` from byte `start` (the beginning of line `line`) into a
/// builder: `Some(None)` when there are none, `None` when the general path must read the
/// text (a quirk or a problem). The text is read in pieces of about `piece_bytes`
/// ([`PIECE_BYTES`]), several at once on the rayon pool, and their rows are added in file
/// order: the log is the same whatever the pieces and the number of threads.
pub(super) fn read_rows_fast(
    text: &str,
    start: usize,
    line: u64,
    layout: &Layout,
    piece_bytes: usize,
) -> Option<Option<TouchLogBuilder>> {
    let bytes = text.as_bytes();
    let start = start.min(bytes.len());
    let data = &bytes[start..];
    let plain = plain_text(data)?;
    // Room for every line, so that the arrays never grow by copying.
    let lines = memchr::memchr_iter(b'\n', data).count() + 1;
    let mut adder = RowAdder::new(TouchLogBuilder::with_capacity(lines), line);
    let pieces = piece_bounds(bytes, start, piece_bytes.max(1));
    // Each batch is added while the next is read (the adding is sequential).
    let mut pending: Option<ReadPieces> = None;
    for batch in pieces.chunks(PIECES_AT_ONCE) {
        let (read, added) = rayon::join(
            || read_pieces(text, batch, plain, layout),
            || pending.take().is_none_or(|p| adder.add(p, layout)),
        );
        if !added {
            return None;
        }
        pending = Some(read);
    }
    if !pending.is_none_or(|p| adder.add(p, layout)) {
        return None;
    }
    Some(adder.finish())
}

/// The pieces `[a, b)` of `bytes[start..]`: each ends after a line feed (or at the end)
/// once it holds `piece_bytes`.
pub(super) fn piece_bounds(bytes: &[u8], start: usize, piece_bytes: usize) -> Vec<(usize, usize)> {
    let mut pieces = Vec::with_capacity((bytes.len() - start) / piece_bytes + 1);
    let mut a = start;
    while a < bytes.len() {
        let b = match (a + piece_bytes).min(bytes.len()) {
            end if end == bytes.len() => end,
            end => memchr::memchr(b'\n', &bytes[end - 1..]).map_or(bytes.len(), |n| end + n),
        };
        pieces.push((a, b));
        a = b;
    }
    pieces
}

/// Reads the lines of one piece (whole lines): its rows, and the number of lines it
/// holds. `None` for a quirk or a problem (the general path then reads the text).
fn read_piece(text: &str, plain: bool, layout: &Layout) -> Option<(ChunkRows, u64)> {
    let bytes = text.as_bytes();
    // About 90 bytes a row in a typical log.
    let estimate = bytes.len() / 64 + 1;
    let mut chunk = ChunkRows::with_capacity(estimate);
    let mut index: HashMap<(&str, &str), u32, LabelHash> = HashMap::default();
    let mut last: Option<u32> = None;
    let mut fields = SplitLine(Vec::with_capacity(layout.width));
    let mut rotations = RotationCache::default();
    let mut line = 0u64;
    let mut pos = 0;
    while pos < bytes.len() {
        let this_line = line;
        line += 1;
        if bytes[pos] == b'#' {
            match skip_line(bytes, pos) {
                LineEnd::At { next, .. } => pos = next,
                LineEnd::Quirk => return None,
            }
            continue;
        }
        let end = if plain {
            split_plain_line(text, pos, layout.delimiter, &mut fields.0)
        } else {
            split_line(text, pos, layout.delimiter, &mut fields.0)
        };
        let (text_end, next) = match end {
            LineEnd::At { text_end, next } => (text_end, next),
            LineEnd::Quirk => return None,
        };
        let empty = text_end == pos;
        pos = next;
        if empty || (fields.0.len() == 1 && fields.0[0].trim_ascii().is_empty()) {
            continue;
        }
        if fields.0.len() != layout.width {
            return None;
        }
        let (place, row, raw) = parse_row(layout, &fields, this_line, &mut rotations).ok()?;
        if fields.raw(layout.kind).trim_ascii() == LOCATE_KIND {
            continue;
        }
        // The place again, borrowed from the text rather than the line's fields.
        let in_text = |i: usize| fields.0[i].trim_ascii();
        let place = RowPlace {
            stylus: in_text(layout.stylus),
            group: in_text(layout.group),
            station: layout.station.map_or(super::DEFAULT_STATION, in_text),
            kind: place.kind,
        };
        let same = |g: u32| {
            let p = chunk.group(g);
            p.stylus == place.stylus && p.group == place.group
        };
        let g = match last.filter(|&g| same(g)) {
            Some(g) => g,
            None => *index
                .entry((place.stylus, place.group))
                .or_insert_with(|| chunk.add_group(place)),
        };
        let first = chunk.group(g);
        // A group that mixes kinds or stations: the general path's error.
        if first.kind != place.kind || first.station != place.station {
            return None;
        }
        last = Some(g);
        chunk.push(g, u32::try_from(this_line).ok()?, row, raw);
    }
    Some((chunk, line))
}

//! Reading a touch-log file in blocks, so that a big log never holds its whole text:
//! the peak memory is the log itself plus a few blocks.
//!
//! Each block holds whole lines. Its comment lines are kept (with their line numbers),
//! its rows are read by the fast path ([`super::fast_rows`]) in pieces on the rayon pool,
//! and they are added to the log while the next block is read from the file. The result
//! is the log [`super::parse_touch_log_with`] makes of the whole text, bit for bit. On
//! anything the fast path leaves to the general one (a quote, a problem in a row or a
//! comment, a file that is not UTF-8, an I/O error), this reader gives up and the caller
//! reads the whole text the general way, so every message is that path's own.

use super::fast_rows::{
    PIECE_BYTES, PIECES_AT_ONCE, ReadPieces, RowAdder, piece_bounds, plain_text, read_pieces,
};
use super::read::{Head, ReadOptions, comment_lines, complete_log, read_comments, read_head};
use super::{TouchLog, TouchLogBuilder};
use std::fs::File;
use std::io::Read;
use std::path::Path;

/// Bytes of a block: the pieces read at once.
const BLOCK_BYTES: usize = PIECE_BYTES * PIECES_AT_ONCE;

/// The blocks of a file, each of whole lines.
struct Blocks {
    file: File,
    /// The bytes read after the last block's last line feed.
    carry: Vec<u8>,
    /// Whether the file has been read to its end.
    end: bool,
}

impl Blocks {
    /// The next block: at least `bytes` bytes unless the file ends first, ending after a
    /// line feed or at the end of the file; `None` after the last one.
    fn next(&mut self, bytes: usize) -> std::io::Result<Option<Vec<u8>>> {
        let mut block = std::mem::take(&mut self.carry);
        let mut want = bytes;
        loop {
            if !self.end && block.len() < want {
                let missing = want - block.len();
                block.reserve(missing);
                let read = (&mut self.file)
                    .take(missing as u64)
                    .read_to_end(&mut block)?;
                self.end = read < missing;
            }
            if self.end {
                return Ok((!block.is_empty()).then_some(block));
            }
            if let Some(last) = memchr::memrchr(b'\n', &block) {
                self.carry = block.split_off(last + 1);
                return Ok(Some(block));
            }
            // A line longer than the block: read on.
            want += bytes;
        }
    }
}

/// The comment lines of the blocks read so far, with their line numbers.
#[derive(Default)]
struct CommentLines(Vec<(u64, String)>);

impl CommentLines {
    /// Keeps the comment lines of `text` (whole lines beginning on line `first_line`);
    /// the number of line feeds in it.
    fn scan(&mut self, text: &str, first_line: u64) -> u64 {
        self.0
            .extend(comment_lines(text).map(|(n, line)| (first_line + n - 1, line.to_string())));
        memchr::memchr_iter(b'\n', text.as_bytes()).count() as u64
    }
}

/// Reads the log at `path` block by block; `None` when the caller must read the whole
/// text (see the module's documentation).
pub(super) fn read_streamed(path: &Path, options: &ReadOptions) -> Option<TouchLog> {
    read_in_blocks(path, options, BLOCK_BYTES, PIECE_BYTES)
}

/// [`read_streamed`] in blocks of about `block_bytes`, read in pieces of about
/// `piece_bytes`.
fn read_in_blocks(
    path: &Path,
    options: &ReadOptions,
    block_bytes: usize,
    piece_bytes: usize,
) -> Option<TouchLog> {
    let file = File::open(path).ok()?;
    let size = file.metadata().ok()?.len();
    let mut blocks = Blocks {
        file,
        carry: Vec::new(),
        end: false,
    };
    // The first block: the header line and the rows after it.
    let mut first = blocks.next(block_bytes).ok()??;
    while !blocks.end && !holds_header(&first) {
        first.extend(blocks.next(block_bytes).ok()??);
    }
    let first = String::from_utf8(first).ok()?;
    let bom = if first.starts_with('\u{FEFF}') {
        '\u{FEFF}'.len_utf8()
    } else {
        0
    };
    let text = &first[bom..];
    let Head {
        layout,
        header_line,
        data_start,
        ..
    } = read_head(text, path, options).ok()?;
    let data_start = data_start?;
    let layout = &layout;
    let mut comments = CommentLines::default();
    let mut next_line = 1 + comments.scan(text, 1);
    // Room for the rows the first block's line length predicts, so that the arrays
    // rarely grow (a growth moves them, it does not copy them twice over); never more
    // than the file could hold (a row has at least 16 bytes).
    let first_lines = memchr::memchr_iter(b'\n', &text.as_bytes()[data_start..]).count() + 1;
    let data_bytes = (text.len() - data_start).max(1) as u64;
    let rows = (first_lines as u64 * size.div_ceil(data_bytes)).min(size / 16);
    let builder = TouchLogBuilder::with_capacity(rows.min(1 << 32) as usize + 16);
    let mut adder = RowAdder::new(builder, header_line + 1);
    // The block being read: its text and where its rows begin.
    let mut block = (first, bom + data_start);
    let mut pending: Option<ReadPieces> = None;
    loop {
        let (owned, start) = &block;
        let text = &owned[..];
        let data = &text.as_bytes()[*start..];
        let plain = plain_text(data)?;
        let pieces = piece_bounds(text.as_bytes(), *start, piece_bytes);
        // This block's rows are read while the last block's are added and the next block
        // is read from the file.
        let (read, (added, next)) = rayon::join(
            || read_pieces(text, &pieces, plain, layout),
            || {
                let added = pending.take().is_none_or(|p| adder.add(p, layout));
                (added, blocks.next(block_bytes))
            },
        );
        if !added {
            return None;
        }
        pending = Some(read);
        let Some(next) = next.ok()? else {
            break;
        };
        let next = String::from_utf8(next).ok()?;
        next_line += comments.scan(&next, next_line);
        block = (next, 0);
    }
    if !pending.is_none_or(|p| adder.add(p, layout)) {
        return None;
    }
    let comments = read_comments(comments.0.iter().map(|(n, l)| (*n, l.as_str())), path).ok()?;
    complete_log(adder.finish(), layout, comments, path, header_line).ok()
}

/// Whether `block` (the beginning of a file) holds the whole header line: the first line
/// that is not a comment or empty, ended by a line feed.
fn holds_header(block: &[u8]) -> bool {
    let block = block.strip_prefix("\u{FEFF}".as_bytes()).unwrap_or(block);
    let (start, _) = super::read::record_start(block, 0, 1);
    memchr::memchr(b'\n', &block[start..]).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::touchlog::parse_touch_log_with;

    /// `doc` read from a file in blocks of `block` bytes (pieces of a quarter of that)
    /// and read whole by the general entry point, as debug text.
    fn both(doc: &str, block: usize) -> (Option<String>, String) {
        static FILES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = FILES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let path =
            std::env::temp_dir().join(format!("tcpcal-stream-read-{}-{n}.csv", std::process::id()));
        std::fs::write(&path, doc).unwrap();
        let options = ReadOptions::default();
        let streamed = read_in_blocks(&path, &options, block, (block / 4).max(1));
        let whole = parse_touch_log_with(doc.as_bytes(), &path, &options);
        std::fs::remove_file(&path).unwrap();
        (
            streamed.map(|log| format!("{log:?}")),
            match whole {
                Ok(log) => format!("{log:?}"),
                Err(e) => format!("error: {e}"),
            },
        )
    }

    fn assert_streams(doc: &str) {
        for block in [1, 7, 64, 200, 1 << 20] {
            let (streamed, whole) = both(doc, block);
            assert_eq!(streamed.as_ref(), Some(&whole), "block {block}:\n{doc}");
        }
    }

    fn assert_left_to_the_general_path(doc: &str) {
        for block in [7, 64, 1 << 20] {
            assert_eq!(both(doc, block).0, None, "block {block}:\n{doc}");
        }
    }

    const HEADER: &str = "# sphere_radius_mm=12.5, ball_radius_mm=1\n\
        # truth: stylus=main tcp_mm=1,2,300\n\
        stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\n";

    fn rows(n: usize) -> String {
        (0..n)
            .map(|i| {
                let stylus = if i % 3 == 0 { "upper" } else { "main" };
                let group = if i % 11 == 0 { i % 4 } else { i / 7 };
                let note = if i % 13 == 5 { "# a note\n\n" } else { "" };
                format!(
                    "{note}{stylus},{group},sphere,{i}.25,{},-{i}.5,{},20,180\n",
                    i % 9,
                    group % 5
                )
            })
            .collect()
    }

    #[test]
    fn a_file_read_in_blocks_is_the_whole_texts_log() {
        let doc = format!("{HEADER}{}", rows(120));
        assert_streams(&doc);
        assert_streams(doc.trim_end());
        assert_streams(&format!("\u{FEFF}{doc}"));
        assert_streams(&doc.replace('\n', "\r\n"));
        let semicolons = "stylus;group;kind;x_mm;y_mm;z_mm;a_deg;b_deg;c_deg\n";
        assert_streams(&format!("{semicolons}{}", rows(120).replace(',', ";")));
        // A preamble longer than a block, comments that state radii and truths late in
        // the file, a locating row and a line longer than a block.
        let preamble = "# a long preamble line\n".repeat(40);
        let late = "# truth: sphere_center_mm=1,2,3\n# ball_radius_mm=1\n";
        let long = format!("main,1,sphere,1.{},2,3,0,20,180\n", "0".repeat(300));
        let doc = format!(
            "{preamble}{HEADER}{}main,locate,locate,1,2,3,0,0,0\n{late}{long}{}",
            rows(50),
            rows(30)
        );
        assert_streams(&doc);
    }

    #[test]
    fn what_the_fast_path_does_not_read_goes_to_the_general_path() {
        let good = format!("{HEADER}{}", rows(40));
        for bad in [
            "main,1,sphere,1,x,3,0,0,0\n",
            "\"main\",1,sphere,1,2,3,0,0,0\n",
            "main,1,point,1,2,3,0,0,0\n",
            "# sphere_radius_mm=13\n",
            "main,1,sphere,1,2\r,3,0,0,0\n",
        ] {
            let at = good.len() * 2 / 3;
            let at = at + good[at..].find('\n').unwrap() + 1;
            let doc = format!("{}{bad}{}", &good[..at], &good[at..]);
            assert_left_to_the_general_path(&doc);
            let whole = both(&doc, 64).1;
            assert_eq!(
                whole.starts_with("error"),
                !bad.starts_with('"'),
                "{bad}: {whole}"
            );
        }
        assert_left_to_the_general_path(HEADER);
        assert_left_to_the_general_path("");
        let mut not_utf8 = good.into_bytes();
        not_utf8[200] = 0xFF;
        let path = std::env::temp_dir().join(format!(
            "tcpcal-stream-read-{}-bytes.csv",
            std::process::id()
        ));
        std::fs::write(&path, &not_utf8).unwrap();
        let streamed = read_in_blocks(&path, &ReadOptions::default(), 64, 16);
        std::fs::remove_file(&path).unwrap();
        assert!(streamed.is_none());
    }
}

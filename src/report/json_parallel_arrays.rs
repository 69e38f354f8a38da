//! The big arrays of a `calibrate --json` report (each stylus's `groups` and `touches`)
//! rendered in chunks on the rayon pool and written in order, while the rest of the
//! report goes through serde_json's pretty printer: the same bytes as that printer
//! writes for the whole report.
//!
//! A node of such an array hands it over through a thread-local slot and serialises a
//! unit; the formatter ([`Pretty::parallel`]) sees the slot filled when it is asked for
//! that `null` and writes the array instead. Each chunk is printed as an array by a
//! pretty printer that starts at the array's depth ([`Pretty`], serde_json's
//! `PrettyFormatter` with a starting depth), and written without its brackets: the
//! elements and the separators are then those the printer writes for the whole array.

use serde::Serialize;
use serde_json::ser::Formatter;
use std::cell::Cell;
use std::io::{self, Write};
use std::ops::Range;

/// Elements a task renders.
const CHUNK: usize = 4096;
/// Chunks rendered at once, while the ones before them are written.
const CHUNKS_AT_ONCE: usize = 16;
/// The pretty printer's indentation of one level.
const INDENT: &[u8] = b"  ";

/// A big array of the report: the `groups` or the `touches` of stylus `stylus` (index
/// into the calibration's styli).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum BigArray {
    /// The stylus's `groups`.
    Groups(usize),
    /// The stylus's `touches`.
    Touches(usize),
}

thread_local! {
    /// Whether a [`Pretty::parallel`] formatter is writing on this thread.
    static WRITING: Cell<bool> = const { Cell::new(false) };
    /// The array handed over to it, to write in place of the next `null`.
    static HANDED: Cell<Option<BigArray>> = const { Cell::new(None) };
}

/// Hands `array` to the [`Pretty::parallel`] formatter writing on this thread, which
/// writes it in place of the unit the caller serialises next; false when no such
/// formatter is writing (the caller then serialises the array itself).
pub(super) fn hand_over(array: BigArray) -> bool {
    let writing = WRITING.get();
    if writing {
        HANDED.set(Some(array));
    }
    writing
}

/// Renders the elements of a [`BigArray`]: their number, and element `i` appended to a
/// serde_json serialiser.
pub(super) trait RenderArrays: Sync {
    /// The number of elements of `array`.
    fn len(&self, array: BigArray) -> usize;
    /// Elements `range` of `array` as a pretty JSON array that stands `depth` levels
    /// deep ([`pretty_elements`]).
    fn render(&self, array: BigArray, range: Range<usize>, depth: usize) -> Vec<u8>;
}

/// Elements `range` of `element` as a pretty JSON array that stands `depth` levels deep
/// (`[\n{indent}  …\n{indent}]`, the indent of `depth` levels).
pub(super) fn pretty_elements<T: Serialize>(
    range: Range<usize>,
    depth: usize,
    element: impl Fn(usize) -> T,
) -> Vec<u8> {
    struct Elements<F>(Range<usize>, F);
    impl<T: Serialize, F: Fn(usize) -> T> Serialize for Elements<F> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            s.collect_seq(self.0.clone().map(&self.1))
        }
    }
    let mut out = Vec::with_capacity(range.len() * 64);
    let mut serializer = serde_json::Serializer::with_formatter(&mut out, Pretty::at(depth));
    Elements(range, element)
        .serialize(&mut serializer)
        .expect("a report element is plain JSON");
    out
}

/// serde_json's `PrettyFormatter` (two spaces a level) starting `depth` levels deep:
/// the same bytes, level for level. Made by [`Pretty::parallel`], it also writes the
/// arrays handed over ([`hand_over`]) in parallel chunks.
pub(super) struct Pretty<'r> {
    /// Containers open, counting the levels it starts at.
    depth: usize,
    /// Whether the innermost open container has a value.
    has_value: bool,
    /// What renders the handed-over arrays; `None` for a plain printer.
    arrays: Option<&'r dyn RenderArrays>,
}

impl<'r> Pretty<'r> {
    /// A printer whose first value stands `depth` levels deep.
    pub(super) fn at(depth: usize) -> Self {
        Pretty {
            depth,
            has_value: false,
            arrays: None,
        }
    }

    /// A printer for one report on this thread, rendering the arrays handed over with
    /// `arrays`.
    pub(super) fn parallel(arrays: &'r dyn RenderArrays) -> Self {
        WRITING.set(true);
        HANDED.set(None);
        Pretty {
            arrays: Some(arrays),
            ..Pretty::at(0)
        }
    }

    fn indent<W: ?Sized + Write>(&self, w: &mut W) -> io::Result<()> {
        for _ in 0..self.depth {
            w.write_all(INDENT)?;
        }
        Ok(())
    }

    fn open<W: ?Sized + Write>(&mut self, w: &mut W, bracket: &[u8]) -> io::Result<()> {
        self.depth += 1;
        self.has_value = false;
        w.write_all(bracket)
    }

    fn close<W: ?Sized + Write>(&mut self, w: &mut W, bracket: &[u8]) -> io::Result<()> {
        self.depth -= 1;
        if self.has_value {
            w.write_all(b"\n")?;
            self.indent(w)?;
        }
        w.write_all(bracket)
    }

    fn item<W: ?Sized + Write>(&mut self, w: &mut W, first: bool) -> io::Result<()> {
        w.write_all(if first { b"\n" } else { b",\n" })?;
        self.indent(w)
    }
}

impl Formatter for Pretty<'_> {
    fn write_null<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        match self
            .arrays
            .and_then(|arrays| HANDED.take().map(|a| (arrays, a)))
        {
            Some((arrays, array)) => self.write_array(w, arrays, array),
            None => w.write_all(b"null"),
        }
    }

    fn begin_array<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.open(w, b"[")
    }

    fn end_array<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.close(w, b"]")
    }

    fn begin_array_value<W: ?Sized + Write>(&mut self, w: &mut W, first: bool) -> io::Result<()> {
        self.item(w, first)
    }

    fn end_array_value<W: ?Sized + Write>(&mut self, _w: &mut W) -> io::Result<()> {
        self.has_value = true;
        Ok(())
    }

    fn begin_object<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.open(w, b"{")
    }

    fn end_object<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.close(w, b"}")
    }

    fn begin_object_key<W: ?Sized + Write>(&mut self, w: &mut W, first: bool) -> io::Result<()> {
        self.item(w, first)
    }

    fn begin_object_value<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        w.write_all(b": ")
    }

    fn end_object_value<W: ?Sized + Write>(&mut self, _w: &mut W) -> io::Result<()> {
        self.has_value = true;
        Ok(())
    }
}

impl Pretty<'_> {
    /// Writes `array` at the current depth: its elements one level deeper.
    fn write_array<W: ?Sized + Write>(
        &self,
        w: &mut W,
        arrays: &dyn RenderArrays,
        array: BigArray,
    ) -> io::Result<()> {
        let n = arrays.len(array);
        if n == 0 {
            return w.write_all(b"[]");
        }
        let depth = self.depth;
        let chunks: Vec<Range<usize>> = (0..n)
            .step_by(CHUNK)
            .map(|a| a..(a + CHUNK).min(n))
            .collect();
        let render = |batch: &[Range<usize>]| -> Vec<Vec<u8>> {
            use rayon::prelude::*;
            batch
                .par_iter()
                .map(|r| {
                    // Without the brackets: `\n{indent}  a,\n{indent}  b`.
                    let mut chunk = arrays.render(array, r.clone(), depth);
                    chunk.truncate(chunk.len() - 2 - INDENT.len() * depth);
                    chunk.remove(0);
                    chunk
                })
                .collect()
        };
        w.write_all(b"[")?;
        let mut batches = chunks.chunks(CHUNKS_AT_ONCE);
        let mut ready = batches.next().map(render).unwrap_or_default();
        let mut first = true;
        loop {
            let next = batches.next();
            let mut rendered = Vec::new();
            let written = rayon::in_place_scope(|scope| {
                if let Some(batch) = next {
                    scope.spawn(|_| rendered = render(batch));
                }
                for chunk in &ready {
                    if !first {
                        w.write_all(b",")?;
                    }
                    first = false;
                    w.write_all(chunk)?;
                }
                io::Result::Ok(())
            });
            written?;
            if next.is_none() {
                break;
            }
            ready = rendered;
        }
        w.write_all(b"\n")?;
        self.indent(w)?;
        w.write_all(b"]")
    }
}

impl Drop for Pretty<'_> {
    fn drop(&mut self) {
        if self.arrays.is_some() {
            WRITING.set(false);
            HANDED.set(None);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Numbers(Vec<Vec<(String, f64)>>);

    impl RenderArrays for Numbers {
        fn len(&self, array: BigArray) -> usize {
            match array {
                BigArray::Groups(k) | BigArray::Touches(k) => self.0[k].len(),
            }
        }
        fn render(&self, array: BigArray, range: Range<usize>, depth: usize) -> Vec<u8> {
            let (BigArray::Groups(k) | BigArray::Touches(k)) = array;
            pretty_elements(
                range,
                depth,
                |i| serde_json::json!({"label": self.0[k][i].0, "v": self.0[k][i].1, "nested": [1, {"a": null}]}),
            )
        }
    }

    struct Doc<'n>(&'n Numbers);

    impl Serialize for Doc<'_> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            use serde::ser::SerializeMap;
            struct Arr(BigArray);
            impl Serialize for Arr {
                fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                    assert!(hand_over(self.0), "a parallel writer");
                    s.serialize_unit()
                }
            }
            let mut m = s.serialize_map(None)?;
            m.serialize_entry("a", &serde_json::Value::Null)?;
            for k in 0..self.0.0.len() {
                m.serialize_entry(&format!("s{k}"), &[Arr(BigArray::Touches(k))])?;
            }
            m.serialize_entry("z", &Arr(BigArray::Groups(0)))?;
            m.end()
        }
    }

    #[test]
    fn arrays_written_in_parallel_chunks_are_the_pretty_printers_bytes() {
        let sizes = [
            0,
            1,
            CHUNK - 1,
            CHUNK,
            CHUNK * CHUNKS_AT_ONCE + 3,
            3 * CHUNK + 1,
        ];
        let numbers = Numbers(
            sizes
                .iter()
                .map(|&n| {
                    (0..n)
                        .map(|i| (format!("g\n{i}\""), i as f64 * 0.1))
                        .collect()
                })
                .collect(),
        );
        let mut parallel = Vec::new();
        {
            let formatter = Pretty::parallel(&numbers);
            let mut ser = serde_json::Serializer::with_formatter(&mut parallel, formatter);
            Doc(&numbers).serialize(&mut ser).unwrap();
        }
        let value = serde_json::json!({
            "a": null,
            "z": numbers.0[0].iter().map(|_| 0).collect::<Vec<_>>(),
        });
        let mut expected = serde_json::Map::new();
        expected.insert("a".into(), serde_json::Value::Null);
        for (k, rows) in numbers.0.iter().enumerate() {
            let elements: Vec<serde_json::Value> = rows
                .iter()
                .map(|(l, v)| serde_json::json!({"label": l, "v": v, "nested": [1, {"a": null}]}))
                .collect();
            expected.insert(format!("s{k}"), serde_json::json!([elements]));
        }
        expected.insert("z".into(), value["z"].clone());
        let expected = serde_json::to_vec_pretty(&serde_json::Value::Object(expected)).unwrap();
        assert_eq!(
            String::from_utf8(parallel).unwrap(),
            String::from_utf8(expected).unwrap()
        );
        // Without the formatter, nothing is handed over.
        assert!(!WRITING.get());
    }
}

//! Collects warnings, at most [`PER_KIND`] of each kind, so that a million-row log with
//! a systematic problem gives a readable list, not a million lines.

/// At most this many warnings of one kind are kept; the rest are counted.
pub const PER_KIND: usize = 10;

/// A bounded list of warnings.
#[derive(Debug, Default)]
pub struct Warnings {
    messages: Vec<String>,
    kinds: Vec<(String, usize)>,
}

impl Warnings {
    /// Adds a warning of a kind (e.g. `"outlier main"`).
    pub fn push(&mut self, kind: &str, message: String) {
        let count = match self.kinds.iter_mut().find(|(k, _)| k == kind) {
            Some((_, n)) => n,
            None => {
                self.kinds.push((kind.to_string(), 0));
                &mut self.kinds.last_mut().expect("just pushed").1
            }
        };
        *count += 1;
        if *count <= PER_KIND {
            self.messages.push(message);
        }
    }

    /// The kept messages, then one line per kind that had more.
    pub fn finish(self) -> Vec<String> {
        let mut out = self.messages;
        for (kind, n) in self.kinds {
            if n > PER_KIND {
                out.push(format!(
                    "… and {} more warnings of this kind ({kind})",
                    n - PER_KIND
                ));
            }
        }
        out
    }
}

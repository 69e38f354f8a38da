//! Collects warnings, at most [`PER_KIND`] of each kind, so that a million-row log with
//! a systematic problem gives a readable list, not a million lines.

/// At most this many warnings of one kind are kept; the rest are counted.
pub const PER_KIND: usize = 10;

/// A bounded list of warnings.
#[derive(Debug, Default)]
pub struct Warnings {
    messages: Vec<String>,
    kinds: Vec<(String, usize)>,
    /// Nothing is kept or formatted ([`Warnings::silent`]).
    silent: bool,
}

impl Warnings {
    /// A list that keeps nothing: for a caller that reads no warning (a study's trial),
    /// so that no message is formatted.
    pub fn silent() -> Self {
        Warnings {
            silent: true,
            ..Warnings::default()
        }
    }

    /// Whether a warning pushed now would be kept or counted (false for a
    /// [`Warnings::silent`] list): a caller may skip the work of building one.
    pub fn wanted(&self) -> bool {
        !self.silent
    }

    /// Adds a warning of a kind (e.g. `"outlier main"`).
    pub fn push(&mut self, kind: &str, message: String) {
        self.push_with(kind, || message);
    }

    /// [`Warnings::push`] with the message built only when it is kept (the first
    /// [`PER_KIND`] of its kind, and never on a silent list).
    pub fn push_with(&mut self, kind: &str, message: impl FnOnce() -> String) {
        if self.silent {
            return;
        }
        let count = match self.kinds.iter_mut().find(|(k, _)| k == kind) {
            Some((_, n)) => n,
            None => {
                self.kinds.push((kind.to_string(), 0));
                &mut self.kinds.last_mut().expect("just pushed").1
            }
        };
        *count += 1;
        if *count <= PER_KIND {
            self.messages.push(message());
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_message_is_built_only_when_kept() {
        let mut built = 0;
        let mut w = Warnings::default();
        for i in 0..PER_KIND + 3 {
            w.push_with("kind", || {
                built += 1;
                format!("warning {i}")
            });
        }
        assert_eq!(built, PER_KIND);
        let out = w.finish();
        assert_eq!(out.len(), PER_KIND + 1);
        assert!(out[PER_KIND].contains("3 more warnings of this kind (kind)"));

        let mut silent = Warnings::silent();
        assert!(!silent.wanted());
        silent.push_with("kind", || unreachable!("a silent list builds no message"));
        silent.push("kind", "kept?".into());
        assert!(silent.finish().is_empty());
    }
}

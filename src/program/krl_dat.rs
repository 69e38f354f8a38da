//! Reading the captured poses back from a KUKA data list (`.dat`) exported from the
//! controller after a run of a `tcpcal program --target krl --transport datalist`
//! program: the lines `CAPT_POS[i]={X …,Y …,Z …,A …,B …,C …,S …,T …}` and
//! `CAPT_AXIS[i]={A1 …,…,A6 …}` the controller writes into the data list, and the
//! program's `;tcpcal: run=… touches=N locate=L` line.

use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::path::Path;

/// One captured touch of the data list, in the controller's units (mm, degrees).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CapturedTouch {
    /// The touch's sequence number (the array index), from 1.
    pub seq: usize,
    /// `X, Y, Z` (mm) and `A, B, C` (degrees) of the flange at the trigger.
    pub pose: [f64; 6],
    /// `A1..A6` at the trigger, degrees.
    pub joints: [f64; 6],
}

/// What the data list says.
#[derive(Debug, Clone, PartialEq)]
pub struct KrlDataList {
    /// The run id the program was generated with.
    pub run_id: Option<String>,
    /// The touches the program makes.
    pub touches: Option<usize>,
    /// Whether the program has a locating stage.
    pub locate: bool,
    /// The captured touches, by sequence number.
    pub captured: Vec<CapturedTouch>,
}

/// The error of line `line` of `file`.
fn bad(file: &Path, line: usize, message: String) -> Error {
    Error::Table {
        file: file.to_path_buf(),
        line: line as u64,
        column: None,
        message,
    }
}

/// The fields `NAME value` of an aggregate `{X 1.0,Y 2.0,…}`.
fn fields(aggregate: &str) -> Option<BTreeMap<String, String>> {
    let inner = aggregate.trim().strip_prefix('{')?.strip_suffix('}')?;
    let mut out = BTreeMap::new();
    for item in inner.split(',') {
        let item = item.trim();
        if item.is_empty() {
            continue;
        }
        let (name, value) = item.split_once(char::is_whitespace)?;
        out.insert(name.trim().to_ascii_uppercase(), value.trim().to_string());
    }
    Some(out)
}

/// The numbers `names` of an aggregate.
fn numbers(file: &Path, line: usize, aggregate: &str, names: [&str; 6]) -> Result<[f64; 6]> {
    let f = fields(aggregate).ok_or_else(|| {
        bad(
            file,
            line,
            format!("cannot read the aggregate `{aggregate}`"),
        )
    })?;
    let mut out = [0.0; 6];
    for (i, name) in names.iter().enumerate() {
        let text = f
            .get(*name)
            .ok_or_else(|| bad(file, line, format!("`{name}` is missing in `{aggregate}`")))?;
        out[i] = text
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(file, line, format!("`{name}` is not a number: `{text}`")))?;
    }
    Ok(out)
}

/// `NAME[i]=aggregate` → `(i, aggregate)` when the line assigns array `name`.
fn assignment<'a>(text: &'a str, name: &str) -> Option<(&'a str, &'a str)> {
    let rest = text.strip_prefix(name)?.strip_prefix('[')?;
    let (index, rest) = rest.split_once(']')?;
    let value = rest.trim_start().strip_prefix('=')?;
    Some((index.trim(), value.trim()))
}

/// Parses data-list text; `file` names it in messages.
///
/// # Errors
/// [`Error::Table`] naming the line of a malformed entry, a pose without its joints
/// (or the reverse), or a data list that is not a tcpcal program's.
pub fn parse_krl_dat(text: &str, file: &Path) -> Result<KrlDataList> {
    let mut run_id = None;
    let mut touches = None;
    let mut locate = false;
    let mut poses: BTreeMap<usize, (usize, [f64; 6])> = BTreeMap::new();
    let mut axes: BTreeMap<usize, (usize, [f64; 6])> = BTreeMap::new();
    let mut tcpcal = false;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let t = raw.trim().trim_start_matches('\u{feff}');
        if let Some(info) = t.strip_prefix(";tcpcal:") {
            tcpcal = true;
            for item in info.split_whitespace() {
                match item.split_once('=') {
                    Some(("run", v)) => run_id = Some(v.to_string()),
                    Some(("touches", v)) => {
                        touches = Some(v.parse().map_err(|_| {
                            bad(file, line, format!("`touches={v}` is not a count"))
                        })?);
                    }
                    Some(("locate", v)) => locate = v == "1",
                    _ => {}
                }
            }
            continue;
        }
        let t = t.strip_prefix("DECL ").map_or(t, |r| {
            r.trim_start()
                .split_once(char::is_whitespace)
                .map_or(r, |(_, rest)| rest.trim_start())
        });
        for (name, map, names) in [
            ("CAPT_POS", &mut poses, ["X", "Y", "Z", "A", "B", "C"]),
            ("CAPT_AXIS", &mut axes, ["A1", "A2", "A3", "A4", "A5", "A6"]),
        ] {
            if let Some((index, value)) = assignment(t, name) {
                let k: usize = index.parse().ok().filter(|k| *k >= 1).ok_or_else(|| {
                    bad(
                        file,
                        line,
                        format!("`{name}[{index}]`: not an index from 1"),
                    )
                })?;
                let v = numbers(file, line, value, names)?;
                if map.insert(k, (line, v)).is_some() {
                    return Err(bad(file, line, format!("`{name}[{k}]` is given twice")));
                }
            }
        }
    }
    if !tcpcal {
        return Err(bad(
            file,
            1,
            "not the data list of a tcpcal program (no `;tcpcal:` line)".into(),
        ));
    }
    let mut captured = Vec::with_capacity(poses.len());
    for (&seq, &(line, pose)) in &poses {
        let Some(&(_, joints)) = axes.get(&seq) else {
            return Err(bad(
                file,
                line,
                format!("CAPT_POS[{seq}] has no CAPT_AXIS[{seq}]"),
            ));
        };
        captured.push(CapturedTouch { seq, pose, joints });
    }
    if let Some((&seq, &(line, _))) = axes.iter().find(|(k, _)| !poses.contains_key(k)) {
        return Err(bad(
            file,
            line,
            format!("CAPT_AXIS[{seq}] has no CAPT_POS[{seq}]"),
        ));
    }
    Ok(KrlDataList {
        run_id,
        touches,
        locate,
        captured,
    })
}

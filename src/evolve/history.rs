//! `history.jsonl`: the best controller of every generation of a run, one JSON line each
//! (`{"generation": 3, "fitness": 7.93, "size": 12, "tree": "ifGreater(...)"}`), for viewers.
//! It is written beside the checkpoint and never read by the GA, so a run and its resumption
//! do not depend on it; on resume it is cut back to the checkpoint's generation, so a run
//! killed between the two files neither repeats nor skips a generation.

use crate::expr::{self, Expr};
use crate::files::write_atomic;
use crate::gp::ga::Individual;
use crate::grammar::Grammar;
use crate::syntax::Diagnostic;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One generation's best.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HistoryEntry {
    pub generation: u64,
    /// The score (NaN and infinities as the strings `"NaN"`, `"inf"`, `"-inf"`).
    #[serde(with = "json_f64")]
    pub fitness: f64,
    /// Expression nodes.
    pub size: usize,
    /// The expression in one line, frozen template parts in braces: a tree file's body.
    pub tree: String,
}

/// The generations' bests so far, kept in memory and rewritten whole (atomically) each
/// generation, as `stats.csv` is.
#[derive(Clone, Debug, Default)]
pub struct History {
    entries: Vec<HistoryEntry>,
}

impl History {
    /// The history in `path` up to and including generation `through` (none: empty). A
    /// missing file, or lines that do not parse (a run older than this file, a torn write),
    /// give what could be read: the history is informative, never needed to continue.
    pub fn load_through(path: &Path, through: Option<u64>) -> History {
        let Some(last) = through else {
            return History::default();
        };
        let text = std::fs::read_to_string(path).unwrap_or_default();
        let entries = text
            .lines()
            .map_while(|l| serde_json::from_str::<HistoryEntry>(l).ok())
            .filter(|e| e.generation <= last)
            .collect();
        History { entries }
    }

    /// Parses history text read from `path`; the first bad line's error, placed in it.
    pub fn parse(text: &str, path: &Path) -> Result<Vec<HistoryEntry>, Box<Diagnostic>> {
        let mut out = Vec::new();
        let mut start = 0;
        for line in text.split_inclusive('\n') {
            let l = line.trim_end_matches(['\n', '\r']);
            if !l.trim().is_empty() {
                let e = serde_json::from_str(l)
                    .map_err(|e| Box::new(Diagnostic::of_json(text, path, start, l, &e)))?;
                out.push(e);
            }
            start += line.len();
        }
        Ok(out)
    }

    pub fn entries(&self) -> &[HistoryEntry] {
        &self.entries
    }

    /// Records `best` as generation `generation`'s best, replacing a record of the same or a
    /// later generation.
    pub fn record(&mut self, g: &Grammar, generation: u64, best: &Individual) {
        self.entries.retain(|e| e.generation < generation);
        let e = Expr::from_tree(g, &best.tree);
        self.entries.push(HistoryEntry {
            generation,
            fitness: best.fitness,
            size: e.size(),
            tree: expr::flat(&e, true),
        });
    }

    /// Writes the history to `path` atomically.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let mut s = String::new();
        for e in &self.entries {
            s.push_str(&serde_json::to_string(e).expect("history entries are JSON data"));
            s.push('\n');
        }
        write_atomic(path, s.as_bytes())
    }
}

/// f64 as a JSON number, or a string for the values JSON has no number for (also the
/// viewer's history records).
pub mod json_f64 {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_finite() {
            s.serialize_f64(*x)
        } else {
            s.serialize_str(&crate::syntax::fmt_num(*x))
        }
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum NumOrWord {
        Num(f64),
        Word(String),
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        match NumOrWord::deserialize(d)? {
            NumOrWord::Num(x) => Ok(x),
            NumOrWord::Word(w) => match w.as_str() {
                "NaN" => Ok(f64::NAN),
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                _ => Err(serde::de::Error::custom(format!("not a number: `{w}`"))),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_round_trip_and_cut_back() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("history.jsonl");
        let lines = [
            r#"{"generation":0,"fitness":1.5,"size":1,"tree":"wheels"}"#,
            r#"{"generation":1,"fitness":"-inf","size":1,"tree":"ones"}"#,
            r#"{"generation":2,"fitness":"NaN","size":1,"tree":"zeros"}"#,
        ];
        std::fs::write(&p, lines.join("\n") + "\n{\"generation\":3,").unwrap();
        let h = History::load_through(&p, Some(1));
        assert_eq!(h.entries().len(), 2);
        assert_eq!(h.entries()[1].fitness, f64::NEG_INFINITY);
        assert!(History::load_through(&p, None).entries().is_empty());
        assert_eq!(History::load_through(&p, Some(9)).entries().len(), 3);
        h.write(&p).unwrap();
        let back = History::parse(&std::fs::read_to_string(&p).unwrap(), &p).unwrap();
        assert_eq!(back, h.entries());
        let torn = "{\"generation\": 0, \"fitness\": 1, \"size\": 1, \"tree\": \"zeros\"}\n{\"gen";
        let e = History::parse(torn, Path::new("h.jsonl")).unwrap_err();
        assert_eq!((e.line, e.col), (2, 5), "{e}");
        assert_eq!(e.message, "EOF while parsing a string");
    }
}

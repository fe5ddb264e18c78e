//! Positioned error reports, one format for every file gpc reads (grammars, trees, maps,
//! experiments, inputs): the message, `--> path:line:col`, the line and a caret, as pest and
//! rustc print them. Reports are capped and long lines cut, so hostile input cannot make error
//! reporting slow or huge.

use super::Rule;
use std::fmt;
use std::path::Path;

/// At most this many errors of one file are printed; the rest are counted.
pub const MAX_REPORTED: usize = 50;
/// Source lines longer than this (in characters) are shown as a window around the column.
pub const MAX_SHOWN_LINE: usize = 160;

/// A byte range of a source file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

impl Span {
    pub fn of(s: &pest::Span<'_>) -> Span {
        Span {
            start: s.start(),
            end: s.end(),
        }
    }

    /// The empty span at byte `at`.
    pub fn at(at: usize) -> Span {
        Span { start: at, end: at }
    }
}

/// Line starts of a source text, so that many positions are found in logarithmic time.
pub struct LineIndex<'s> {
    source: &'s str,
    starts: Vec<usize>,
}

impl<'s> LineIndex<'s> {
    pub fn new(source: &'s str) -> LineIndex<'s> {
        let mut starts = vec![0];
        starts.extend(source.match_indices('\n').map(|(i, _)| i + 1));
        LineIndex { source, starts }
    }

    /// 1-based line and column (in characters) of byte offset `at` (clamped to the text and
    /// moved back to a character boundary).
    pub fn line_col(&self, at: usize) -> (usize, usize) {
        let at = floor_char_boundary(self.source, at.min(self.source.len()));
        let line = self.starts.partition_point(|&s| s <= at);
        let start = self.starts[line - 1];
        (line, self.source[start..at].chars().count() + 1)
    }

    /// Byte offset of 1-based `line` and `col` (in characters), clamped to the text; the
    /// inverse of [`LineIndex::line_col`], for parsers that report lines and columns.
    pub fn offset(&self, line: usize, col: usize) -> usize {
        let line = line.clamp(1, self.starts.len());
        let start = self.starts[line - 1];
        let text = &self.source[start..];
        let within = text
            .char_indices()
            .nth(col.saturating_sub(1))
            .map_or(text.len(), |(i, _)| i);
        start + within
    }

    /// The text of 1-based line `line`, without its newline.
    pub fn line_text(&self, line: usize) -> &'s str {
        let start = self.starts[line - 1];
        let end = self.starts.get(line).map_or(self.source.len(), |&e| e - 1);
        self.source[start..end].trim_end_matches('\r')
    }
}

fn floor_char_boundary(s: &str, mut at: usize) -> usize {
    while at > 0 && !s.is_char_boundary(at) {
        at -= 1;
    }
    at
}

/// 1-based line and column (in characters) of byte offset `at` in `src`.
pub fn line_col(src: &str, at: usize) -> (usize, usize) {
    LineIndex::new(src).line_col(at)
}

/// One located error: what is wrong, and where.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    pub path: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub col: usize,
    pub message: String,
    /// The gutter, the (possibly cut) source line and the caret line.
    snippet: String,
}

impl Diagnostic {
    /// An error at `span` of `source` (read from `path`).
    pub fn new(source: &str, path: &Path, span: Span, message: impl Into<String>) -> Diagnostic {
        Self::with_index(&LineIndex::new(source), path, span, message.into())
    }

    fn with_index(index: &LineIndex<'_>, path: &Path, span: Span, message: String) -> Diagnostic {
        let message = shorten(message);
        let (line, col) = index.line_col(span.start);
        let (end_line, end_col) = index.line_col(span.end.max(span.start));
        let width = if end_line == line {
            end_col.saturating_sub(col).max(1)
        } else {
            1
        };
        let text = index.line_text(line);
        Diagnostic {
            path: path.display().to_string(),
            line,
            col,
            snippet: snippet(text, line, col, width),
            message,
        }
    }

    /// A JSON error of serde_json in `text`, which is `full[start..]` (a line of a JSON-lines
    /// file, or the whole file with `start` 0), placed in `full`; the message drops serde's
    /// own "at line L column C", which counts within `text` and the place already says.
    pub fn of_json(
        full: &str,
        path: &Path,
        start: usize,
        text: &str,
        e: &serde_json::Error,
    ) -> Diagnostic {
        let at = start + LineIndex::new(text).offset(e.line(), e.column());
        let message = e.to_string();
        let own = format!(" at line {} column {}", e.line(), e.column());
        let message = message.strip_suffix(&own).unwrap_or(&message).to_string();
        Diagnostic::new(full, path, Span::at(at.min(full.len())), message)
    }

    /// An error in a file whose text could not be shown (e.g. not valid UTF-8): the line
    /// given as lossy text.
    pub fn with_line_text(
        path: &Path,
        line: usize,
        col: usize,
        text: &str,
        message: impl Into<String>,
    ) -> Diagnostic {
        Diagnostic {
            path: path.display().to_string(),
            line,
            col,
            snippet: snippet(text, line, col, 1),
            message: message.into(),
        }
    }
}

/// Quoted text in a message longer than this (in characters) is cut: an error about a 50 MB
/// name need not repeat it.
pub const MAX_QUOTED: usize = 60;

/// The message with every `` `quoted` `` fragment longer than [`MAX_QUOTED`] cut.
fn shorten(message: String) -> String {
    if message.len() <= 4 * MAX_QUOTED {
        return message;
    }
    let mut out = String::with_capacity(4 * MAX_QUOTED);
    for (i, part) in message.split('`').enumerate() {
        if i > 0 {
            out.push('`');
        }
        let n = part.chars().count();
        if i % 2 == 1 && n > MAX_QUOTED {
            out.extend(part.chars().take(MAX_QUOTED / 2));
            out.push_str(&format!("… ({n} characters)"));
        } else if n > 4 * MAX_QUOTED {
            out.extend(part.chars().take(2 * MAX_QUOTED));
            out.push('…');
        } else {
            out.push_str(part);
        }
    }
    out
}

/// `  |\nN | text\n  |     ^---^`, the line cut to a window around the column when long.
fn snippet(text: &str, line: usize, col: usize, width: usize) -> String {
    let chars: Vec<char> = text.chars().collect();
    let (first, prefix) = if chars.len() > MAX_SHOWN_LINE && col > MAX_SHOWN_LINE / 2 {
        (col - 1 - MAX_SHOWN_LINE / 2, "…")
    } else {
        (0, "")
    };
    let last = (first + MAX_SHOWN_LINE).min(chars.len());
    let suffix = if last < chars.len() { "…" } else { "" };
    let shown: String = chars[first..last].iter().collect();
    let pad_chars: String = chars[first..(col - 1).min(last)]
        .iter()
        .map(|c| if *c == '\t' { '\t' } else { ' ' })
        .collect();
    let pad = format!("{}{pad_chars}", " ".repeat(prefix.chars().count()));
    let width = width.min(last.saturating_sub(col - 1)).max(1);
    let marks = if width == 1 {
        "^".to_string()
    } else {
        format!("^{}^", "-".repeat(width - 2))
    };
    let num = line.to_string();
    let gutter = " ".repeat(num.len());
    format!("{gutter} |\n{num} | {prefix}{shown}{suffix}\n{gutter} | {pad}{marks}")
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}\n --> {}:{}:{}\n{}",
            self.message, self.path, self.line, self.col, self.snippet
        )
    }
}

impl std::error::Error for Diagnostic {}

/// All errors found in one file, the first [`MAX_REPORTED`] of them located.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostics {
    pub errors: Vec<Diagnostic>,
    /// Errors found beyond the reported ones.
    pub more: usize,
}

impl Diagnostics {
    /// A collector for errors in `source`, read from `path`.
    pub fn collector<'s>(source: &'s str, path: &'s Path) -> Collector<'s> {
        Collector {
            index: LineIndex::new(source),
            path,
            errors: Vec::new(),
            more: 0,
        }
    }

    /// `(line, col)` of each reported error, 1-based, in order; for tests and tools.
    pub fn positions(&self) -> Vec<(usize, usize)> {
        self.errors.iter().map(|e| (e.line, e.col)).collect()
    }

    /// The total number of errors found.
    pub fn count(&self) -> usize {
        self.errors.len() + self.more
    }
}

impl From<Diagnostic> for Diagnostics {
    fn from(d: Diagnostic) -> Diagnostics {
        Diagnostics {
            errors: vec![d],
            more: 0,
        }
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // The first error's "error:" comes from whoever prints this.
        for (i, e) in self.errors.iter().enumerate() {
            if i > 0 {
                write!(f, "\nerror: ")?;
            }
            writeln!(f, "{e}")?;
        }
        if self.more > 0 {
            writeln!(
                f,
                "… and {} more error{}",
                self.more,
                if self.more == 1 { "" } else { "s" }
            )?;
        }
        let n = self.count();
        write!(f, "{n} error{}", if n == 1 { "" } else { "s" })
    }
}

impl std::error::Error for Diagnostics {}

/// Accumulates errors while a file's source is at hand.
pub struct Collector<'s> {
    index: LineIndex<'s>,
    path: &'s Path,
    errors: Vec<Diagnostic>,
    more: usize,
}

impl<'s> Collector<'s> {
    pub fn error(&mut self, span: Span, message: impl Into<String>) {
        if self.errors.len() >= MAX_REPORTED {
            self.more += 1;
            return;
        }
        let d = Diagnostic::with_index(&self.index, self.path, span, message.into());
        self.errors.push(d);
    }

    /// A pest syntax error, its rules named as a user reads them.
    pub fn syntax(&mut self, e: pest::error::Error<Rule>) {
        let e = e.renamed_rules(rule_name);
        let span = match e.location {
            pest::error::InputLocation::Pos(p) => Span::at(p),
            pest::error::InputLocation::Span((a, b)) => Span { start: a, end: b },
        };
        self.error(span, e.variant.message().into_owned());
    }

    /// 1-based line of byte offset `at`.
    pub fn line_of(&self, at: usize) -> usize {
        self.index.line_col(at).0
    }

    /// Takes back the errors reported after the first `at` (a count from [`Collector::len`]),
    /// to report them elsewhere; `None`, taking nothing, when some of them went uncounted
    /// past the reported ones.
    pub fn take_since(&mut self, at: usize) -> Option<Diagnostics> {
        (self.more == 0 && at <= self.errors.len()).then(|| Diagnostics {
            errors: self.errors.split_off(at),
            more: 0,
        })
    }

    /// Errors found so far.
    pub fn len(&self) -> usize {
        self.errors.len() + self.more
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn finish(self) -> Result<(), Diagnostics> {
        if self.is_empty() {
            Ok(())
        } else {
            Err(self.into_diagnostics())
        }
    }

    /// The errors collected (call only when there are some).
    pub fn into_diagnostics(self) -> Diagnostics {
        Diagnostics {
            errors: self.errors,
            more: self.more,
        }
    }
}

/// Names of grammar rules as a user reads them in "expected ..." messages.
fn rule_name(r: &Rule) -> String {
    match r {
        Rule::ident | Rule::symbol | Rule::name => "a name".into(),
        Rule::int => "an integer".into(),
        Rule::number => "a number".into(),
        Rule::string => "a quoted string".into(),
        Rule::vector => "a vector `[...]`".into(),
        Rule::EOI => "end of file".into(),
        Rule::comma => "`,`".into(),
        Rule::close => "`)`".into(),
        Rule::bar => "`|`".into(),
        Rule::semi => "`;`".into(),
        Rule::frozen | Rule::frozen_op => "`{`".into(),
        Rule::include => "include(\"file.tree\")".into(),
        Rule::hole => "a hole `?R`".into(),
        Rule::expr => "an expression".into(),
        Rule::rule => "a rule `A ::= ...;`".into(),
        Rule::alternative => "an alternative".into(),
        Rule::input_decl => "an input declaration `in<k> name : len;`".into(),
        Rule::sensor_len => "`: length`".into(),
        Rule::const_value => "`= [values]`".into(),
        Rule::header_line => "a header line `key = value`".into(),
        Rule::grammar_decl => "`grammar NAME;`".into(),
        Rule::start_decl => "`start SYMBOL;`".into(),
        Rule::select_decl => "`select 1, 2;`".into(),
        Rule::crossover_decl => "`crossover R;`".into(),
        Rule::inputs_block => "`inputs { ... }`".into(),
        Rule::subset_block => "`subset N { ... }`".into(),
        Rule::template_decl => "`template NAME = expr;`".into(),
        other => format!("{other:?}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_and_carets() {
        assert_eq!(line_col("ab\ncd", 4), (2, 2));
        assert_eq!(line_col("ab\ncd", 0), (1, 1));
        assert_eq!(line_col("ab\ncd", 99), (2, 3));
        let d = Diagnostic::new(
            "x = 1\ny = [1, \"a\"]\n",
            Path::new("f.toml"),
            Span::at(14),
            "bad",
        );
        let s = d.to_string();
        assert_eq!(
            s,
            "bad\n --> f.toml:2:9\n  |\n2 | y = [1, \"a\"]\n  |         ^"
        );
        let d = Diagnostic::new("abc defg\n", Path::new("f"), Span { start: 4, end: 8 }, "m");
        assert!(d.to_string().ends_with("  |     ^--^"), "{d}");
    }

    #[test]
    fn long_lines_are_cut_around_the_column() {
        let line = "a".repeat(10_000) + "X" + &"b".repeat(10_000);
        let d = Diagnostic::new(&line, Path::new("f"), Span::at(10_000), "here");
        let s = d.to_string();
        assert!(s.len() < 2 * MAX_SHOWN_LINE * 4, "{}", s.len());
        assert!(s.contains(" --> f:1:10001"), "{s}");
        let lines: Vec<&str> = s.lines().collect();
        let text = lines[3];
        let caret = lines[4];
        let at = caret.chars().position(|c| c == '^').unwrap();
        assert_eq!(text.chars().nth(at), Some('X'), "{s}");
    }

    #[test]
    fn long_quotes_are_cut() {
        let m = format!("undefined non-terminal `{}` here", "x".repeat(10_000));
        let d = Diagnostic::new("x", Path::new("f"), Span::at(0), m);
        assert!(d.message.len() < 200, "{}", d.message);
        assert!(d.message.contains("(10000 characters)") && d.message.ends_with("` here"));
    }

    #[test]
    fn reports_are_capped() {
        let src = "x\n".repeat(1000);
        let mut c = Diagnostics::collector(&src, Path::new("f"));
        for i in 0..1000 {
            c.error(Span::at(2 * i), "dup");
        }
        let d = c.finish().unwrap_err();
        assert_eq!(d.errors.len(), MAX_REPORTED);
        assert_eq!(d.count(), 1000);
        let s = d.to_string();
        assert!(s.contains("… and 950 more errors"), "{s}");
        assert!(s.ends_with("1000 errors"), "{s}");
    }
}

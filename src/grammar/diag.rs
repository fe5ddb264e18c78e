//! Error reports in pest's format (`--> path:line:col`, the line, a caret) for syntax and
//! semantic errors alike, collected so that one run of `gpc check` shows all of them.

use super::PestRule as Rule;
use pest::error::{Error, ErrorVariant};
use std::fmt;
use std::path::Path;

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
}

/// All errors found in one file, each printed like a pest syntax error.
#[derive(Debug, Clone)]
pub struct Diagnostics {
    pub errors: Vec<Error<Rule>>,
}

impl Diagnostics {
    /// A collector for errors in `source`, read from `path`.
    pub fn collector<'s>(source: &'s str, path: &'s Path) -> Collector<'s> {
        Collector {
            source,
            path,
            errors: Vec::new(),
        }
    }

    /// `(line, col)` of each error, 1-based, in order; for tests and tools.
    pub fn positions(&self) -> Vec<(usize, usize)> {
        self.errors
            .iter()
            .map(|e| match e.line_col {
                pest::error::LineColLocation::Pos(p) => p,
                pest::error::LineColLocation::Span(p, _) => p,
            })
            .collect()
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
        let n = self.errors.len();
        write!(f, "{n} error{}", if n == 1 { "" } else { "s" })
    }
}

impl std::error::Error for Diagnostics {}

/// Accumulates errors while a file's source is at hand.
pub struct Collector<'s> {
    source: &'s str,
    path: &'s Path,
    errors: Vec<Error<Rule>>,
}

impl<'s> Collector<'s> {
    pub fn error(&mut self, span: Span, message: impl Into<String>) {
        let end = span.end.min(self.source.len()).max(span.start);
        let e = match pest::Span::new(self.source, span.start, end) {
            Some(s) => Error::new_from_span(
                ErrorVariant::CustomError {
                    message: message.into(),
                },
                s,
            ),
            None => Error::new_from_pos(
                ErrorVariant::CustomError {
                    message: message.into(),
                },
                pest::Position::from_start(self.source),
            ),
        };
        self.errors
            .push(e.with_path(&self.path.display().to_string()));
    }

    /// A pest syntax error, given the path.
    pub fn syntax(&mut self, e: Error<Rule>) {
        self.errors.push(
            e.renamed_rules(rule_name)
                .with_path(&self.path.display().to_string()),
        );
    }

    pub fn len(&self) -> usize {
        self.errors.len()
    }

    pub fn is_empty(&self) -> bool {
        self.errors.is_empty()
    }

    pub fn finish(self) -> Result<(), Diagnostics> {
        if self.errors.is_empty() {
            Ok(())
        } else {
            Err(Diagnostics {
                errors: self.errors,
            })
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

//! Expressions as written in templates and `.tree` files (`min(centralThird(scan_mid))`),
//! before they are matched to a grammar; and the nesting limit that keeps every recursive pass
//! over them within the stack.

use super::diag::{Diagnostic, Span};
use super::number::parse_number;
use super::Rule;
use pest::iterators::Pair;
use std::path::Path;

/// An expression as written, before it is matched to the grammar.
#[derive(Clone, Debug, PartialEq)]
pub struct SynExpr {
    pub kind: SynKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum SynKind {
    Call {
        name: String,
        name_span: Span,
        args: Vec<SynExpr>,
        /// Written `{name}(...)`: a frozen node, as `gpc show` marks one.
        frozen: bool,
    },
    Name(String),
    Const(Vec<f64>),
    Hole(String),
    /// `include("file")`, or `include("file", k)` for the k-th evolved part of the tree in
    /// it (the number as written, and where).
    Include {
        file: String,
        part: Option<(String, Span)>,
    },
    /// `{...}`: a frozen part, as `gpc show` marks it.
    Frozen(Box<SynExpr>),
}

pub fn parse_vector(p: &Pair<'_, Rule>) -> Result<Vec<f64>, String> {
    p.clone()
        .into_inner()
        .map(|n| parse_number(n.as_str()))
        .collect()
}

impl SynExpr {
    pub fn from_pair(p: Pair<'_, Rule>) -> SynExpr {
        let span = Span::of(&p.as_span());
        let inner = match p.as_rule() {
            Rule::expr => p.into_inner().next().expect("expr has one child"),
            _ => p,
        };
        let kind = match inner.as_rule() {
            Rule::call => {
                let mut it = inner.into_inner();
                let head = it.next().expect("call name");
                // `{op}(args)` marks a frozen node; which nodes are frozen comes from the
                // template, so the mark is read past.
                let frozen = head.as_rule() == Rule::frozen_op;
                let name_pair = match head.as_rule() {
                    Rule::frozen_op => head.into_inner().next().expect("ident"),
                    _ => head,
                };
                SynKind::Call {
                    frozen,
                    name: name_pair.as_str().to_string(),
                    name_span: Span::of(&name_pair.as_span()),
                    args: it
                        .filter(|p| p.as_rule() == Rule::expr)
                        .map(SynExpr::from_pair)
                        .collect(),
                }
            }
            Rule::name => SynKind::Name(inner.as_str().to_string()),
            Rule::number => match parse_number(inner.as_str()) {
                Ok(x) => SynKind::Const(vec![x]),
                Err(_) => SynKind::Const(vec![f64::NAN]),
            },
            Rule::vector => SynKind::Const(parse_vector(&inner).unwrap_or_default()),
            Rule::hole => SynKind::Hole(inner.into_inner().next().expect("ident").as_str().into()),
            Rule::include => {
                let mut it = inner.into_inner();
                let s = it.next().expect("string");
                SynKind::Include {
                    file: s.into_inner().next().map_or("", |b| b.as_str()).to_string(),
                    part: it
                        .next()
                        .map(|n| (n.as_str().to_string(), Span::of(&n.as_span()))),
                }
            }
            Rule::frozen => SynKind::Frozen(Box::new(SynExpr::from_pair(
                inner.into_inner().next().expect("frozen expr"),
            ))),
            r => unreachable!("unexpected expression rule {r:?}"),
        };
        SynExpr { kind, span }
    }
}

/// The deepest bracket nesting (`(`, `[`, `{`) a grammar or tree file may have. Parsing,
/// resolving, printing and lowering recurse once per level, so this bound keeps them all
/// far inside the stack whatever the input; evolved trees are far shallower (see
/// `max_depth`).
pub const MAX_NESTING: usize = 256;

/// Checks the bracket nesting of `source` (outside comments and strings) before it is parsed.
pub fn check_nesting(source: &str, path: &Path) -> Result<(), Diagnostic> {
    let mut depth = 0usize;
    let mut in_comment = false;
    let mut in_string = false;
    for (i, c) in source.char_indices() {
        match c {
            '\n' => {
                in_comment = false;
                in_string = false;
            }
            _ if in_comment => {}
            '"' => in_string = !in_string,
            _ if in_string => {}
            '#' => in_comment = true,
            '(' | '[' | '{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Err(Diagnostic::new(
                        source,
                        path,
                        Span::at(i),
                        format!("brackets nest more than {MAX_NESTING} deep here"),
                    ));
                }
            }
            ')' | ']' | '}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    Ok(())
}

impl SynExpr {
    /// The evolved parts of a tree as `gpc show` prints it, in reading order: the maximal
    /// subexpressions not marked frozen (`{op}(...)` and `{...}` are the template's). A tree
    /// written without a template is one part, the whole tree.
    pub fn evolved_parts(&self) -> Vec<&SynExpr> {
        let mut out = Vec::new();
        let mut todo = vec![self];
        while let Some(e) = todo.pop() {
            match &e.kind {
                SynKind::Frozen(_) => {}
                SynKind::Call {
                    frozen: true, args, ..
                } => todo.extend(args.iter().rev()),
                _ => out.push(e),
            }
        }
        out
    }
}

/// The expression of a parsed `tree_file`.
pub fn tree_file_expr(file: Pair<'_, Rule>) -> Pair<'_, Rule> {
    file.into_inner()
        .find(|x| x.as_rule() == Rule::expr)
        .expect("a tree file has an expression")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_tree(text: &str) -> SynExpr {
        use pest::Parser;
        let mut p = crate::syntax::CfgParser::parse(Rule::tree_file, text).unwrap();
        SynExpr::from_pair(tree_file_expr(p.next().unwrap()))
    }

    #[test]
    fn evolved_parts_are_the_unmarked_subtrees_in_reading_order() {
        let e = parse_tree(
            "---\n{plusMinus}(min(scan), {productNumber}({freeHeading}({scan}, ones, \
             mergeFirst(danger, ones), {goal}), {rotate(goal, zeros)}))\n",
        );
        let parts: Vec<String> = e
            .evolved_parts()
            .iter()
            .map(|p| format!("{:?}", p.kind).chars().take(40).collect())
            .collect();
        assert_eq!(parts.len(), 3, "{parts:?}");
        assert!(parts[0].contains("\"min\""), "{parts:?}");
        assert!(parts[1].contains("\"ones\""), "{parts:?}");
        assert!(parts[2].contains("\"mergeFirst\""), "{parts:?}");
        // Without marks the whole tree is the one part.
        assert_eq!(parse_tree("---\nmin(scan)\n").evolved_parts().len(), 1);
    }

    #[test]
    fn nesting_limit_is_located_and_ignores_comments_and_strings() {
        let ok = format!("# {}\nx = \"{}\"\n", "(".repeat(1000), "[".repeat(1000));
        assert!(check_nesting(&ok, Path::new("f")).is_ok());
        let deep = format!("---\n{}1{}", "min(".repeat(300), ")".repeat(300));
        let err = check_nesting(&deep, Path::new("t.tree")).unwrap_err();
        assert_eq!((err.line, err.col), (2, 4 * MAX_NESTING + 4));
        assert!(err.message.contains("nest more than 256 deep"), "{err}");
    }
}

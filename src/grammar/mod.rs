//! The `.cfg` grammar language: the grammar model, its loader and validation, resolving
//! expressions against it, selections of production subsets and the minDS/maxDS fixpoint of
//! thesis §2.3.

mod check;
pub mod load;
pub mod resolve;

pub use check::summary;
pub use load::parse_grammar;
pub use resolve::Resolver;

use crate::ir::Operation;
use crate::syntax::{Diagnostics, SourceError, Span};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Index of a non-terminal in [`Grammar::nonterminals`].
pub type NtId = usize;
/// Index of an alternative in [`Grammar::alts`].
pub type AltId = usize;

/// A declared input terminal `in<k>`.
#[derive(Clone, Debug, PartialEq)]
pub struct InputDecl {
    /// The `k` of `in<k>` (1..=14, Table 3), which fixes where the simulator puts it.
    pub k: usize,
    /// The readable name used when printing trees.
    pub name: String,
    pub kind: InputKind,
}

#[derive(Clone, Debug, PartialEq)]
pub enum InputKind {
    /// Read from the robot each control step; this many values.
    Sensor(usize),
    /// A constant vector given in the file.
    Constant(Vec<f64>),
}

impl InputDecl {
    pub fn len(&self) -> usize {
        match &self.kind {
            InputKind::Sensor(n) => *n,
            InputKind::Constant(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// `in<k>`.
    pub fn id(&self) -> String {
        format!("in{}", self.k)
    }
}

/// The right side of one alternative.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Rhs {
    /// `op A B ...`: a Table 4 operation over non-terminals.
    Op { op: Operation, args: Vec<NtId> },
    /// An input terminal (index into [`Grammar::inputs`]).
    Input(usize),
    /// A single non-terminal (`S → R`).
    Chain(NtId),
    /// `const(lo, hi)`: an evolved constant (Koza's ephemeral random constant). Each tree node
    /// it makes is a one-element literal drawn uniformly from `[lo, hi)` when the node is
    /// created, and kept as it is by crossover and by mutation elsewhere in the tree.
    Random(ConstRange),
}

/// The bounds of an evolved constant, as `f64` bit patterns (so alternatives hash).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ConstRange {
    lo: u64,
    hi: u64,
}

impl ConstRange {
    /// `None` unless both bounds are finite and `lo < hi`.
    pub fn new(lo: f64, hi: f64) -> Option<ConstRange> {
        (lo.is_finite() && hi.is_finite() && lo < hi).then(|| ConstRange {
            lo: lo.to_bits(),
            hi: hi.to_bits(),
        })
    }
    pub fn lo(&self) -> f64 {
        f64::from_bits(self.lo)
    }
    pub fn hi(&self) -> f64 {
        f64::from_bits(self.hi)
    }
    /// Whether a literal of these values could have been drawn from the range.
    pub fn admits(&self, values: &[f64]) -> bool {
        matches!(values, [x] if (self.lo()..=self.hi()).contains(x))
    }
    /// `lo + u · (hi − lo)` for `u` in `[0, 1)`.
    pub fn at(&self, u: f64) -> f64 {
        self.lo() + u * (self.hi() - self.lo())
    }
}

impl Rhs {
    /// The non-terminals below this alternative, in order.
    pub fn children(&self) -> &[NtId] {
        match self {
            Rhs::Op { args, .. } => args,
            Rhs::Chain(nt) => std::slice::from_ref(nt),
            Rhs::Input(_) | Rhs::Random(_) => &[],
        }
    }

    /// Whether two right sides print alike: the same operation (whatever its argument types)
    /// or the same input. Chains print nothing; constants are matched by value, not here.
    pub fn prints_like(&self, other: &Rhs) -> bool {
        match (self, other) {
            (Rhs::Op { op: x, .. }, Rhs::Op { op: y, .. }) => x == y,
            (Rhs::Input(x), Rhs::Input(y)) => x == y,
            _ => false,
        }
    }
}

/// One alternative of a rule: what a tree node is.
#[derive(Clone, Debug, PartialEq)]
pub struct Alt {
    pub lhs: NtId,
    pub rhs: Rhs,
    /// The rule (row of Table 2) this alternative belongs to.
    pub rule: usize,
    pub span: Span,
}

/// One production row as written in the file: `R ::= in1..in6` is one rule of six alternatives.
#[derive(Clone, Debug, PartialEq)]
pub struct Rule {
    pub lhs: NtId,
    pub subset: u32,
    pub alts: Vec<AltId>,
    pub span: Span,
}

/// A frozen template: a fixed top of the tree with holes that evolution fills.
#[derive(Clone, Debug, PartialEq)]
pub struct Template {
    pub name: String,
    /// The template in pre-order.
    pub nodes: Vec<TemplateNode>,
    pub span: Span,
    /// The `.tree` files the template included, as resolved.
    pub includes: Vec<PathBuf>,
    /// Why the template cannot be used, when a file it includes does not exist (then
    /// `nodes` and `includes` are empty): the located errors, reported where the template is
    /// used (a run or a tree naming it) rather than when the grammar loads, so a grammar
    /// copied away from its included trees still serves every run that needs no template.
    pub unavailable: Option<Diagnostics>,
}

/// The tallest tree gpc makes, in derivation steps (nodes on the longest root-to-leaf path).
/// Each step prints at most one bracket, so a tree within it prints within the reader's
/// [`MAX_NESTING`](crate::syntax::expr::MAX_NESTING) and always reads back: templates (with
/// what they include) and `max_depth` below their holes are checked against it.
pub const MAX_TREE_HEIGHT: u32 = crate::syntax::expr::MAX_NESTING as u32;

/// How deep a template reaches: its frozen part's height and its deepest hole's depth.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TemplateDepths {
    /// Nodes on the longest root-to-leaf path of the frozen part (holes count as a node).
    pub height: u32,
    /// 0-based depth of the deepest hole (the root is at 0), if it has any.
    pub deepest_hole: Option<u32>,
}

impl Template {
    /// Its depths, from its pre-order nodes.
    pub fn depths(&self, g: &Grammar) -> TemplateDepths {
        // Children still to come below each open node, and the depth of the next node.
        let mut open: Vec<usize> = Vec::new();
        let (mut height, mut deepest_hole) = (0, None);
        for n in &self.nodes {
            let depth = open.len() as u32;
            height = height.max(depth + 1);
            let kids = match n {
                TemplateNode::Alt(a) => g.alts[*a].rhs.children().len(),
                TemplateNode::Const(_) => 0,
                TemplateNode::Hole(_) => {
                    deepest_hole = deepest_hole.max(Some(depth));
                    0
                }
            };
            if let Some(left) = open.last_mut() {
                *left -= 1;
            }
            if kids > 0 {
                open.push(kids);
            }
            while open.last() == Some(&0) {
                open.pop();
            }
        }
        TemplateDepths {
            height,
            deepest_hole,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum TemplateNode {
    /// A frozen node: this alternative, its children follow in pre-order.
    Alt(AltId),
    /// A frozen literal constant.
    Const(Vec<f64>),
    /// An evolved subtree of this non-terminal.
    Hole(NtId),
}

/// A parsed and validated grammar file.
#[derive(Clone, Debug)]
pub struct Grammar {
    pub name: String,
    pub path: PathBuf,
    /// FNV-1a of the grammar's canonical form (comments and layout do not count).
    pub hash: u64,
    pub nonterminals: Vec<String>,
    pub start: NtId,
    pub inputs: Vec<InputDecl>,
    pub rules: Vec<Rule>,
    pub alts: Vec<Alt>,
    pub templates: Vec<Template>,
    /// Subsets selected when a run names none (`select 1, 2;`); all subsets if the file has none.
    pub default_subsets: Vec<u32>,
    /// Non-terminal types at which crossover and mutation may cut (`crossover R;`).
    pub crossover_types: Vec<NtId>,
}

/// A finite derivation-step count, or unbounded (recursion).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum MaxDs {
    Finite(u32),
    Unbounded,
}

impl MaxDs {
    pub fn at_least(self, d: u32) -> bool {
        match self {
            MaxDs::Finite(m) => m >= d,
            MaxDs::Unbounded => true,
        }
    }
}

impl std::fmt::Display for MaxDs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MaxDs::Finite(m) => write!(f, "{m}"),
            MaxDs::Unbounded => f.write_str("unbounded"),
        }
    }
}

/// minDS and maxDS per alternative and non-terminal, for one set of enabled alternatives.
/// `None` minDS means no finite derivation (unproductive).
#[derive(Clone, Debug, PartialEq)]
pub struct Depths {
    pub alt_min: Vec<Option<u32>>,
    pub alt_max: Vec<Option<MaxDs>>,
    pub nt_min: Vec<Option<u32>>,
    pub nt_max: Vec<Option<MaxDs>>,
}

impl Grammar {
    /// Reads and validates a grammar file.
    pub fn load(path: &Path) -> Result<Grammar, GrammarError> {
        Self::load_with(path, None)
    }

    /// Reads a grammar whose templates take `include` in place of every `include(...)` path
    /// (the command line's `--include`).
    pub fn load_with(path: &Path, include: Option<&Path>) -> Result<Grammar, GrammarError> {
        let source = crate::syntax::read_text(path)?;
        load::parse_grammar_with(&source, path, include)
    }

    pub fn nt(&self, name: &str) -> Option<NtId> {
        self.nonterminals.iter().position(|n| n == name)
    }

    /// The input declared as `in<k>` or by its readable name.
    pub fn input(&self, name: &str) -> Option<usize> {
        self.inputs
            .iter()
            .position(|i| i.name == name || i.id() == name)
    }

    pub fn template(&self, name: &str) -> Option<&Template> {
        self.templates.iter().find(|t| t.name == name)
    }

    /// Every subset number used in the file, ascending.
    pub fn subsets(&self) -> Vec<u32> {
        let mut s: Vec<u32> = self.rules.iter().map(|r| r.subset).collect();
        s.sort_unstable();
        s.dedup();
        s
    }

    /// The alternative of `lhs` with this right side, if any.
    pub fn find_alt(&self, lhs: NtId, rhs: &Rhs) -> Option<AltId> {
        self.alts.iter().position(|a| a.lhs == lhs && &a.rhs == rhs)
    }

    /// A readable form of an alternative: `R → plusLong R R`.
    pub fn alt_text(&self, alt: AltId) -> String {
        let a = &self.alts[alt];
        let lhs = &self.nonterminals[a.lhs];
        let rhs = match &a.rhs {
            Rhs::Op { op, args } => {
                let mut s = op.name().to_string();
                for nt in args {
                    s.push(' ');
                    s.push_str(&self.nonterminals[*nt]);
                }
                s
            }
            Rhs::Input(i) => self.inputs[*i].id(),
            Rhs::Chain(nt) => self.nonterminals[*nt].clone(),
            Rhs::Random(r) => format!(
                "const({}, {})",
                crate::syntax::fmt_num(r.lo()),
                crate::syntax::fmt_num(r.hi())
            ),
        };
        format!("{lhs} → {rhs}")
    }

    /// The range of the first `nt ::= const(lo, hi)` that admits `value`.
    pub fn constant_range(&self, nt: NtId, value: f64) -> Option<ConstRange> {
        self.alts.iter().find_map(|a| match &a.rhs {
            Rhs::Random(r) if a.lhs == nt && r.admits(&[value]) => Some(*r),
            _ => None,
        })
    }

    /// Whether an evolved (unfrozen) literal with these bit patterns may stand where a `nt` is
    /// expected: some `nt ::= const(lo, hi)` of the grammar could have drawn it.
    pub fn admits_constant(&self, nt: NtId, bits: &[u64]) -> bool {
        matches!(bits, [b] if self.constant_range(nt, f64::from_bits(*b)).is_some())
    }

    /// The minDS/maxDS fixpoint over the alternatives marked in `enabled`.
    ///
    /// minDS of an alternative is the height, in derivation steps, of the smallest derivation
    /// tree below it (an input terminal: 1); maxDS the height of the largest, unbounded where
    /// the enabled alternatives recurse.
    pub fn depths(&self, enabled: &[bool]) -> Depths {
        let n_nt = self.nonterminals.len();
        let mut nt_min: Vec<Option<u32>> = vec![None; n_nt];
        let alt_min_of = |nt_min: &[Option<u32>], a: &Alt| -> Option<u32> {
            a.rhs
                .children()
                .iter()
                .try_fold(0u32, |m, &c| nt_min[c].map(|d| m.max(d)))
                .map(|m| m + 1)
        };
        loop {
            let mut changed = false;
            for (i, a) in self.alts.iter().enumerate() {
                if !enabled[i] {
                    continue;
                }
                if let Some(d) = alt_min_of(&nt_min, a) {
                    if nt_min[a.lhs].is_none_or(|m| d < m) {
                        nt_min[a.lhs] = Some(d);
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        let alt_min: Vec<Option<u32>> = self
            .alts
            .iter()
            .enumerate()
            .map(|(i, a)| {
                if enabled[i] {
                    alt_min_of(&nt_min, a)
                } else {
                    None
                }
            })
            .collect();

        // Longest derivations: only productive alternatives count. Without a cycle no height
        // exceeds the number of non-terminals, so reaching `cap` proves recursion.
        let cap = n_nt as u32 + 1;
        let mut nt_max: Vec<u32> = vec![0; n_nt];
        let alt_max_of = |nt_max: &[u32], a: &Alt| -> u32 {
            (a.rhs
                .children()
                .iter()
                .map(|&c| nt_max[c])
                .max()
                .unwrap_or(0)
                + 1)
            .min(cap)
        };
        loop {
            let mut changed = false;
            for (i, a) in self.alts.iter().enumerate() {
                if alt_min[i].is_none() {
                    continue;
                }
                let d = alt_max_of(&nt_max, a);
                if d > nt_max[a.lhs] {
                    nt_max[a.lhs] = d;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let to_max = |d: u32| {
            if d >= cap {
                MaxDs::Unbounded
            } else {
                MaxDs::Finite(d)
            }
        };
        let alt_max = self
            .alts
            .iter()
            .enumerate()
            .map(|(i, a)| alt_min[i].map(|_| to_max(alt_max_of(&nt_max, a))))
            .collect();
        let nt_max = (0..n_nt)
            .map(|nt| nt_min[nt].map(|_| to_max(nt_max[nt])))
            .collect();
        Depths {
            alt_min,
            alt_max,
            nt_min,
            nt_max,
        }
    }
}

/// Which part of a grammar a run uses: production subsets and, optionally, a subset of inputs.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Selection {
    /// Production subsets (Table 2's 1–3); empty means the grammar's default.
    #[serde(default)]
    pub subsets: Vec<u32>,
    /// Input terminals by `in<k>` or name; `None` means every input of the selected subsets.
    #[serde(default)]
    pub inputs: Option<Vec<String>>,
}

/// A grammar restricted to a [`Selection`]: what initialisation and mutation draw from.
#[derive(Clone, Debug)]
pub struct Language {
    pub grammar: Arc<Grammar>,
    pub enabled: Vec<bool>,
    /// Enabled alternatives of each non-terminal, in file order.
    pub by_nt: Vec<Vec<AltId>>,
    pub depths: Depths,
    /// Whether a non-terminal is a crossover/mutation point type.
    pub cut_types: Vec<bool>,
    pub subsets: Vec<u32>,
}

impl Language {
    pub fn new(grammar: Arc<Grammar>, sel: &Selection) -> Result<Language, GrammarError> {
        let subsets = if sel.subsets.is_empty() {
            grammar.default_subsets.clone()
        } else {
            sel.subsets.clone()
        };
        let known = grammar.subsets();
        if let Some(s) = subsets.iter().find(|s| !known.contains(s)) {
            return Err(GrammarError::Selection(format!(
                "{}: subset {s} is not in the grammar (it has {known:?})",
                grammar.path.display()
            )));
        }
        let inputs: Option<Vec<usize>> = match &sel.inputs {
            None => None,
            Some(names) => Some(
                names
                    .iter()
                    .map(|n| {
                        grammar.input(n).ok_or_else(|| {
                            GrammarError::Selection(format!(
                                "{}: no input `{n}` is declared",
                                grammar.path.display()
                            ))
                        })
                    })
                    .collect::<Result<_, _>>()?,
            ),
        };
        let enabled: Vec<bool> = grammar
            .alts
            .iter()
            .map(|a| {
                subsets.contains(&grammar.rules[a.rule].subset)
                    && match (&a.rhs, &inputs) {
                        (Rhs::Input(i), Some(allowed)) => allowed.contains(i),
                        _ => true,
                    }
            })
            .collect();
        if let Some((from, alt, read)) = grammar.unreadable(&enabled) {
            let subset = |a: AltId| grammar.rules[grammar.alts[a].rule].subset;
            let gone = *read
                .iter()
                .find(|&&b| !enabled[b])
                .expect("a left-out alternative");
            return Err(GrammarError::Selection(format!(
                "{}: with subsets {subsets:?}, `{}` (subset {}) below a `{}` prints like `{}` \
                 (subset {}), which the selection leaves out, so its trees would not read back \
                 as themselves: select subset {} too",
                grammar.path.display(),
                grammar.alt_text(alt),
                subset(alt),
                grammar.nonterminals[from],
                grammar.alt_text(*read.last().expect("a derivation")),
                subset(*read.last().expect("a derivation")),
                subset(gone)
            )));
        }
        let depths = grammar.depths(&enabled);
        if depths.nt_min[grammar.start].is_none() {
            return Err(GrammarError::Selection(format!(
                "{}: with subsets {subsets:?} the start symbol {} derives no finite tree",
                grammar.path.display(),
                grammar.nonterminals[grammar.start]
            )));
        }
        let mut by_nt = vec![Vec::new(); grammar.nonterminals.len()];
        for (i, a) in grammar.alts.iter().enumerate() {
            // Unproductive alternatives could never finish a tree: leave them out.
            if enabled[i] && depths.alt_min[i].is_some() {
                by_nt[a.lhs].push(i);
            }
        }
        let mut cut_types = vec![false; grammar.nonterminals.len()];
        for &nt in &grammar.crossover_types {
            cut_types[nt] = true;
        }
        Ok(Language {
            grammar,
            enabled,
            by_nt,
            depths,
            cut_types,
            subsets,
        })
    }

    pub fn alt_min(&self, alt: AltId) -> u32 {
        self.depths.alt_min[alt].expect("enabled alternatives are productive")
    }

    pub fn alt_max(&self, alt: AltId) -> MaxDs {
        self.depths.alt_max[alt].expect("enabled alternatives are productive")
    }

    pub fn nt_min(&self, nt: NtId) -> Option<u32> {
        self.depths.nt_min[nt]
    }
}

#[derive(Debug, thiserror::Error)]
pub enum GrammarError {
    #[error(transparent)]
    Source(#[from] SourceError),
    #[error("{0}")]
    Invalid(Diagnostics),
    #[error("{0}")]
    Selection(String),
}

//! The loader's inputs pass: the `inputs { ... }` block checked against Table 3 (known
//! terminals, no name or terminal twice, sensor lengths as the simulator's, constants given
//! their values).

use super::Loader;
use crate::grammar::{InputDecl, InputKind};
use crate::inputs;
use crate::syntax::expr::parse_vector;
use crate::syntax::{Rule as PestRule, Span};
use pest::iterators::Pair;

impl<'s> Loader<'s> {
    /// Pass 2: the `inputs { ... }` block, checked against Table 3.
    pub(super) fn inputs(&mut self, decls: &[Pair<'s, PestRule>]) -> Vec<InputDecl> {
        let mut out: Vec<InputDecl> = Vec::new();
        for decl in decls {
            if let Some(d) = self.input(decl.clone(), &out) {
                out.push(d);
            }
        }
        out
    }

    fn input(&mut self, decl: Pair<'s, PestRule>, earlier: &[InputDecl]) -> Option<InputDecl> {
        let mut it = decl.into_inner();
        let id = it.next().expect("id");
        let nm = it.next().expect("name");
        let val = it.next().expect("value");
        let span = Span::of(&id.as_span());
        let k = id
            .as_str()
            .strip_prefix("in")
            .and_then(|d| d.parse::<usize>().ok())
            .filter(|k| inputs::terminal_slot(*k).is_some());
        let Some(k) = k else {
            self.diag.error(
                span,
                format!(
                    "unknown input terminal `{}`: inputs are in1..in14 (Table 3)",
                    id.as_str()
                ),
            );
            return None;
        };
        if earlier.iter().any(|i| i.k == k) {
            self.diag
                .error(span, format!("input `{}` is declared twice", id.as_str()));
            return None;
        }
        let looks_like_other_id = nm.as_str() != id.as_str()
            && nm
                .as_str()
                .strip_prefix("in")
                .is_some_and(|d| d.parse::<usize>().is_ok());
        if looks_like_other_id || earlier.iter().any(|i| i.name == nm.as_str()) {
            self.diag.error(
                Span::of(&nm.as_span()),
                format!("input name `{}` is already used", nm.as_str()),
            );
            return None;
        }
        let kind = match val.as_rule() {
            PestRule::sensor_len => self.sensor_len(val, k)?,
            _ => {
                let vec = val.into_inner().next().expect("vector");
                match parse_vector(&vec) {
                    Ok(v) => InputKind::Constant(v),
                    Err(msg) => {
                        self.diag.error(Span::of(&vec.as_span()), msg);
                        return None;
                    }
                }
            }
        };
        Some(InputDecl {
            k,
            name: nm.as_str().to_string(),
            kind,
        })
    }

    fn sensor_len(&mut self, val: Pair<'s, PestRule>, k: usize) -> Option<InputKind> {
        let n_pair = val.into_inner().next().expect("int");
        let n: usize = n_pair.as_str().parse().unwrap_or(usize::MAX);
        let (_, want) = inputs::terminal_slot(k).expect("known k");
        if inputs::constant_value(k).is_some() {
            self.diag.error(
                Span::of(&n_pair.as_span()),
                format!("in{k} is a constant in Table 3: give its value with `= [...]`"),
            );
            return None;
        }
        if n != want {
            // Reported, then declared with the simulator's length so that its uses do not
            // cascade into more errors.
            self.diag.error(
                Span::of(&n_pair.as_span()),
                format!(
                    "in{k} has {want} values in the simulator, not {}",
                    n_pair.as_str()
                ),
            );
        }
        Some(InputKind::Sensor(want))
    }
}

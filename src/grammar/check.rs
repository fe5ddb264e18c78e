//! The report of `gpc check`: productions per subset, inputs, and minDS/maxDS.

use super::{Grammar, InputKind, MaxDs, Rhs};
use std::fmt::Write as _;

/// The grammar summary that `gpc check` prints, for the default selection's depths and the
/// whole file's rules.
pub fn summary(g: &Grammar) -> String {
    let mut s = String::new();
    write_header(&mut s, g);
    write_inputs(&mut s, g);
    write_productions(&mut s, g);
    write_templates(&mut s, g);
    s
}

/// The name, hash, symbols, subsets and where crossover and mutation act.
fn write_header(s: &mut String, g: &Grammar) {
    let n_alts = g.alts.len();
    let _ = writeln!(s, "grammar {} ({})", g.name, g.path.display());
    let _ = writeln!(s, "hash {:016x}", g.hash);
    let _ = writeln!(s, "start symbol: {}", g.nonterminals[g.start]);
    let _ = writeln!(s, "non-terminals: {}", g.nonterminals.join(", "));
    let _ = writeln!(
        s,
        "{} productions ({} alternatives once input ranges are expanded) in subsets {}",
        g.rules.len(),
        n_alts,
        g.subsets()
            .iter()
            .map(u32::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        s,
        "default selection: subsets {}",
        g.default_subsets
            .iter()
            .map(u32::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        s,
        "crossover and mutation at: {}",
        g.crossover_types
            .iter()
            .map(|&n| g.nonterminals[n].as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
}

/// One line per input: a sensor's width or a constant's values.
fn write_inputs(s: &mut String, g: &Grammar) {
    let _ = writeln!(s, "\ninputs ({}):", g.inputs.len());
    for i in &g.inputs {
        let what = match &i.kind {
            InputKind::Sensor(n) => format!("sensor, {n} value{}", if *n == 1 { "" } else { "s" }),
            InputKind::Constant(v) => format!(
                "constant [{}]",
                v.iter()
                    .map(|x| format!("{x:?}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        let _ = writeln!(s, "  {:<5} {:<18} {what}", i.id(), i.name);
    }
}

/// The productions by subset and the non-terminals, each with its minDS / maxDS.
fn write_productions(s: &mut String, g: &Grammar) {
    // Depths over the whole grammar: each subset's rows are shown with the values they have
    // when every production is available; `gpc check --subsets` narrows this.
    let all = vec![true; g.alts.len()];
    let d = g.depths(&all);
    let _ = writeln!(
        s,
        "\nproductions (minDS / maxDS in derivation steps, all subsets enabled):"
    );
    for subset in g.subsets() {
        let rows: Vec<_> = g.rules.iter().filter(|r| r.subset == subset).collect();
        let _ = writeln!(s, "  subset {subset} ({} productions):", rows.len());
        for r in rows {
            let text = rule_text(g, r);
            let mins: Vec<u32> = r.alts.iter().filter_map(|&a| d.alt_min[a]).collect();
            let maxs: Vec<MaxDs> = r.alts.iter().filter_map(|&a| d.alt_max[a]).collect();
            let min = mins.iter().min().map_or("-".into(), u32::to_string);
            let max = maxs.iter().max().map_or("-".into(), MaxDs::to_string);
            let _ = writeln!(s, "    {text:<34} {min:>3} / {max}");
        }
    }
    let _ = writeln!(s, "\nnon-terminals (minDS / maxDS):");
    for (nt, name) in g.nonterminals.iter().enumerate() {
        let min = d.nt_min[nt].map_or("-".into(), |m| m.to_string());
        let max = d.nt_max[nt].map_or("-".into(), |m| m.to_string());
        let _ = writeln!(s, "  {name:<5} {min:>3} / {max}");
    }
    if d.nt_max.contains(&Some(MaxDs::Unbounded)) {
        let _ = writeln!(
            s,
            "\nmaxDS is unbounded where productions recurse. A \"full\" tree of depth D then \
             takes, at each node with r steps left, an alternative with minDS <= r <= maxDS, so \
             recursion continues until r reaches the inputs' minDS and every leaf sits at depth \
             D; where no alternative reaches r, the deepest one available is taken."
        );
    }
}

/// The templates with their frozen nodes and holes, or why one cannot be used.
fn write_templates(s: &mut String, g: &Grammar) {
    if !g.templates.is_empty() {
        let _ = writeln!(s, "\ntemplates:");
        for t in &g.templates {
            if let Some(d) = &t.unavailable {
                let why = d.errors.first().map_or("", |e| e.message.as_str());
                let _ = writeln!(s, "  {} (cannot be used: {why})", t.name);
                continue;
            }
            let holes = t
                .nodes
                .iter()
                .filter(|n| matches!(n, super::TemplateNode::Hole(_)))
                .count();
            let _ = writeln!(
                s,
                "  {} ({} frozen nodes, {holes} holes)",
                t.name,
                t.nodes.len() - holes
            );
        }
    }
}

/// A production as `lhs → alt | alt`, with a run of inputs shortened to its ends.
fn rule_text(g: &Grammar, r: &super::Rule) -> String {
    let lhs = &g.nonterminals[r.lhs];
    let first = &g.alts[r.alts[0]];
    let all_inputs = r
        .alts
        .iter()
        .all(|&a| matches!(g.alts[a].rhs, Rhs::Input(_)));
    if all_inputs && r.alts.len() > 2 {
        let last = &g.alts[*r.alts.last().expect("non-empty")];
        let (Rhs::Input(a), Rhs::Input(b)) = (&first.rhs, &last.rhs) else {
            unreachable!("input rows hold inputs")
        };
        format!("{lhs} → {} | … | {}", g.inputs[*a].id(), g.inputs[*b].id())
    } else {
        let rhs: Vec<String> = r
            .alts
            .iter()
            .map(|&a| {
                let t = g.alt_text(a);
                t.split_once(" → ")
                    .map_or(t.clone(), |(_, r)| r.to_string())
            })
            .collect();
        format!("{lhs} → {}", rhs.join(" | "))
    }
}

//! Malformed grammar and tree files through the real binary: each gets its message, its
//! `path:line:col`, and exit code 2.

use crate::common;

use common::gpc;

/// Runs `gpc check` on a bad grammar and checks the message and each expected position.
fn bad_grammar(file: &str, positions: &[&str], message: &str) {
    let path = format!("tests/data/bad/{file}");
    let (code, _, err) = gpc(&["check", &path]);
    assert_eq!(code, 2, "exit code for {file}: {err}");
    assert!(
        err.contains(message),
        "{file}: wanted {message:?} in:\n{err}"
    );
    for p in positions {
        let at = format!("--> {path}:{p}");
        assert!(err.contains(&at), "{file}: wanted {at:?} in:\n{err}");
    }
    assert!(err.contains('^'), "{file}: a caret marks the place:\n{err}");
}

#[test]
fn grammar_syntax_error() {
    bad_grammar("syntax.cfg", &["6:5"], "expected `|`, `;`, or a name");
}

#[test]
fn grammar_undefined_nonterminal() {
    bad_grammar("undefined_nt.cfg", &["6:13"], "undefined non-terminal `Q`");
}

#[test]
fn grammar_unreachable() {
    bad_grammar(
        "unreachable.cfg",
        &["7:3"],
        "non-terminal `Q` is unreachable from the start symbol `S`",
    );
}

#[test]
fn grammar_unproductive() {
    bad_grammar(
        "unproductive.cfg",
        &["7:3"],
        "non-terminal `Q` is unproductive",
    );
}

#[test]
fn grammar_unknown_operation() {
    bad_grammar("unknown_op.cfg", &["6:9"], "unknown operation `plus`");
}

#[test]
fn grammar_wrong_arity() {
    bad_grammar("arity.cfg", &["6:9"], "`min` takes 1 argument, not 2");
}

#[test]
fn grammar_duplicate_production() {
    bad_grammar(
        "duplicate.cfg",
        &["9:9"],
        "duplicate production (first given on line 6)",
    );
}

#[test]
fn grammar_unknown_input() {
    bad_grammar(
        "unknown_input.cfg",
        &["6:23"],
        "undefined non-terminal or input `in4`",
    );
}

#[test]
fn grammar_unknown_terminal() {
    bad_grammar(
        "unknown_terminal.cfg",
        &["3:26"],
        "unknown input terminal `in15`",
    );
}

#[test]
fn grammar_wrong_input_length() {
    bad_grammar(
        "wrong_length.cfg",
        &["3:37"],
        "in9 has 680 values in the simulator, not 600",
    );
}

#[test]
fn grammar_template_matching_no_production() {
    bad_grammar(
        "template_nomatch.cfg",
        &["8:14"],
        "no production of `S` applies `ifGrDelay` here",
    );
}

#[test]
fn grammar_include_of_a_missing_part() {
    bad_grammar(
        "include_part.cfg",
        &["8:24"],
        "controllers/recipe.tree has 4 evolved parts, so there is no part 5",
    );
    bad_grammar(
        "include_part_zero.cfg",
        &["8:36"],
        "`0` is not a part number (1 for the first)",
    );
}

#[test]
fn grammar_bad_selection() {
    bad_grammar("bad_select.cfg", &["3:8"], "no rules are in subset 4");
}

#[test]
fn grammar_reports_every_error_at_once() {
    bad_grammar("many.cfg", &["6:23", "7:9", "8:3"], "3 errors");
}

fn bad_tree(file: &str, position: &str, message: &str) {
    let path = format!("tests/data/trees/{file}");
    let (code, _, err) = gpc(&["show", &path, "--grammar", "grammars/nav.cfg"]);
    assert_eq!(code, 2, "exit code for {file}: {err}");
    assert!(
        err.contains(message),
        "{file}: wanted {message:?} in:\n{err}"
    );
    let at = format!("--> {path}:{position}");
    assert!(err.contains(&at), "{file}: wanted {at:?} in:\n{err}");
}

#[test]
fn tree_syntax_error() {
    bad_tree("syntax.tree", "6:1", "expected `,` or `)`");
}

#[test]
fn tree_unknown_operation() {
    bad_tree("unknown_op.tree", "5:1", "unknown operation `minimum`");
}

#[test]
fn tree_wrong_arity() {
    bad_tree("arity.tree", "5:1", "`plusLong` takes 2 arguments, not 1");
    bad_tree("arity2.tree", "5:1", "`ifGreater` takes 4 arguments, not 3");
}

#[test]
fn tree_unknown_input() {
    bad_tree("unknown_input.tree", "5:5", "unknown input `lidar`");
}

#[test]
fn tree_header_errors() {
    bad_tree("header_key.tree", "3:1", "unknown header key `fitnes`");
    bad_tree("header_value.tree", "3:11", "`fitness` must be a number");
}

#[test]
fn tree_for_another_grammar() {
    bad_tree(
        "wrong_grammar.tree",
        "2:11",
        "this tree is for grammar `goal`",
    );
}

#[test]
fn tree_literal_outside_template() {
    bad_tree(
        "literal.tree",
        "5:18",
        "a literal constant is only allowed in a template's frozen part",
    );
}

#[test]
fn evolved_constants_out_of_their_range() {
    bad_grammar(
        "const_bounds.cfg",
        &["6:15"],
        "an evolved constant needs finite bounds, the lower first",
    );
    // navplus's subset 6 is `R ::= const(-1, 1)`: -0.25 is a constant it could have drawn,
    // 1.5 is not.
    let path = "tests/data/trees/const_range.tree";
    let (code, _, err) = gpc(&["show", path, "--grammar", "grammars/navplus.cfg"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("`R ::= const(lo, hi)` with lo ≤ it ≤ hi"),
        "{err}"
    );
    assert!(err.contains(&format!("--> {path}:4:18")), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let ok = dir.path().join("ok.tree");
    std::fs::write(
        &ok,
        "# gpc tree\ngrammar = \"navplus\"\n---\nplusNumber(scan, -0.25)\n",
    )
    .unwrap();
    let (code, out, err) = gpc(&[
        "show",
        ok.to_str().unwrap(),
        "--grammar",
        "grammars/navplus.cfg",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.trim(), "plusNumber(scan, -0.25)");
}

#[test]
fn tree_trailing_text() {
    bad_tree("trailing.tree", "5:11", "expected");
}

#[test]
fn missing_file_is_exit_2() {
    let (code, _, err) = gpc(&["check", "no/such.cfg"]);
    assert_eq!(code, 2);
    assert!(err.contains("no/such.cfg"), "{err}");
}

/// A run directory carries one included tree (read for every include, as `--include` does),
/// so `gpc evolve` on a grammar whose templates include two different trees stops with both
/// names before it writes anything.
#[test]
fn evolve_refuses_templates_that_include_different_trees() {
    let dir = tempfile::tempdir().unwrap();
    let tree = |name: &str, expr: &str| {
        let text = format!("# gpc tree\ngrammar = \"two\"\n---\n{expr}\n");
        std::fs::write(dir.path().join(name), text).unwrap();
    };
    tree("a.tree", "plusLong(wheels, goal)");
    tree("b.tree", "min(goal)");
    let grammar = dir.path().join("two.cfg");
    std::fs::write(
        &grammar,
        "grammar two;\nstart S;\ninputs { in1 wheels : 2; in2 goal : 3; }\n\
         subset 1 {\n  S ::= R;\n  R ::= plusLong R R | min R | in1 | in2;\n}\n\
         template ta = plusLong(include(\"a.tree\"), ?R);\n\
         template tb = plusLong(include(\"b.tree\"), ?R);\n",
    )
    .unwrap();
    let (code, _, err) = gpc(&["check", grammar.to_str().unwrap()]);
    assert_eq!(code, 0, "the grammar itself is fine: {err}");
    let out = dir.path().join("run");
    let (code, _, err) = gpc(&[
        "evolve",
        grammar.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--population",
        "4",
        "--generations",
        "1",
        "--quiet",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("its templates include different trees") && err.contains("--include"),
        "{err}"
    );
    for name in ["a.tree", "b.tree"] {
        assert!(err.contains(name), "{name} named in: {err}");
    }
    assert!(!out.join("grammar.cfg").exists(), "nothing written");
}

/// A grammar whose template includes a tree that is not there (a grammar file copied away
/// from `controllers/`) still loads: runs and trees without that template work, and the
/// missing file is a located error only where the template is used. A template with any
/// other mistake still fails the whole grammar.
#[test]
fn a_template_whose_included_tree_is_missing_fails_only_where_it_is_used() {
    let dir = tempfile::tempdir().unwrap();
    let grammar = dir.path().join("two.cfg");
    let rules = "grammar two;\nstart S;\ninputs { in1 wheels : 2; in2 goal : 3; }\n\
                 subset 1 {\n  S ::= R;\n  R ::= plusLong R R | min R | in1 | in2;\n}\n";
    std::fs::write(
        &grammar,
        format!("{rules}template ta = plusLong(include(\"missing.tree\"), ?R);\n"),
    )
    .unwrap();
    let g = grammar.to_str().unwrap();
    let (code, out, err) = gpc(&["check", g]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("ta (cannot be used: cannot include") && out.contains("missing.tree"),
        "{out}"
    );

    let run = dir.path().join("run");
    let r = run.to_str().unwrap();
    let (code, _, err) = gpc(&[
        "evolve",
        g,
        "--out",
        r,
        "--population",
        "4",
        "--generations",
        "1",
        "--subsets",
        "1",
        "--quiet",
    ]);
    assert_eq!(code, 0, "a run without the template: {err}");
    let best = run.join("best.tree");
    let (code, _, err) = gpc(&["show", best.to_str().unwrap()]);
    assert_eq!(
        code, 0,
        "its tree loads with the run's copy of the grammar: {err}"
    );

    let (code, _, err) = gpc(&[
        "evolve",
        g,
        "--template",
        "ta",
        "--subsets",
        "1",
        "--dry-run",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("template `ta` cannot be used")
            && err.contains("cannot include")
            && err.contains(&format!("--> {g}:8:24")),
        "{err}"
    );

    let tree = dir.path().join("t.tree");
    std::fs::write(
        &tree,
        "# gpc tree\ngrammar = \"two\"\ntemplate = \"ta\"\n---\nplusLong(wheels, goal)\n",
    )
    .unwrap();
    let t = tree.to_str().unwrap();
    let (code, _, err) = gpc(&["show", t, "--grammar", g]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("template `ta` cannot be used: cannot include")
            && err.contains(&format!("(at {g}:8:24)"))
            && err.contains(&format!("--> {t}:3:12")),
        "{err}"
    );

    std::fs::write(
        &grammar,
        format!("{rules}template tb = plusLong(include(\"missing.tree\"), nosuch(?R));\n"),
    )
    .unwrap();
    let (code, _, err) = gpc(&["check", g]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("cannot include") && err.contains("unknown operation `nosuch`"),
        "{err}"
    );
}

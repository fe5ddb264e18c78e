//! One depth limit for every tree gpc makes: a template (with the trees it includes) or a
//! `max_depth` below its holes that would make a tree past what the reader takes is refused
//! where it is written, and a run at the limit writes trees every command reads back.

use super::{fails_with, tmp, write, TREE_HEAD};
use crate::common::gpc;
use std::path::Path;

/// `min(` `n` deep around `inner`.
fn mins(n: usize, inner: &str) -> String {
    format!("{}{inner}{}", "min(".repeat(n), ")".repeat(n))
}

/// nav.cfg with `template` added, written beside the trees it may include.
fn grammar_with(dir: &Path, template: &str) -> String {
    let nav = std::fs::read_to_string("grammars/nav.cfg").unwrap();
    write(dir, "deep.cfg", format!("{nav}\n{template}\n"))
}

#[test]
fn a_template_around_a_deep_include_is_refused_at_the_template() {
    let d = tmp();
    // The included tree alone reads: 255 brackets deep.
    let inc = write(
        d.path(),
        "inc.tree",
        format!("{TREE_HEAD}{}\n", mins(255, "wheels")),
    );
    let (code, _, err) = gpc(&["show", &inc, "-g", "grammars/nav.cfg"]);
    assert_eq!(code, 0, "{err}");
    let g = grammar_with(
        d.path(),
        &format!("template deep = {};", mins(250, "include(\"inc.tree\")")),
    );
    let at = format!("{g}:");
    let err = fails_with(
        &["check", &g],
        &[
            "template `deep` makes trees 507 derivation steps deep with the trees it includes",
            "may be at most 256 deep, so that it reads back",
            &at,
        ],
    );
    // The place is the template's name.
    let line = std::fs::read_to_string(&g)
        .unwrap()
        .lines()
        .position(|l| l.starts_with("template deep"))
        .unwrap()
        + 1;
    assert!(err.contains(&format!("{g}:{line}:10")), "{err}");
    fails_with(
        &["evolve", &g, "--template", "deep", "--dry-run", "-q"],
        &["template `deep` makes trees 507"],
    );
}

#[test]
fn max_depth_below_a_deep_hole_is_refused_and_a_run_at_the_limit_reads_back() {
    let d = tmp();
    // The hole sits 241 steps down (the start symbol, then 240 mins).
    let g = grammar_with(d.path(), &format!("template hole = {};", mins(240, "?R")));
    let (code, _, err) = gpc(&["check", &g]);
    assert_eq!(code, 0, "{err}");
    let cfg = |max_depth: u32| {
        write(
            d.path(),
            "exp.toml",
            format!(
                "grammar = \"deep.cfg\"\ntemplate = \"hole\"\nmaps = [\"{}/maps/fig6-a.toml\"]\n\
                 population = 6\ngenerations = 2\nt_sim = 2.0\nmax_depth = {max_depth}\n\
                 [init]\nd_max = 6\n",
                env!("CARGO_MANIFEST_DIR")
            ),
        )
    };
    let exp = cfg(17);
    fails_with(
        &["evolve", "--config", &exp, "--dry-run", "-q"],
        &[
            "`max_depth`: 17 below the holes of template `hole`, the deepest of them 241 \
             steps down, makes trees up to 258 deep",
            "max_depth may be at most 15 with this template",
            &format!("--> {exp}:7:1"),
        ],
    );
    // At the limit: every tree the run writes reads back, as a tree and from the checkpoint.
    let exp = cfg(15);
    let run = d.path().join("run");
    let (code, _, err) = gpc(&[
        "evolve",
        "--config",
        &exp,
        "-q",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let best = run.join("best.tree").display().to_string();
    for cmd in [
        vec!["show", best.as_str()],
        vec!["sim", &best, "--map", "maps/fig6-a.toml", "--time", "1"],
        vec!["compile", &best, "-o", "/dev/null"],
    ] {
        let (code, _, err) = gpc(&cmd);
        assert_eq!(code, 0, "gpc {cmd:?}: {err}");
    }
    let (code, _, err) = gpc(&[
        "evolve",
        "--resume",
        run.to_str().unwrap(),
        "--generations",
        "3",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
}

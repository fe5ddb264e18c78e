//! The layering ARCHITECTURE.md promises, checked on the source: lib.rs lists the modules in
//! pipeline order and no module imports one listed after it (so there are no cycles either);
//! no two files import each other; ARCHITECTURE.md names every source file (the Python module's
//! too); no function is longer than 100 lines (there too); `sim/mod.rs` and `evolve/mod.rs` only re-export; the README stays a short user's guide and the docs'
//! relative links lead to files.

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The source without `//` comments (doc links may point anywhere).
fn code(text: &str) -> String {
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) if !l[..i].contains('"') => &l[..i],
            _ => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn layers() -> Vec<String> {
    let lib = std::fs::read_to_string("src/lib.rs").unwrap();
    lib.lines()
        .filter_map(|l| l.strip_prefix("pub mod "))
        .map(|m| m.trim_end_matches(';').to_string())
        .collect()
}

#[test]
fn no_module_imports_a_later_stage() {
    let order = layers();
    assert!(order.len() > 10, "{order:?}");
    let rank = |m: &str| order.iter().position(|x| x == m);
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    let mut bad = Vec::new();
    for f in files {
        let rel = f.strip_prefix("src").unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy()
            .trim_end_matches(".rs")
            .to_string();
        let Some(own) = rank(&top) else { continue };
        let text = code(&std::fs::read_to_string(&f).unwrap());
        for (i, _) in text.match_indices("crate::") {
            let name: String = text[i + 7..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if let Some(r) = rank(&name) {
                if r > own {
                    bad.push(format!("{}: uses crate::{name}", f.display()));
                }
            }
        }
    }
    bad.sort();
    bad.dedup();
    assert!(
        bad.is_empty(),
        "imports from a later stage:\n{}",
        bad.join("\n")
    );
}

/// The module path of a source file (`src/sim/map.rs`: `sim::map`; `src/sim/mod.rs`: `sim`).
fn module_of(file: &Path) -> Vec<String> {
    let rel = file.strip_prefix("src").unwrap().with_extension("");
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if parts
        .last()
        .is_some_and(|l| l == "mod" || l == "lib" || l == "main")
    {
        parts.pop();
    }
    parts
}

/// The source files a file's `crate::` and `super::` paths (outside its tests) name.
fn file_imports(file: &Path, modules: &[Vec<String>]) -> Vec<Vec<String>> {
    let own = module_of(file);
    let text = code(&std::fs::read_to_string(file).unwrap());
    let text = text.split("#[cfg(test)]\nmod tests").next().unwrap_or("");
    // `super` of a file `a/b.rs` is `a`; of `a/b/mod.rs` it is `a` too.
    let parent: Vec<String> = own[..own.len().saturating_sub(1)].to_vec();
    let mut out = Vec::new();
    for (i, _) in text
        .match_indices("crate::")
        .chain(text.match_indices("super::"))
    {
        if i > 0 && text[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let path: String = text[i..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
            .collect();
        let mut words: Vec<&str> = path.split("::").filter(|w| !w.is_empty()).collect();
        let mut base = if words[0] == "crate" {
            words.remove(0);
            Vec::new()
        } else {
            let mut b = parent.clone();
            words.remove(0);
            while words.first() == Some(&"super") {
                words.remove(0);
                b.pop();
            }
            b
        };
        base.extend(words.iter().map(|w| w.to_string()));
        while !base.is_empty() && !modules.contains(&base) {
            base.pop();
        }
        if !base.is_empty() && base != own && !own.starts_with(&base) {
            out.push(base);
        }
    }
    out
}

#[test]
fn no_two_files_import_each_other() {
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    let modules: Vec<Vec<String>> = files.iter().map(|f| module_of(f)).collect();
    let imports: Vec<Vec<Vec<String>>> = files.iter().map(|f| file_imports(f, &modules)).collect();
    let mut cycles = Vec::new();
    for (a, ia) in imports.iter().enumerate() {
        for b in ia {
            let Some(bi) = modules.iter().position(|m| m == b) else {
                continue;
            };
            if a < bi && imports[bi].contains(&modules[a]) {
                cycles.push(format!("{} <-> {}", modules[a].join("::"), b.join("::")));
            }
        }
    }
    cycles.sort();
    cycles.dedup();
    assert!(
        cycles.is_empty(),
        "files that import each other:\n{}",
        cycles.join("\n")
    );
    // The check sees an import: evolve::run uses evolve::checkpoint.
    let run = modules
        .iter()
        .position(|m| m.join("::") == "evolve::run")
        .unwrap();
    assert!(imports[run]
        .iter()
        .any(|m| m.join("::") == "evolve::checkpoint"));
}

#[test]
fn no_function_is_longer_than_100_lines() {
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    rust_files(Path::new("python/src"), &mut files);
    let mut long = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (i, l) in lines.iter().enumerate() {
            let t = l.trim_start();
            let mut rest = t;
            for prefix in ["pub(crate) ", "pub(super) ", "pub ", "const ", "unsafe "] {
                rest = rest.strip_prefix(prefix).unwrap_or(rest);
            }
            if !rest.starts_with("fn ") {
                continue;
            }
            let indent = l.len() - t.len();
            // The function ends at the first line closing its brace at its own indentation.
            let end = lines[i..]
                .iter()
                .position(|x| {
                    x.len() > indent
                        && x[indent..].starts_with('}')
                        && x[..indent].trim().is_empty()
                })
                .map(|k| i + k);
            if let Some(end) = end {
                if end - i + 1 > 100 {
                    long.push(format!("{}:{} ({} lines)", f.display(), i + 1, end - i + 1));
                }
            }
        }
    }
    assert!(
        long.is_empty(),
        "functions over 100 lines:\n{}",
        long.join("\n")
    );
}

/// ARCHITECTURE.md's code map names every source file, the Python module's included (a new
/// file gets its line there).
#[test]
fn architecture_md_names_every_source_file() {
    let map = std::fs::read_to_string("ARCHITECTURE.md").unwrap();
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    rust_files(Path::new("python/src"), &mut files);
    let before = files.len();
    for e in std::fs::read_dir("python/gpc").unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "py" || x == "pyi") {
            files.push(p);
        }
    }
    assert!(files.len() > before, "python/gpc has no Python files");
    let missing: Vec<String> = files
        .iter()
        .filter_map(|f| f.file_name()?.to_str().map(str::to_string))
        .filter(|name| !["mod.rs", "lib.rs", "main.rs"].contains(&name.as_str()))
        .filter(|name| !map.contains(&format!("`{name}`")) && !map.contains(&format!("/{name}`")))
        .collect();
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md does not name {missing:?}"
    );
}

/// The simulator's and the runs' `mod.rs` declare and re-export their files; what the children
/// share lives in a file of its own (`sim/robot.rs`, `evolve/error.rs`).
#[test]
fn sim_and_evolve_mod_files_only_re_export() {
    for f in ["src/sim/mod.rs", "src/evolve/mod.rs"] {
        let text = code(&std::fs::read_to_string(f).unwrap());
        let defs: Vec<&str> = text
            .lines()
            .filter(|l| {
                let t = l.trim_start();
                let t = t.strip_prefix("pub ").unwrap_or(t);
                [
                    "struct ", "enum ", "fn ", "trait ", "impl", "const ", "static ", "type ",
                ]
                .iter()
                .any(|k| t.starts_with(k))
            })
            .collect();
        assert!(defs.is_empty(), "{f} defines {defs:?}");
    }
}

/// Words of 7 to 40 hex digits with a digit and a letter among them: how commit hashes look.
fn hash_like_words(text: &str) -> Vec<&str> {
    text.split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| (7..=40).contains(&w.len()))
        .filter(|w| {
            w.chars()
                .all(|c| c.is_ascii_hexdigit() && !c.is_ascii_uppercase())
        })
        .filter(|w| w.chars().any(|c| c.is_ascii_digit()))
        .filter(|w| w.chars().any(|c| c.is_ascii_alphabetic()))
        .collect()
}

/// "issue 13", "issue-13", "issues 12, 13": the tracker's numbers belong in CHANGELOG.md.
fn issue_numbers(text: &str) -> Vec<String> {
    let lower = text.to_lowercase();
    let mut found = Vec::new();
    for (i, _) in lower.match_indices("issue") {
        let rest = lower[i + 5..].trim_start_matches('s');
        let rest = rest.trim_start_matches([' ', '-', '#']);
        if rest.starts_with(|c: char| c.is_ascii_digit()) {
            found.push(lower[i..(i + 20).min(lower.len())].to_string());
        }
    }
    found
}

/// Relative links `](path)` of a Markdown file, without their `#fragment`.
fn relative_links(text: &str) -> Vec<&str> {
    text.match_indices("](")
        .filter_map(|(i, _)| {
            let rest = &text[i + 2..];
            let link = &rest[..rest.find(')')?];
            let link = link.split('#').next().unwrap_or("");
            (!link.is_empty() && !link.contains("://")).then_some(link)
        })
        .collect()
}

#[test]
fn the_readme_is_a_short_users_guide() {
    let readme = std::fs::read_to_string("README.md").unwrap();
    assert!(
        readme.len() <= 12 * 1024,
        "README.md is {} bytes; results go to docs/results.md, figures to docs/performance.md, \
         history to CHANGELOG.md",
        readme.len()
    );
    assert_eq!(
        hash_like_words(&readme),
        Vec::<&str>::new(),
        "commit hashes in README.md"
    );
    assert_eq!(
        issue_numbers(&readme),
        Vec::<String>::new(),
        "issue numbers in README.md"
    );
    for doc in ["docs/results.md", "docs/performance.md", "CHANGELOG.md"] {
        assert!(readme.contains(doc), "README.md does not point to {doc}");
    }
}

#[test]
fn relative_links_in_the_docs_lead_to_files() {
    let mut docs = vec![PathBuf::from("README.md"), PathBuf::from("CHANGELOG.md")];
    docs.push(PathBuf::from("ARCHITECTURE.md"));
    docs.push(PathBuf::from("controllers/README.md"));
    for e in std::fs::read_dir("docs").unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "md") {
            docs.push(p);
        }
    }
    let mut broken = Vec::new();
    for doc in &docs {
        let text = std::fs::read_to_string(doc).unwrap();
        let dir = doc.parent().unwrap();
        for link in relative_links(&text) {
            if !dir.join(link).exists() {
                broken.push(format!("{}: {link}", doc.display()));
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn the_doc_checks_catch_what_they_look_for() {
    assert_eq!(
        hash_like_words("landed in 51759f3, 2.68 x 10"),
        vec!["51759f3"]
    );
    assert_eq!(
        hash_like_words("deadbeef 1234567 barn_250"),
        Vec::<&str>::new()
    );
    assert_eq!(issue_numbers("as issue 13 asked; issues 12, 13").len(), 2);
    assert_eq!(issue_numbers("the issue-13 baseline").len(), 1);
    assert!(issue_numbers("an issue of speed").is_empty());
    assert_eq!(
        relative_links("[a](docs/x.md#y) [b](https://e.org) [c](z)"),
        vec!["docs/x.md", "z"]
    );
}

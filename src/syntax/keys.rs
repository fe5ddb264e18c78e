//! Finding where a key is written, so that an error found after parsing (a value out of range,
//! a start inside an obstacle) can still point at its line: TOML keys and tables, JSON object
//! keys.

use super::Span;

/// Span of `key` in the file: `key = ...` at the start of a line (for `table.key`, after the
/// line `[table]`), else the table header `[key]`; for a `table.key` not written there, the
/// header `[table]`.
pub fn toml_key(src: &str, key: &str) -> Option<Span> {
    let (table, last) = match key.rsplit_once('.') {
        Some((t, l)) => (Some(t), l),
        None => (None, key),
    };
    if last.is_empty() {
        return None;
    }
    let mut off = 0;
    let mut in_table = table.is_none();
    let mut header = None;
    // A table's key that is not written (its default is what is wrong) is placed at the
    // table's header.
    let mut table_header = None;
    for line in src.split_inclusive('\n') {
        let t = line.trim_start();
        let start = off + (line.len() - t.len());
        off += line.len();
        if t.starts_with('[') {
            let name = t.trim_start_matches('[');
            let name = name.split(']').next().unwrap_or("").trim();
            in_table = table == Some(name);
            if in_table && table_header.is_none() {
                table_header = Some(Span {
                    start,
                    end: start + t.trim_end().len(),
                });
            }
            if table.is_none() && name == last && header.is_none() {
                header = Some(Span {
                    start,
                    end: start + t.trim_end().len(),
                });
            }
            continue;
        }
        if in_table && t.starts_with(last) && t[last.len()..].trim_start().starts_with('=') {
            return Some(Span {
                start,
                end: start + last.len(),
            });
        }
    }
    header.or(table_header)
}

/// Span of the first `"key":` in JSON text.
pub fn json_key(src: &str, key: &str) -> Option<Span> {
    let quoted = format!("\"{key}\"");
    let mut from = 0;
    while let Some(i) = src[from..].find(&quoted) {
        let start = from + i;
        let after = start + quoted.len();
        if src[after..].trim_start().starts_with(':') {
            return Some(Span { start, end: after });
        }
        from = after;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_found_in_tables() {
        let src = "name = \"x\"\n[selection]\nkind = \"tournament\"\nsize = 0\n[robot]\nbody_radius = 1\n";
        assert_eq!(
            toml_key(src, "selection.size").map(|s| s.start),
            src.find("size")
        );
        assert_eq!(toml_key(src, "robot").map(|s| s.start), src.find("[robot]"));
        assert_eq!(toml_key(src, "name").map(|s| s.start), Some(0));
        assert_eq!(toml_key(src, "size"), None);
        // A key the table lacks: its header.
        assert_eq!(
            toml_key(src, "robot.axle_length").map(|s| s.start),
            src.find("[robot]")
        );
        assert_eq!(toml_key(src, "islands.count"), None);
    }

    #[test]
    fn json_keys() {
        let src = "{\"name\": \"start\", \"start\": [1, 2]}";
        assert_eq!(json_key(src, "start").map(|s| s.start), Some(18));
        assert_eq!(json_key(src, "goal"), None);
    }
}

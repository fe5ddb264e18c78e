//! A viewer page: the data (maps, controllers, episodes, a run or a bench section) put into
//! the HTML template with its CSS and JS (`viewer.html`, `viewer.css`, `viewer.js`, embedded
//! in the binary), as one self-contained file.

use super::data::{ControllerRecord, EpisodeRecord, MapRecord};
use super::sections::{BenchRecord, RunRecord};
use serde::Serialize;

const TEMPLATE: &str = include_str!("viewer.html");
const CSS: &str = include_str!("viewer.css");
const JS: &str = include_str!("viewer.js");

/// What a page shows (`kind` in its data: `"episodes"`, `"run"` or `"bench"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Episodes of one controller (`gpc view TREE --map ...`).
    Episodes,
    /// A run: its best controller's episodes, the fitness curve and the history.
    Run,
    /// A bench: thumbnails per suite and contender, some episodes in full.
    Bench,
}

/// A page's content; [`Page::html`] is the file.
#[derive(Clone, Debug)]
pub struct Page {
    pub kind: Kind,
    pub title: String,
    /// Lines shown under the title (what was run, what is embedded).
    pub notes: Vec<String>,
    pub maps: Vec<MapRecord>,
    pub controllers: Vec<ControllerRecord>,
    pub episodes: Vec<EpisodeRecord>,
    /// A run page's section (`null` on the others).
    pub run: Option<RunRecord>,
    /// A bench page's section (`null` on the others).
    pub bench: Option<BenchRecord>,
}

/// The embedded data: a [`Page`] and the format's version, keys in sorted order.
#[derive(Serialize)]
struct PageData<'a> {
    bench: Option<&'a BenchRecord>,
    controllers: &'a [ControllerRecord],
    episodes: &'a [EpisodeRecord],
    /// The version of the data format (docs/viewer.md).
    format: u32,
    kind: Kind,
    maps: &'a [MapRecord],
    notes: &'a [String],
    run: Option<&'a RunRecord>,
    title: &'a str,
}

/// The data format a page is written in.
const FORMAT: u32 = 1;

impl Page {
    pub fn new(kind: Kind, title: impl Into<String>) -> Page {
        Page {
            kind,
            title: title.into(),
            notes: Vec::new(),
            maps: Vec::new(),
            controllers: Vec::new(),
            episodes: Vec::new(),
            run: None,
            bench: None,
        }
    }

    /// The embedded data as JSON text.
    pub fn data(&self) -> String {
        let v = PageData {
            bench: self.bench.as_ref(),
            controllers: &self.controllers,
            episodes: &self.episodes,
            format: FORMAT,
            kind: self.kind,
            maps: &self.maps,
            notes: &self.notes,
            run: self.run.as_ref(),
            title: &self.title,
        };
        serde_json::to_string(&v).expect("page data is JSON")
    }

    /// The self-contained HTML file.
    pub fn html(&self) -> String {
        // `<` appears in JSON only inside strings, where `\u003c` means the same: so no
        // `</script>` or `<!--` in a map or tree name can end the data block early.
        let data = self.data().replace('<', "\\u003c");
        let title = escape(&self.title);
        let written_by = escape(&crate::files::tree_file::gpc_version());
        fill(
            TEMPLATE,
            &[
                ("{{TITLE}}", &title),
                ("{{WRITTEN_BY}}", &written_by),
                ("{{CSS}}", CSS),
                ("{{JS}}", JS),
                ("{{DATA}}", &data),
            ],
        )
    }
}

/// The template with each placeholder replaced, in one pass over the template only, so a
/// placeholder's text inside the data or the script is left alone.
fn fill(template: &str, parts: &[(&str, &str)]) -> String {
    let mut out =
        String::with_capacity(template.len() + parts.iter().map(|p| p.1.len()).sum::<usize>());
    let mut rest = template;
    while let Some(i) = rest.find("{{") {
        out.push_str(&rest[..i]);
        let tail = &rest[i..];
        match parts.iter().find(|(k, _)| tail.starts_with(k)) {
            Some((k, v)) => {
                out.push_str(v);
                rest = &tail[k.len()..];
            }
            None => {
                out.push_str("{{");
                rest = &tail[2..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// Text for HTML content and attributes.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_cannot_close_the_script() {
        let mut p = Page::new(Kind::Episodes, "a </script><b> & {{JS}}");
        p.notes.push("</script><!-- {{DATA}}".into());
        let html = p.html();
        assert_eq!(
            html.matches("</script>").count(),
            3,
            "the error catcher, data, script"
        );
        assert!(html.contains("<title>a &lt;/script&gt;&lt;b&gt; &amp; {{JS}}</title>"));
        let start = html.find(r#"id="gpc-data">"#).unwrap() + 14;
        let end = start + html[start..].find("</script>").unwrap();
        let v: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
        assert_eq!(v["notes"][0], "</script><!-- {{DATA}}");
        assert_eq!(v["kind"], "episodes");
    }
}

//! A pass over the layout file with quick-xml's event reader, before serde
//! reads it: it checks the vocabulary (which tags go where, which attributes
//! each takes) and records the line of every tag, so that later errors can
//! point at a real line. serde keeps document order, so the i-th top-level
//! item serde returns is the i-th top-level tag found here.

use quick_xml::Reader;
use quick_xml::events::{BytesStart, Event};

use super::{At, Diagnostics, LayoutError};

/// Tags allowed directly under a parent, and the attributes each takes.
const VOCABULARY: &[(&str, &str, &[&str])] = &[
    ("", "layout", &["name", "description"]),
    (
        "layout",
        "element",
        &["name", "fmu", "isolate", "call_timeout"],
    ),
    ("element", "param", &["name", "value"]),
    (
        "layout",
        "hinge",
        &[
            "name",
            "kind",
            "from",
            "to",
            "stiffness",
            "damping",
            "rot_stiffness",
            "rot_damping",
        ],
    ),
    ("layout", "connect", &["from", "to"]),
    (
        "layout",
        "signal",
        &[
            "to",
            "kind",
            "unit",
            "value",
            "t0",
            "t1",
            "v0",
            "v1",
            "amplitude",
            "frequency",
            "phase",
            "offset",
            "file",
            "column",
        ],
    ),
    (
        "layout",
        "run",
        &["start", "stop", "step", "algorithm", "parallel", "max_gap"],
    ),
    ("run", "record", &["variables", "every", "interval"]),
];

/// Lines (1-based) of the tags of one layout file, in document order.
#[derive(Debug, Default, Clone)]
pub struct Lines {
    /// Each top-level child of `<layout>`: its tag and line.
    pub items: Vec<(String, usize)>,
    /// For each `<element>` (in order), the lines of its `<param>`s.
    pub params: Vec<Vec<usize>>,
    /// The line of `<record>`, if any.
    pub record: Option<usize>,
    /// The line of the root tag.
    pub root: usize,
}

/// Maps byte offsets to 1-based line numbers.
pub struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    pub fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        LineIndex { starts }
    }

    pub fn line(&self, offset: u64) -> usize {
        let offset = usize::try_from(offset).unwrap_or(usize::MAX);
        match self.starts.binary_search(&offset) {
            Ok(i) => i + 1,
            Err(i) => i,
        }
    }
}

/// Scan `text`; every problem becomes a diagnostic with its line.
pub fn scan(text: &str, file: &std::path::Path) -> Result<Lines, LayoutError> {
    let index = LineIndex::new(text);
    let mut reader = Reader::from_str(text);
    let mut stack: Vec<String> = Vec::new();
    let mut lines = Lines::default();
    let mut diags = Diagnostics::new(file);
    let mut seen_root = false;
    loop {
        let before = reader.buffer_position();
        let event = match reader.read_event() {
            Ok(e) => e,
            Err(e) => {
                let line = index.line(reader.error_position());
                diags.error(At::line(line), format!("malformed XML: {e}"));
                return Err(diags.into_error());
            }
        };
        // Skip whitespace before the tag itself: `before` is where the
        // previous event ended, which may be a newline earlier.
        let tag_line = |reader: &Reader<&[u8]>| {
            let start = usize::try_from(before).unwrap_or(0);
            let end = usize::try_from(reader.buffer_position()).unwrap_or(text.len());
            let skip = text
                .get(start..end)
                .map(|s| s.len() - s.trim_start().len())
                .unwrap_or(0);
            index.line(before + skip as u64)
        };
        match event {
            Event::Start(ref e) | Event::Empty(ref e) => {
                let line = tag_line(&reader);
                let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                let parent = stack.last().map(String::as_str).unwrap_or("");
                if parent.is_empty() {
                    if seen_root {
                        diags.error(At::line(line), format!("a second root tag <{name}>"));
                    }
                    seen_root = true;
                    lines.root = line;
                }
                match VOCABULARY
                    .iter()
                    .find(|(p, n, _)| *p == parent && *n == name)
                {
                    None => {
                        let allowed: Vec<&str> = VOCABULARY
                            .iter()
                            .filter(|(p, _, _)| *p == parent)
                            .map(|(_, n, _)| *n)
                            .collect();
                        let where_ = if parent.is_empty() {
                            "as the root".to_string()
                        } else {
                            format!("inside <{parent}>")
                        };
                        let hint = if allowed.is_empty() {
                            format!("<{parent}> takes no child tags")
                        } else {
                            format!("expected {}", allowed.join(", "))
                        };
                        diags.error(
                            At::line(line),
                            format!("unknown tag <{name}> {where_} ({hint})"),
                        );
                    }
                    Some((_, _, attrs)) => {
                        check_attributes(e, attrs, &name, line, &mut diags);
                    }
                }
                match (parent, name.as_str()) {
                    ("layout", tag) => {
                        lines.items.push((tag.to_string(), line));
                        if tag == "element" {
                            lines.params.push(Vec::new());
                        }
                    }
                    ("element", "param") => {
                        if let Some(p) = lines.params.last_mut() {
                            p.push(line);
                        }
                    }
                    ("run", "record") => {
                        if lines.record.is_some() {
                            diags.error(At::line(line), "more than one <record> in <run>");
                        }
                        lines.record = Some(line);
                    }
                    _ => {}
                }
                if matches!(event, Event::Start(_)) {
                    stack.push(name);
                }
            }
            Event::End(_) => {
                stack.pop();
            }
            Event::Text(ref t) => {
                let raw = String::from_utf8_lossy(t.as_ref());
                if !raw.trim().is_empty() {
                    let line = tag_line(&reader);
                    let parent = stack.last().map(String::as_str).unwrap_or("(top level)");
                    diags.error(
                        At::line(line),
                        // not quoted: the file may be anything
                        format!(
                            "unexpected text in <{parent}> (a layout holds tags only{})",
                            if stack.is_empty() {
                                "; is this a layout file?"
                            } else {
                                ""
                            }
                        ),
                    );
                }
            }
            Event::CData(_) => {
                let line = tag_line(&reader);
                diags.error(At::line(line), "unexpected CDATA section");
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if !seen_root {
        diags.error(At::line(1), "empty document: expected a <layout> root tag");
    }
    diags.finish(lines).map(|(lines, _)| lines)
}

fn check_attributes(
    e: &BytesStart<'_>,
    allowed: &[&str],
    tag: &str,
    line: usize,
    diags: &mut Diagnostics,
) {
    for attr in e.attributes() {
        match attr {
            Err(err) => diags.error(
                At::line(line),
                format!("malformed attribute in <{tag}>: {err}"),
            ),
            Ok(a) => {
                let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
                if !allowed.contains(&key.as_str()) {
                    diags.error(
                        At::line(line),
                        format!(
                            "unknown attribute '{key}' on <{tag}> (expected one of: {})",
                            allowed.join(", ")
                        ),
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn lines_of_offsets() {
        let idx = LineIndex::new("a\nbc\n\nd");
        assert_eq!(idx.line(0), 1);
        assert_eq!(idx.line(1), 1);
        assert_eq!(idx.line(2), 2);
        assert_eq!(idx.line(5), 3);
        assert_eq!(idx.line(6), 4);
    }

    #[test]
    fn records_tag_lines() {
        let text = "<layout>\n  <element name=\"a\" fmu=\"a.fmu\">\n    <param name=\"m\" value=\"1\"/>\n\n    <param name=\"k\" value=\"2\"/>\n  </element>\n  <run stop=\"1\">\n <record every=\"2\"/></run>\n</layout>\n";
        let lines = scan(text, Path::new("x.xml")).unwrap();
        assert_eq!(lines.root, 1);
        assert_eq!(lines.items, vec![("element".into(), 2), ("run".into(), 7)]);
        assert_eq!(lines.params, vec![vec![3, 5]]);
        assert_eq!(lines.record, Some(8));
    }
}

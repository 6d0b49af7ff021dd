//! A small element tree over quick-xml that remembers the line of every element, for SSP
//! files. Names are matched by their local part (`ssd:Component` is `Component`), so a file
//! that binds the SSP namespaces to other prefixes, or uses a default namespace, reads the
//! same.
//!
//! Hostile input is refused, not obeyed: nesting deeper than [`MAX_DEPTH`] (the tree's
//! derived `Drop` and `Clone` recurse, and 150,000 nested elements overflowed the stack), and
//! the characters XML 1.0 forbids (controls other than tab, LF and CR; U+FFFE, U+FFFF), raw
//! or written as character references in attributes. Lines are counted in one pass over the
//! text ([`Lines`]), so parsing is linear in the file's size.

use fmi2_import::model_description::Lines;
use quick_xml::events::{BytesStart, Event};

/// Deepest nesting of elements accepted. SSP files nest about ten deep; annotations from a
/// tool may add some levels, not hundreds.
pub const MAX_DEPTH: usize = 1000;

#[derive(Debug, Clone)]
pub struct Element {
    /// Local name (without prefix).
    pub name: String,
    /// Attributes by local name; namespace declarations are dropped.
    pub attributes: Vec<(String, String)>,
    pub children: Vec<Element>,
    /// 1-based line of the start tag.
    pub line: usize,
}

impl Element {
    pub fn attribute(&self, name: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    pub fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    pub fn children<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
}

fn local(name: &[u8]) -> String {
    let local = match name.iter().position(|&b| b == b':') {
        Some(i) => &name[i + 1..],
        None => name,
    };
    String::from_utf8_lossy(local).into_owned()
}

/// Whether XML 1.0 (production Char) forbids `c` in a document.
fn forbidden(c: char) -> bool {
    (c < ' ' && !matches!(c, '\t' | '\n' | '\r')) || matches!(c, '\u{fffe}' | '\u{ffff}')
}

/// The first character XML 1.0 forbids in `text`, with its 1-based line.
fn first_forbidden(text: &str) -> Option<(usize, char)> {
    let (pos, c) = text.char_indices().find(|&(_, c)| forbidden(c))?;
    Some((Lines::new(text).at(pos), c))
}

fn element(start: &BytesStart, line: usize) -> Result<Element, (usize, String)> {
    let mut attributes = Vec::new();
    for attribute in start.attributes() {
        let attribute = attribute.map_err(|e| (line, format!("malformed XML attribute: {e}")))?;
        let key = attribute.key.as_ref();
        if key == b"xmlns" || key.starts_with(b"xmlns:") {
            continue;
        }
        let value = attribute
            .unescape_value()
            .map_err(|e| (line, format!("malformed XML attribute value: {e}")))?
            .into_owned();
        let name = local(key);
        if let Some(c) = value.chars().find(|&c| forbidden(c)) {
            return Err((
                line,
                format!(
                    "attribute {name} holds the character U+{:04X}, which XML 1.0 forbids",
                    c as u32
                ),
            ));
        }
        attributes.push((name, value));
    }
    Ok(Element {
        name: local(start.name().as_ref()),
        attributes,
        children: Vec::new(),
        line,
    })
}

/// Parses a document into its root element; errors carry the line.
pub fn parse(text: &str) -> Result<Element, (usize, String)> {
    // A UTF-8 byte order mark is allowed before the XML declaration.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if let Some((line, c)) = first_forbidden(text) {
        return Err((
            line,
            format!(
                "malformed XML: the control character U+{:04X}, which XML 1.0 forbids",
                c as u32
            ),
        ));
    }
    let mut reader = quick_xml::Reader::from_str(text);
    reader.config_mut().check_end_names = true;
    let mut lines = Lines::new(text);
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    loop {
        let start = reader.buffer_position() as usize;
        let event = reader.read_event().map_err(|e| {
            (
                lines.at(reader.error_position() as usize),
                format!("malformed XML: {e}"),
            )
        })?;
        let line = lines.at(start);
        let finished = match event {
            Event::Start(ref e) | Event::Empty(ref e) if stack.len() >= MAX_DEPTH => {
                return Err((
                    line,
                    format!(
                        "elements are nested more than {MAX_DEPTH} deep (<{}> inside <{}>)",
                        local(e.name().as_ref()),
                        stack.last().map_or("", |p| p.name.as_str())
                    ),
                ));
            }
            Event::Start(e) => {
                stack.push(element(&e, line)?);
                None
            }
            Event::Empty(e) => Some(element(&e, line)?),
            Event::End(_) => stack.pop(),
            Event::Eof => break,
            Event::Text(t) if stack.is_empty() && !t.iter().all(u8::is_ascii_whitespace) => {
                return Err((line, "malformed XML: text outside the root element".into()));
            }
            _ => None,
        };
        if let Some(done) = finished {
            match stack.last_mut() {
                Some(parent) => parent.children.push(done),
                None if root.is_none() => root = Some(done),
                None => {
                    return Err((
                        done.line,
                        format!("a second root element <{}> follows the first", done.name),
                    ))
                }
            }
        }
    }
    if let Some(open) = stack.last() {
        return Err((
            lines.at(text.len()),
            format!(
                "malformed XML: the document ends inside <{}> opened on line {}",
                open.name, open.line
            ),
        ));
    }
    root.ok_or((1, "the document has no root element".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_limit_is_exact() {
        let document = |depth: usize| format!("{}{}", "<a>".repeat(depth), "</a>".repeat(depth));
        parse(&document(MAX_DEPTH)).unwrap();
        let (line, message) = parse(&document(MAX_DEPTH + 1)).unwrap_err();
        assert_eq!(line, 1);
        assert!(
            message.contains("nested more than 1000 deep (<a> inside <a>)"),
            "{message}"
        );
        let empty = format!(
            "{}<b/>{}",
            "<a>".repeat(MAX_DEPTH),
            "</a>".repeat(MAX_DEPTH)
        );
        assert!(parse(&empty).is_err());
    }

    #[test]
    fn forbidden_characters() {
        assert_eq!(first_forbidden("a\n\tb\r\n\u{7f}\u{85}"), None);
        assert_eq!(first_forbidden("a\n\nb\u{0}"), Some((3, '\u{0}')));
        assert_eq!(first_forbidden("\u{ffff}"), Some((1, '\u{ffff}')));
        let (line, message) = parse("<a>\n<b c=\"&#1;\"/></a>").unwrap_err();
        assert_eq!(line, 2);
        assert!(message.contains("U+0001"), "{message}");
    }
}

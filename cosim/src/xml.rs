//! A small element tree over quick-xml that remembers the line of every element, for SSP
//! files. Names are matched by their local part (`ssd:Component` is `Component`), so a file
//! that binds the SSP namespaces to other prefixes, or uses a default namespace, reads the
//! same.

use quick_xml::events::{BytesStart, Event};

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

/// 1-based line of byte offset `pos` in `text`.
pub fn line_of(text: &str, pos: usize) -> usize {
    let end = pos.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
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
        attributes.push((local(key), value));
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
    let mut reader = quick_xml::Reader::from_str(text);
    reader.config_mut().check_end_names = true;
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    loop {
        let start = reader.buffer_position() as usize;
        let event = reader.read_event().map_err(|e| {
            (
                line_of(text, reader.error_position() as usize),
                format!("malformed XML: {e}"),
            )
        })?;
        let line = line_of(text, start);
        let finished = match event {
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
            line_of(text, text.len()),
            format!(
                "malformed XML: the document ends inside <{}> opened on line {}",
                open.name, open.line
            ),
        ));
    }
    root.ok_or((1, "the document has no root element".into()))
}

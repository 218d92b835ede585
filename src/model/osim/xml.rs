//! Reading an OpenSim document's elements: children by tag, numbers and vectors from their
//! text, and errors that name the file, the line and the element.

use roxmltree::{Document, Node};

use crate::error::{capped, Error, Result};

/// An OpenSim document being read: its parsed XML and its file name for errors.
pub struct Doc<'a> {
    /// The XML.
    pub xml: &'a Document<'a>,
    /// The file, as errors name it.
    pub file: &'a str,
}

/// An element as an error names it: `<Tag name="…">`.
pub fn describe(node: Node) -> String {
    match node.attribute("name") {
        Some(name) => format!("<{} name=\"{}\">", node.tag_name().name(), name),
        None => format!("<{}>", node.tag_name().name()),
    }
}

/// Whether `node` is an element named `tag`.
pub fn is(node: &Node, tag: &str) -> bool {
    node.is_element() && node.tag_name().name() == tag
}

/// The element children of `node`.
pub fn elements<'a, 'i>(node: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children().filter(|c| c.is_element())
}

/// The first child element of `node` named `tag`.
pub fn child<'a, 'i>(node: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    node.children().find(|c| is(c, tag))
}

/// The elements of a set: the children of its `<objects>`.
pub fn objects<'a, 'i>(set: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    child(set, "objects").into_iter().flat_map(elements)
}

/// The element's `name` attribute, or "" when it has none.
pub fn name<'a>(node: Node<'a, '_>) -> &'a str {
    node.attribute("name").unwrap_or("")
}

impl Doc<'_> {
    /// An error at `node`.
    pub fn err(&self, node: Node, message: impl Into<String>) -> Error {
        let pos = self.xml.text_pos_at(node.range().start);
        Error::Osim {
            file: self.file.to_string(),
            line: pos.row,
            column: pos.col,
            element: describe(node),
            message: message.into(),
        }
    }

    /// The trimmed text of child `tag` of `node`, if it is there.
    pub fn text<'a>(&self, node: Node<'a, '_>, tag: &str) -> Option<&'a str> {
        child(node, tag).map(|c| c.text().unwrap_or("").trim())
    }

    /// The trimmed text of child `tag`, which must be there.
    pub fn required<'a>(&self, node: Node<'a, '_>, tag: &str) -> Result<&'a str> {
        self.text(node, tag).ok_or_else(|| self.err(node, format!("missing <{tag}>")))
    }

    /// The numbers in child `tag`'s text, each finite.
    pub fn numbers(&self, node: Node, tag: &str) -> Result<Option<Vec<f64>>> {
        let Some(c) = child(node, tag) else { return Ok(None) };
        let text = c.text().unwrap_or("");
        text.split_whitespace()
            .map(|w| match w.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(self.err(c, format!("\"{}\" is not a finite number", capped(&w, 40)))),
            })
            .collect::<Result<Vec<_>>>()
            .map(Some)
    }

    /// Child `tag` as exactly `n` numbers, if it is there.
    pub fn fixed<const N: usize>(&self, node: Node, tag: &str) -> Result<Option<[f64; N]>> {
        let Some(v) = self.numbers(node, tag)? else { return Ok(None) };
        let c = child(node, tag).unwrap_or(node);
        v.try_into().map(Some).map_err(|v: Vec<f64>| self.err(c, format!("{} numbers, {N} expected", v.len())))
    }

    /// Child `tag` as a 3-vector; `default` when it is not there.
    pub fn vec3(&self, node: Node, tag: &str, default: [f64; 3]) -> Result<[f64; 3]> {
        Ok(self.fixed::<3>(node, tag)?.unwrap_or(default))
    }

    /// Child `tag` as one number; `default` when it is not there.
    pub fn number(&self, node: Node, tag: &str, default: f64) -> Result<f64> {
        Ok(self.fixed::<1>(node, tag)?.map_or(default, |[v]| v))
    }

    /// Child `tag` as `true`/`false` (OpenSim also writes 1/0); `default` when it is not there.
    pub fn flag(&self, node: Node, tag: &str, default: bool) -> Result<bool> {
        match self.text(node, tag) {
            None => Ok(default),
            Some("true") | Some("1") => Ok(true),
            Some("false") | Some("0") => Ok(false),
            Some(other) => Err(self
                .err(child(node, tag).unwrap_or(node), format!("\"{}\": expected true or false", capped(&other, 40)))),
        }
    }
}

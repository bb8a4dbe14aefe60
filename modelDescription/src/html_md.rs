//! The HTML fragments of an FMU's [`Documentation`](crate::Documentation) as Markdown, so that
//! each sentence is written once (in the FMU crate) and both pages show it.
//!
//! Only the subset the FMU crates use is converted; anything else is an error, so a new tag
//! in a crate fails `lvfmu docs` instead of leaking into the page:
//!
//! | HTML | Markdown |
//! |---|---|
//! | `<p>…</p>`, text outside any block | a paragraph |
//! | `<div class="eq">…</div>` | an item of a list of equations |
//! | `<ul><li>…</li></ul>` | a list |
//! | `<b>` `<i>` | `**…**` `*…*` |
//! | `<code>` | `` `…` `` |
//! | `<sub>` `<sup>` | kept (GitHub renders them) |
//! | `&lt;` `&gt;` `&amp;` `&quot;` `&#39;` | the character, escaped for Markdown |

use crate::md_inline::{code, escape};
use std::fmt;

/// A construct [`html_to_markdown`] does not convert, with the byte offset where it starts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MarkupError {
    pub message: String,
    pub offset: usize,
}

impl MarkupError {
    fn at(offset: usize, message: impl Into<String>) -> MarkupError {
        MarkupError { message: message.into(), offset }
    }

    /// The same error, saying which fragment it is in.
    pub(crate) fn within(self, fragment: &str) -> MarkupError {
        MarkupError { message: format!("{fragment}: {}", self.message), offset: self.offset }
    }
}

impl fmt::Display for MarkupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} (at byte {})", self.message, self.offset)
    }
}

impl std::error::Error for MarkupError {}

/// A block of the output: list items follow each other on the next line, everything else is
/// separated by a blank line.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Block {
    Paragraph,
    Item,
}

#[derive(Default)]
struct Converter {
    out: Vec<(Block, String)>,
    /// The open block and its text.
    block: Option<(Block, &'static str)>,
    text: String,
    /// Open inline tags, innermost last.
    inline: Vec<&'static str>,
    /// Inside `<code>`: its raw text.
    code: Option<String>,
    in_list: bool,
}

impl Converter {
    fn flush(&mut self) {
        if let Some((kind, _)) = self.block.take() {
            let t = self.text.trim();
            if !t.is_empty() {
                // A paragraph starting like a heading, quote, rule or list would be one.
                let lead = if kind == Block::Paragraph && t.starts_with(['#', '>', '-', '+', '=']) { "\\" } else { "" };
                let item = if kind == Block::Item { "- " } else { "" };
                self.out.push((kind, format!("{item}{lead}{t}")));
            }
        }
        self.text.clear();
    }

    fn open_block(&mut self, at: usize, kind: Block, tag: &'static str) -> Result<(), MarkupError> {
        if let Some(open) = self.inline.last() {
            return Err(MarkupError::at(at, format!("<{tag}> inside <{open}>")));
        }
        match self.block {
            Some((_, "")) => self.flush(),
            Some((_, open)) => return Err(MarkupError::at(at, format!("<{tag}> inside <{open}>"))),
            None => {}
        }
        self.block = Some((kind, tag));
        Ok(())
    }

    fn close_block(&mut self, at: usize, tag: &str) -> Result<(), MarkupError> {
        if let Some(open) = self.inline.last() {
            return Err(MarkupError::at(at, format!("</{tag}> closes <{tag}> with <{open}> still open")));
        }
        match self.block {
            Some((_, open)) if open == tag => {
                self.flush();
                Ok(())
            }
            _ => Err(MarkupError::at(at, format!("</{tag}> without <{tag}>"))),
        }
    }

    fn text(&mut self, raw: &str, at: usize) -> Result<(), MarkupError> {
        let decoded = decode(raw, at)?.replace(['\n', '\r', '\t'], " ");
        if let Some(c) = self.code.as_mut() {
            c.push_str(&decoded);
            return Ok(());
        }
        if self.block.is_none() {
            if decoded.trim().is_empty() {
                return Ok(());
            }
            if self.in_list {
                return Err(MarkupError::at(at, "text in <ul> outside <li>"));
            }
            // Loose text: a paragraph of its own, until the next block.
            self.block = Some((Block::Paragraph, ""));
        }
        self.text.push_str(&escape(&decoded));
        Ok(())
    }

    fn tag(&mut self, body: &str, at: usize) -> Result<(), MarkupError> {
        let closing = body.starts_with('/');
        let body = body.trim_start_matches('/').trim_end_matches('/').trim();
        let (name, attrs) = body.split_once(char::is_whitespace).unwrap_or((body, ""));
        let attrs = attrs.trim();
        if self.code.is_some() && !(closing && name == "code") {
            return Err(MarkupError::at(at, format!("<{name}> inside <code>")));
        }
        let no_attrs = |name: &str| {
            if attrs.is_empty() {
                Ok(())
            } else {
                Err(MarkupError::at(at, format!("<{name}> with attributes `{attrs}`")))
            }
        };
        match (name, closing) {
            ("p", false) => no_attrs(name).and_then(|()| self.open_block(at, Block::Paragraph, "p")),
            ("div", false) if attrs == "class=\"eq\"" => self.open_block(at, Block::Item, "div"),
            ("div", false) => Err(MarkupError::at(at, format!("<div {attrs}> (only <div class=\"eq\">)"))),
            ("li", false) if self.in_list => no_attrs(name).and_then(|()| self.open_block(at, Block::Item, "li")),
            ("li", false) => Err(MarkupError::at(at, "<li> outside <ul>")),
            ("p" | "div" | "li", true) => self.close_block(at, name),
            ("ul", false) => {
                no_attrs(name)?;
                self.open_block(at, Block::Paragraph, "ul")?;
                self.block = None;
                self.in_list = true;
                Ok(())
            }
            ("ul", true) if self.in_list && self.block.is_none() => {
                self.in_list = false;
                Ok(())
            }
            ("ul", true) => Err(MarkupError::at(at, "</ul> without <ul>, or with an open block")),
            ("b" | "i" | "code" | "sub" | "sup", false) => {
                no_attrs(name)?;
                if self.block.is_none() {
                    self.block = Some((Block::Paragraph, ""));
                }
                let (tag, open): (&'static str, &str) = match name {
                    "b" => ("b", "**"),
                    "i" => ("i", "*"),
                    "sub" => ("sub", "<sub>"),
                    "sup" => ("sup", "<sup>"),
                    _ => ("code", ""),
                };
                if tag == "code" {
                    self.code = Some(String::new());
                }
                self.text.push_str(open);
                self.inline.push(tag);
                Ok(())
            }
            ("b" | "i" | "code" | "sub" | "sup", true) => {
                if self.inline.last() != Some(&name) {
                    return Err(MarkupError::at(at, format!("</{name}> does not close the innermost open tag")));
                }
                self.inline.pop();
                match name {
                    "b" => self.text.push_str("**"),
                    "i" => self.text.push('*'),
                    "sub" => self.text.push_str("</sub>"),
                    "sup" => self.text.push_str("</sup>"),
                    _ => {
                        let c = self.code.take().unwrap_or_default();
                        self.text.push_str(&code(&c));
                    }
                }
                Ok(())
            }
            _ => Err(MarkupError::at(
                at,
                format!("<{}{name}> is not converted to Markdown", if closing { "/" } else { "" }),
            )),
        }
    }

    fn finish(mut self, end: usize) -> Result<String, MarkupError> {
        if let Some(open) = self.inline.last() {
            return Err(MarkupError::at(end, format!("<{open}> not closed")));
        }
        match self.block {
            Some((_, "")) | None => self.flush(),
            Some((_, open)) => return Err(MarkupError::at(end, format!("<{open}> not closed"))),
        }
        if self.in_list {
            return Err(MarkupError::at(end, "<ul> not closed"));
        }
        let mut s = String::new();
        let mut last: Option<Block> = None;
        for (kind, text) in self.out {
            if let Some(l) = last {
                s.push_str(if l == Block::Item && kind == Block::Item { "\n" } else { "\n\n" });
            }
            s.push_str(&text);
            last = Some(kind);
        }
        Ok(s)
    }
}

/// Decodes the character references the fragments use.
fn decode(raw: &str, at: usize) -> Result<String, MarkupError> {
    let mut out = String::with_capacity(raw.len());
    let mut rest = raw;
    while let Some(i) = rest.find('&') {
        out.push_str(&rest[..i]);
        let tail = &rest[i..];
        let Some(end) = tail.find(';').filter(|&e| e <= 10) else {
            return Err(MarkupError::at(at + raw.len() - tail.len(), "a bare `&` (write &amp;)"));
        };
        let c = match &tail[1..end] {
            "lt" => '<',
            "gt" => '>',
            "amp" => '&',
            "quot" => '"',
            "#39" | "apos" => '\'',
            other => return Err(MarkupError::at(at + raw.len() - tail.len(), format!("unknown entity &{other};"))),
        };
        out.push(c);
        rest = &tail[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// Converts an HTML fragment of the subset in the [module documentation](self) to Markdown:
/// blocks separated by a blank line (consecutive list items by a line break), no trailing
/// newline.
pub fn html_to_markdown(html: &str) -> Result<String, MarkupError> {
    let mut c = Converter::default();
    let mut pos = 0;
    while pos < html.len() {
        let rest = &html[pos..];
        match rest.find('<') {
            Some(0) => {
                let Some(end) = rest.find('>') else {
                    return Err(MarkupError::at(pos, "`<` without `>` (write &lt;)"));
                };
                c.tag(&rest[1..end], pos)?;
                pos += end + 1;
            }
            Some(i) => {
                c.text(&rest[..i], pos)?;
                pos += i;
            }
            None => {
                c.text(rest, pos)?;
                pos = html.len();
            }
        }
    }
    c.finish(html.len())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn md(s: &str) -> String {
        html_to_markdown(s).unwrap()
    }

    #[test]
    fn paragraphs_inline_tags_and_entities() {
        assert_eq!(
            md("<p>The <b>plant</b> of <i>the</i> paper: <code>delta_c</code>, τa &lt; kd/kp &amp; x &gt; 0.</p><p>Two.</p>"),
            "The **plant** of *the* paper: `delta_c`, τa \\< kd/kp \\& x > 0.\n\nTwo."
        );
        assert_eq!(md("κ(y) = Σ<sub>i=1..10</sub> |y|<sup>i</sup>"), "κ(y) = Σ<sub>i=1..10</sub> \\|y\\|<sup>i</sup>");
    }

    #[test]
    fn equations_and_lists_are_lists() {
        assert_eq!(
            md("<p>With a:</p><div class=\"eq\">(1) U̇ = a</div><div class=\"eq\">(4) Θ̇ = Q</div>"),
            "With a:\n\n- (1) U̇ = a\n- (4) Θ̇ = Q"
        );
        assert_eq!(md("<ul><li>one</li>\n<li>two</li></ul><p>after</p>"), "- one\n- two\n\nafter");
    }

    #[test]
    fn markdown_characters_are_escaped_outside_code() {
        assert_eq!(md("<p>v*(z), theta_c, _x, [a] `b`</p>"), "v\\*(z), theta_c, \\_x, \\[a\\] \\`b\\`");
        assert_eq!(md("<p><code>a*b_c</code></p>"), "`a*b_c`");
        assert_eq!(md("<p>- not a list</p>"), "\\- not a list");
    }

    #[test]
    fn unknown_or_broken_markup_is_an_error() {
        for bad in [
            "<p>a <em>b</em></p>",
            "<div class=\"x\">a</div>",
            "<p>a <b>b</p>",
            "<p>a</b></p>",
            "<p><p>a</p></p>",
            "<p>a &nbsp; b</p>",
            "<p>a & b</p>",
            "<p>a",
            "<li>a</li>",
            "<p>a <code><b>b</b></code></p>",
        ] {
            assert!(html_to_markdown(bad).is_err(), "{bad}");
        }
        let e = html_to_markdown("<p>ok</p><table>").unwrap_err();
        assert_eq!(e.offset, 9);
        assert!(e.message.contains("<table>"), "{e}");
    }
}

//! Markdown inline text, written once for the Markdown page ([`crate::markdown`]) and the HTML
//! → Markdown conversion of the documentation fragments ([`crate::html_md`]): escaping and code
//! spans.

pub(crate) use escape_markdown as escape;

/// Escapes text for Markdown (GitHub's): the characters that would start emphasis, code, links,
/// HTML, math, strikethrough, table cells or references; `_` only where it is not inside a word
/// (`theta_c` stays as written).
pub fn escape_markdown(s: &str) -> String {
    let chars: Vec<char> = s.chars().collect();
    let mut o = String::with_capacity(s.len());
    for (i, &c) in chars.iter().enumerate() {
        let word = |j: Option<usize>| j.and_then(|j| chars.get(j)).is_some_and(|c| c.is_alphanumeric());
        let escaped = match c {
            '\\' | '`' | '*' | '[' | ']' | '<' | '|' | '$' | '~' | '&' => true,
            '_' => !(word(i.checked_sub(1)) && word(Some(i + 1))),
            _ => false,
        };
        if escaped {
            o.push('\\');
        }
        o.push(c);
    }
    o
}

/// A code span: `` `s` `` (a longer fence when `s` holds a backtick; `|` escaped, for tables).
pub(crate) fn code(s: &str) -> String {
    let s = s.replace('|', "\\|");
    if s.contains('`') {
        format!("`` {s} ``")
    } else {
        format!("`{s}`")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_keeps_words_and_escapes_markup() {
        assert_eq!(escape("theta_c |Δc| ≤ Δ̄, v*(z)"), "theta_c \\|Δc\\| ≤ Δ̄, v\\*(z)");
        assert_eq!(escape("_a b_"), "\\_a b\\_");
        assert_eq!(code("a|b"), "`a\\|b`");
        assert_eq!(code("a`b"), "`` a`b ``");
    }
}

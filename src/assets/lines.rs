//! The line rules OBJ and MTL files share: lines and comments, keywords, numbers and names.
//!
//! One rule for `#`: a line whose first character is `#` is a comment; in a statement of
//! numbers or indices a token starting with `#` ends it; a name (of a group, a material, a file)
//! runs to the end of the line, so `usemtl Material #25` names "Material #25", as 3ds Max writes
//! it and tobj reads it. Lines are bytes: a name that is not UTF-8 is read with U+FFFD in place
//! of what is not, and a warning says which byte.

use std::borrow::Cow;

/// A problem on one line: what is wrong and, where it points at one, the 1-based byte.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct LineError {
    pub message: String,
    pub byte: Option<usize>,
}

impl From<String> for LineError {
    fn from(message: String) -> Self {
        Self {
            message,
            byte: None,
        }
    }
}

impl From<&str> for LineError {
    fn from(message: &str) -> Self {
        message.to_string().into()
    }
}

/// The lines of `bytes` with their 1-based numbers, trimmed, with blank and comment lines left
/// out. `\r\n` endings are read like `\n`.
pub(super) fn lines(bytes: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    let (mut start, mut number) = (0, 0);
    // memchr finds line ends many bytes at a time: splitting byte by byte was a tenth of a load.
    std::iter::from_fn(move || {
        while start <= bytes.len() {
            let end = memchr::memchr(b'\n', &bytes[start..]).map_or(bytes.len(), |at| start + at);
            let content = bytes[start..end].trim_ascii();
            (start, number) = (end + 1, number + 1);
            if !content.is_empty() && content[0] != b'#' {
                return Some((number, content));
            }
        }
        None
    })
}

/// The first word of a trimmed line, and the rest, trimmed.
pub(super) fn split_keyword(line: &[u8]) -> (&[u8], &[u8]) {
    match line.iter().position(u8::is_ascii_whitespace) {
        Some(end) => (&line[..end], line[end..].trim_ascii_start()),
        None => (line, &[]),
    }
}

/// The tokens of a statement of numbers or indices, up to a `#` that starts a comment.
pub(super) fn tokens(rest: &[u8]) -> impl Iterator<Item = &[u8]> {
    rest.split(u8::is_ascii_whitespace)
        .filter(|t| !t.is_empty())
        .take_while(|t| t[0] != b'#')
}

/// A name that runs to the end of the line, as text. Bytes that are not UTF-8 (a Latin-1 é,
/// as older exporters write) are read as U+FFFD, as tobj's and Blender's readers read them, and
/// said in `not_utf8`, placed in `line` (the whole line).
pub(super) fn name<'a>(line: &'a [u8], rest: &'a [u8]) -> Name<'a> {
    match std::str::from_utf8(rest) {
        Ok(text) => Name {
            text: Cow::Borrowed(text),
            not_utf8: None,
        },
        Err(e) => {
            let offset = rest.as_ptr() as usize - line.as_ptr() as usize;
            let text = String::from_utf8_lossy(rest);
            let not_utf8 = LineError {
                message: format!(
                    "the name is not UTF-8 text (byte 0x{:02X}); read as '{text}'",
                    rest[e.valid_up_to()]
                ),
                byte: Some(offset + e.valid_up_to() + 1),
            };
            Name {
                text: Cow::Owned(text.into_owned()),
                not_utf8: Some(not_utf8),
            }
        }
    }
}

/// A name as [`name`] reads it.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Name<'a> {
    pub text: Cow<'a, str>,
    /// What was not UTF-8 in it, to warn of.
    pub not_utf8: Option<LineError>,
}

impl Name<'static> {
    /// A name that is text already.
    pub fn plain(text: &'static str) -> Self {
        Self {
            text: Cow::Borrowed(text),
            not_utf8: None,
        }
    }
}

/// Parses the first N numbers of a statement, which may carry more (`v x y z w`, vertex colours).
pub(super) fn numbers<const N: usize>(rest: &[u8], what: &str) -> Result<[f32; N], String> {
    leading_numbers(&mut tokens(rest), what)
}

/// The first N numbers of `tokens`, which are left at the token after them.
fn leading_numbers<'a, const N: usize>(
    tokens: &mut impl Iterator<Item = &'a [u8]>,
    what: &str,
) -> Result<[f32; N], String> {
    let mut values = [0.0; N];
    for (i, value) in values.iter_mut().enumerate() {
        let token = tokens
            .next()
            .ok_or_else(|| format!("{what} needs {N} numbers, found {i}"))?;
        *value = component(token, what)?;
    }
    Ok(values)
}

/// One number of a statement, or an error naming the token that is not one.
pub(super) fn component(token: &[u8], what: &str) -> Result<f32, String> {
    number(token).ok_or_else(|| {
        format!(
            "{what} component '{}' is not a number",
            String::from_utf8_lossy(token)
        )
    })
}

/// Like [`numbers`], and refuses NaN and infinity, written so or too large for an f32.
pub(super) fn floats<const N: usize>(rest: &[u8], what: &str) -> Result<[f32; N], String> {
    floats_then_tokens(rest, what).map(|(values, _)| values)
}

/// Like [`floats`], with the tokens after the N numbers: what follows them is read on from
/// where they end, not tokenised again from the start of the line.
pub(super) fn floats_then_tokens<'a, const N: usize>(
    rest: &'a [u8],
    what: &str,
) -> Result<([f32; N], impl Iterator<Item = &'a [u8]>), String> {
    let mut after = tokens(rest);
    let values = leading_numbers::<N>(&mut after, what)?;
    let Some(bad) = values.iter().position(|v| !v.is_finite()) else {
        return Ok((values, after));
    };
    let token = String::from_utf8_lossy(tokens(rest).nth(bad).unwrap_or_default());
    let written = values[bad].is_nan() || token.to_ascii_lowercase().contains("inf");
    Err(if written {
        format!("{what} component {token} is not finite")
    } else {
        format!("{what} component {token} is beyond the range of a 32-bit float (about ±3.4e38)")
    })
}

/// One decimal number, as Rust's `f32` parser reads it (so `1e5`, `.5`, `-0`, `inf`, `nan`),
/// and rounded as it rounds.
pub(super) fn number(token: &[u8]) -> Option<f32> {
    fast_float2::parse(token).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_and_blank_lines_are_skipped_with_line_numbers_kept() {
        let read: Vec<_> = lines(b"# head\r\n\nv 0 0 0 # tail\r\n  \ng a\n").collect();
        assert_eq!(read, [(3, &b"v 0 0 0 # tail"[..]), (5, &b"g a"[..])]);
    }

    #[test]
    fn numbers_read_as_the_standard_parser_reads_them() {
        let agree = |text: &str| {
            let standard: Option<f32> = text.parse().ok();
            let ours = number(text.as_bytes());
            assert_eq!(
                ours.map(f32::to_bits),
                standard.map(f32::to_bits),
                "{text:?}: {ours:?}, the standard parser {standard:?}"
            );
        };
        let edges = [
            "1",
            "-0",
            "+1.5",
            ".5",
            "5.",
            "1e5",
            "1E-5",
            "1e",
            "e5",
            ".",
            "",
            "-",
            "+",
            "inf",
            "-inf",
            "INF",
            "infinity",
            "++1",
            "1.5.2",
            "0x10",
            "1_000",
            " 1",
            "1e400",
            "1e-50",
            "0.1000000000000000055511151231257827",
            "3.4028236e38",
            "1.17549435e-38",
        ];
        for text in edges {
            agree(text);
        }
        // NaN has many bit patterns: both must read one.
        assert!(number(b"nan").is_some_and(f32::is_nan));
        let alphabet = b"0123456789.eE+-";
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        for _ in 0..200_000 {
            let text: String = (0..=state % 14)
                .map(|_| {
                    state = state
                        .wrapping_mul(6_364_136_223_846_793_005)
                        .wrapping_add(1);
                    char::from(alphabet[(state >> 33) as usize % alphabet.len()])
                })
                .collect();
            agree(&text);
        }
    }

    #[test]
    fn a_name_that_is_not_utf8_is_read_lossily_and_names_its_byte() {
        let line = b"usemtl caf\xE9 au lait";
        let read = name(line, &line[7..]);
        assert_eq!(read.text, "caf\u{FFFD} au lait");
        let warning = read.not_utf8.expect("a warning");
        assert_eq!(warning.byte, Some(11));
        assert_eq!(
            warning.message,
            "the name is not UTF-8 text (byte 0xE9); read as 'caf\u{FFFD} au lait'"
        );
        assert_eq!(name(line, &line[7..10]).not_utf8, None);
    }
}

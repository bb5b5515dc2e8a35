//! What phong writes to a terminal: every line it prints or logs goes through here, so text
//! from files (paths, part and material names, a quoted line) can never drive the terminal or
//! split one message into two.
//!
//! Owns the escaping and the writes to stdout and stderr; what a line says is the caller's.

use std::borrow::Cow;
use std::fmt::Write as _;

/// `text` with every character a terminal would act on shown as an escape, the way `git`
/// quotes paths: C0 controls (a newline too: one message stays one line), DEL, C1 controls,
/// the bidirectional overrides and isolates that reorder what is shown, and the line and
/// paragraph separators. `\n`, `\r`, `\t` and `\e` are written so; the rest as `\u{..}`.
/// Text with none of them is returned as it is.
pub fn visible(text: &str) -> Cow<'_, str> {
    if !text.chars().any(acts_on_terminal) {
        return Cow::Borrowed(text);
    }
    let mut shown = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        match c {
            '\n' => shown.push_str("\\n"),
            '\r' => shown.push_str("\\r"),
            '\t' => shown.push_str("\\t"),
            '\u{1b}' => shown.push_str("\\e"),
            c if acts_on_terminal(c) => {
                let _ = write!(shown, "\\u{{{:x}}}", u32::from(c));
            }
            c => shown.push(c),
        }
    }
    Cow::Owned(shown)
}

fn acts_on_terminal(c: char) -> bool {
    c.is_control()
        || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' | '\u{2028}' | '\u{2029}')
}

/// One message on stdout, as one line.
pub fn print(message: &str) {
    write_lines(&mut std::io::stdout().lock(), [message]);
}

/// One message on stderr, as one line.
pub fn eprint(message: &str) {
    write_lines(&mut std::io::stderr().lock(), [message]);
}

/// Messages on stderr, one line each.
pub fn eprint_each<'a>(messages: impl IntoIterator<Item = &'a str>) {
    write_lines(&mut std::io::stderr().lock(), messages);
}

/// A text of several lines phong laid out itself (a table, a report), on stdout: its line
/// breaks are kept and each line is made [`visible`]. Names from files inside it must be made
/// visible where the text is laid out, or one holding a newline would start a line of its own.
pub fn print_text(text: &str) {
    write_lines(&mut std::io::stdout().lock(), text.lines());
}

/// A reader that has gone (`phong materials | head`) is no error of phong's: lines are written
/// while the stream takes them, and never panic as `println!` would.
fn write_lines<'a>(out: &mut impl std::io::Write, lines: impl IntoIterator<Item = &'a str>) {
    for line in lines {
        if writeln!(out, "{}", visible(line)).is_err() {
            return;
        }
    }
    let _ = out.flush();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_text_is_borrowed_as_it_is() {
        assert!(matches!(
            visible("a/b c.obj: 'Gold' ü → ok"),
            Cow::Borrowed("a/b c.obj: 'Gold' ü → ok")
        ));
    }

    #[test]
    fn every_kind_of_control_is_escaped() {
        assert_eq!(visible("\u{1b}]0;pwned\u{7}x"), "\\e]0;pwned\\u{7}x");
        assert_eq!(visible("a\nb\r\tc\0"), "a\\nb\\r\\tc\\u{0}");
        assert_eq!(visible("del\u{7f} csi\u{9b}"), "del\\u{7f} csi\\u{9b}");
        assert_eq!(
            visible("\u{202e}gpj.exe\u{2066}x\u{2069}\u{2028}"),
            "\\u{202e}gpj.exe\\u{2066}x\\u{2069}\\u{2028}"
        );
    }

    #[test]
    fn lines_written_hold_no_control_byte_but_their_breaks() {
        let mut out = Vec::new();
        write_lines(&mut out, "one\u{1b}[2J\ntwo\u{0}".lines());
        assert_eq!(out, b"one\\e[2J\ntwo\\u{0}\n");
    }
}

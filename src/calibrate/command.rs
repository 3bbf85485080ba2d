//! Splitting an `analysis_drivers` string into a program and its arguments, exactly as Dakota
//! 6.24 does (docs/dakota-protocol.md §1: no shell; quotes group words; `$VAR` and `>` are plain text).
//!
//! Dakota's `WorkdirHelper::tokenize_driver` uses `boost::escaped_list_separator` with escape
//! character `\`, separators space and tab, and quote characters `"` and `'`:
//! * outside quotes, every separator ends a token, so two consecutive blanks give an **empty
//!   argument** and a leading or trailing blank gives an empty first or last token (observed:
//!   `'python3  drv.py'` made Python run `''`);
//! * either quote character toggles quoting (they do not nest: `"it's"` ends the quoted part at
//!   `'`), and the quote characters themselves are removed;
//! * `\n` is a newline, `\\`, `\"`, `\'`, `\ ` and `\<tab>` are the literal character, any other
//!   escape is an error, and so is a trailing `\`;
//! * an unterminated quote simply runs to the end of the string.

use thiserror::Error;

/// Why a driver string cannot be split (boost's `escaped_list_error` messages).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CommandError {
    /// A `\` followed by a character that is not `n`, a quote, a separator or `\`.
    #[error("unknown escape sequence `\\{0}` (allowed: \\n, \\\\, \\\", \\', backslash-space, backslash-tab)")]
    UnknownEscape(char),
    /// The string ends with a lone `\`.
    #[error("the driver string cannot end with an escape character `\\`")]
    TrailingEscape,
    /// No program name (empty string, or a leading blank that makes the first word empty).
    #[error("empty analysis driver program name (a leading blank or an empty string)")]
    EmptyProgram,
}

/// Split a driver string into words by Dakota's rules (module docs). The first word is the
/// program; an empty first word is [`CommandError::EmptyProgram`] (Dakota: "Empty
/// analysis_driver string").
pub fn split_driver(text: &str) -> Result<Vec<String>, CommandError> {
    let mut words = Vec::new();
    let mut chars = text.chars();
    if text.is_empty() {
        return Err(CommandError::EmptyProgram);
    }
    let mut current = String::new();
    let mut in_quote = false;
    while let Some(c) = chars.next() {
        match c {
            '\\' => match chars.next() {
                None => return Err(CommandError::TrailingEscape),
                Some('n') => current.push('\n'),
                Some(e @ ('"' | '\'' | ' ' | '\t' | '\\')) => current.push(e),
                Some(other) => return Err(CommandError::UnknownEscape(other)),
            },
            ' ' | '\t' if !in_quote => {
                words.push(std::mem::take(&mut current));
            }
            '"' | '\'' => in_quote = !in_quote,
            other => current.push(other),
        }
    }
    // The field after the last separator (empty when the string ends with a blank).
    words.push(current);
    match words.first() {
        Some(p) if !p.is_empty() => Ok(words),
        _ => Err(CommandError::EmptyProgram),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    /// docs/dakota-protocol.md §1, p20: the driver received exactly these words (before the two file names).
    #[test]
    fn observed_p20_words() {
        let w = split_driver(r#"capture.py --flag "a b" $HOME > redir.txt"#).unwrap();
        assert_eq!(
            w,
            s(&["capture.py", "--flag", "a b", "$HOME", ">", "redir.txt"])
        );
    }

    /// Observed with Dakota 6.24 (`'python3  drv.py'`): Python was started with an empty
    /// script argument, i.e. two blanks give an empty word.
    #[test]
    fn double_blank_gives_an_empty_word() {
        assert_eq!(
            split_driver("python3  drv.py").unwrap(),
            s(&["python3", "", "drv.py"])
        );
        assert_eq!(split_driver("a ").unwrap(), s(&["a", ""]));
        assert_eq!(split_driver(" a"), Err(CommandError::EmptyProgram));
        assert_eq!(split_driver(""), Err(CommandError::EmptyProgram));
    }

    #[test]
    fn quotes_escapes_and_tabs() {
        // boost toggles on any quote character: `"e'f"` is e, (quote off) f, (quote on) → ef
        assert_eq!(
            split_driver("a\t'b c'd \"e'f\"").unwrap(),
            s(&["a", "b cd", "ef"])
        );
        // quote characters do not nest: ' inside "..." toggles too
        assert_eq!(split_driver(r#"a "x'y z"#).unwrap(), s(&["a", "xy", "z"]));
        assert_eq!(
            split_driver(r"a b\ c \\ \n\'").unwrap(),
            s(&["a", "b c", "\\", "\n'"])
        );
        assert_eq!(split_driver(r"a \x"), Err(CommandError::UnknownEscape('x')));
        assert_eq!(split_driver("a \\"), Err(CommandError::TrailingEscape));
        assert_eq!(
            split_driver("a 'open quote").unwrap(),
            s(&["a", "open quote"])
        );
    }
}

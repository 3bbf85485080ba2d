//! Tokenizer for Dakota input decks.
//!
//! Lexical rules (Dakota reference manual, "Input File Formatting" and
//! "Input Spec Summary"):
//! - `#` starts a comment that runs to the end of the line (outside quotes);
//! - whitespace, `,` and `=` only separate tokens (`=` is optional between a
//!   keyword and its value, list items may be separated by commas);
//! - strings are enclosed in `'...'` or `"..."`; a string may contain the
//!   other quote character but not a newline; typographic quotes (`’`, `“`)
//!   are rejected with a message because they are not delimiters;
//! - a backslash at the end of a line (optionally followed by blanks or a
//!   comment) is the pre-4.1 line continuation; it is accepted and ignored;
//! - `*` and `:` are returned as separate tokens so that the list
//!   abbreviations `N*value` and `L:S:U` can be expanded by the parser.

use super::error::{DeckError, DeckErrorKind};

/// Kind of a token.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TokenKind {
    /// An unquoted word: a keyword or a number.
    Word,
    /// The contents of a quoted string (quotes removed).
    Quoted,
    /// `*` (repetition in `N*value`).
    Star,
    /// `:` (sequence in `L:S:U`).
    Colon,
}

/// One token with the 1-based line it starts on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Token {
    /// 1-based line number.
    pub line: usize,
    /// Kind of token.
    pub kind: TokenKind,
    /// Text (for `Quoted`, without the quotes).
    pub text: String,
}

const TYPOGRAPHIC_QUOTES: [char; 6] = [
    '\u{2018}', '\u{2019}', '\u{201A}', '\u{201C}', '\u{201D}', '\u{201E}',
];

/// Split deck text into tokens, each carrying its line number.
pub fn tokenize(text: &str) -> Result<Vec<Token>, DeckError> {
    let mut tokens = Vec::new();
    let mut line = 1usize;
    let mut word = String::new();
    let mut word_line = 1usize;
    let mut chars = text.chars().peekable();

    fn flush(tokens: &mut Vec<Token>, word: &mut String, line: usize) {
        if !word.is_empty() {
            tokens.push(Token {
                line,
                kind: TokenKind::Word,
                text: std::mem::take(word),
            });
        }
    }

    while let Some(c) = chars.next() {
        match c {
            '\n' => {
                flush(&mut tokens, &mut word, word_line);
                line += 1;
            }
            '#' => {
                flush(&mut tokens, &mut word, word_line);
                while let Some(&n) = chars.peek() {
                    if n == '\n' {
                        break;
                    }
                    chars.next();
                }
            }
            '\'' | '"' => {
                flush(&mut tokens, &mut word, word_line);
                let mut s = String::new();
                let mut closed = false;
                for n in chars.by_ref() {
                    if n == c {
                        closed = true;
                        break;
                    }
                    if n == '\n' {
                        break;
                    }
                    s.push(n);
                }
                if !closed {
                    let shown: String = s.chars().take(40).collect();
                    return Err(DeckError::new(
                        DeckErrorKind::Syntax,
                        line,
                        format!("{c}{shown}"),
                        format!("unterminated string: a string opened with {c} must be closed with {c} on the same line"),
                    ));
                }
                tokens.push(Token {
                    line,
                    kind: TokenKind::Quoted,
                    text: s,
                });
            }
            q if TYPOGRAPHIC_QUOTES.contains(&q) => {
                return Err(DeckError::new(
                    DeckErrorKind::Syntax,
                    line,
                    q.to_string(),
                    "typographic quotes are not string delimiters; use ' or \"",
                ));
            }
            '\\' => {
                // Continuation if only blanks or a comment follow on this line.
                let mut look = chars.clone();
                let mut continuation = true;
                while let Some(&n) = look.peek() {
                    if n == '\n' || n == '#' {
                        break;
                    }
                    if n == ' ' || n == '\t' || n == '\r' {
                        look.next();
                        continue;
                    }
                    continuation = false;
                    break;
                }
                if continuation {
                    flush(&mut tokens, &mut word, word_line);
                } else {
                    if word.is_empty() {
                        word_line = line;
                    }
                    word.push(c);
                }
            }
            '*' | ':' => {
                flush(&mut tokens, &mut word, word_line);
                tokens.push(Token {
                    line,
                    kind: if c == '*' {
                        TokenKind::Star
                    } else {
                        TokenKind::Colon
                    },
                    text: c.to_string(),
                });
            }
            ',' | '=' => flush(&mut tokens, &mut word, word_line),
            w if w.is_whitespace() => flush(&mut tokens, &mut word, word_line),
            other => {
                if word.is_empty() {
                    word_line = line;
                }
                word.push(other);
            }
        }
    }
    flush(&mut tokens, &mut word, word_line);
    Ok(tokens)
}

//! A small, strict JSON reader (RFC 8259) with **correctly rounded** numbers.
//!
//! serde_json's default number parser may be off by one ulp (its exact mode
//! needs the `float_roundtrip` feature), but Dakota's JSON parameters files
//! carry shortest round-trip doubles (docs/dakota-protocol.md §2.3) that must be read back
//! bit for bit.  This reader keeps each number's text and converts it with
//! Rust's correctly rounded `str::parse::<f64>`.  Objects keep their key order;
//! a repeated key resolves to its last value.  Nesting is limited to 128
//! levels so hostile input cannot exhaust the stack.

/// A parsed JSON value.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum JValue {
    Null,
    Bool(bool),
    Number(JNumber),
    String(String),
    Array(Vec<JValue>),
    Object(Vec<(String, JValue)>),
}

/// A JSON number: its correctly rounded double, and its integer value when
/// the literal has no fraction or exponent and fits an `i64`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct JNumber {
    pub f: f64,
    pub int: Option<i64>,
}

/// A syntax error with its 1-based position.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct JsonError {
    pub line: usize,
    pub column: usize,
    pub message: String,
}

impl JValue {
    /// Member `key` of an object (the last one if repeated).
    pub(crate) fn get(&self, key: &str) -> Option<&JValue> {
        match self {
            Self::Object(members) => members.iter().rev().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }
    pub(crate) fn is_object(&self) -> bool {
        matches!(self, Self::Object(_))
    }
    pub(crate) fn as_str(&self) -> Option<&str> {
        match self {
            Self::String(s) => Some(s),
            _ => None,
        }
    }
    pub(crate) fn as_array(&self) -> Option<&[JValue]> {
        match self {
            Self::Array(a) => Some(a),
            _ => None,
        }
    }
    pub(crate) fn as_bool(&self) -> Option<bool> {
        match self {
            Self::Bool(b) => Some(*b),
            _ => None,
        }
    }
    /// A non-negative integer literal.
    pub(crate) fn as_u64(&self) -> Option<u64> {
        match self {
            Self::Number(JNumber { int: Some(i), .. }) => u64::try_from(*i).ok(),
            _ => None,
        }
    }
}

const MAX_DEPTH: usize = 128;

struct Parser<'a> {
    b: &'a [u8],
    pos: usize,
    depth: usize,
}

/// Parses a complete JSON text.
pub(crate) fn parse(text: &str) -> Result<JValue, JsonError> {
    let mut p = Parser {
        b: text.as_bytes(),
        pos: 0,
        depth: 0,
    };
    p.ws();
    let v = p.value()?;
    p.ws();
    if p.pos < p.b.len() {
        return Err(p.err("trailing characters after the JSON value"));
    }
    Ok(v)
}

impl<'a> Parser<'a> {
    fn err(&self, message: &str) -> JsonError {
        let upto = self.b.get(..self.pos.min(self.b.len())).unwrap_or(&[]);
        let line = upto.iter().filter(|&&c| c == b'\n').count() + 1;
        let line_start = upto.iter().rposition(|&c| c == b'\n').map_or(0, |i| i + 1);
        let column = String::from_utf8_lossy(upto.get(line_start..).unwrap_or(&[]))
            .chars()
            .count()
            + 1;
        JsonError {
            line,
            column,
            message: message.to_string(),
        }
    }

    fn peek(&self) -> Option<u8> {
        self.b.get(self.pos).copied()
    }

    fn ws(&mut self) {
        while matches!(self.peek(), Some(b' ' | b'\t' | b'\n' | b'\r')) {
            self.pos += 1;
        }
    }

    fn literal(&mut self, word: &[u8], v: JValue) -> Result<JValue, JsonError> {
        if self.b.get(self.pos..self.pos + word.len()) == Some(word) {
            self.pos += word.len();
            Ok(v)
        } else {
            Err(self.err("invalid literal"))
        }
    }

    fn value(&mut self) -> Result<JValue, JsonError> {
        match self.peek() {
            None => Err(self.err("unexpected end of input, expected a value")),
            Some(b'{') => self.object(),
            Some(b'[') => self.array(),
            Some(b'"') => Ok(JValue::String(self.string()?)),
            Some(b't') => self.literal(b"true", JValue::Bool(true)),
            Some(b'f') => self.literal(b"false", JValue::Bool(false)),
            Some(b'n') => self.literal(b"null", JValue::Null),
            Some(b'-' | b'0'..=b'9') => self.number(),
            Some(_) => Err(self.err("invalid literal, expected a value")),
        }
    }

    fn enter(&mut self) -> Result<(), JsonError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            Err(self.err("nesting deeper than 128 levels"))
        } else {
            Ok(())
        }
    }

    fn object(&mut self) -> Result<JValue, JsonError> {
        self.enter()?;
        self.pos += 1; // '{'
        let mut members = Vec::new();
        self.ws();
        if self.peek() == Some(b'}') {
            self.pos += 1;
            self.depth -= 1;
            return Ok(JValue::Object(members));
        }
        loop {
            self.ws();
            if self.peek() != Some(b'"') {
                return Err(self.err("expected a string key"));
            }
            let key = self.string()?;
            self.ws();
            if self.peek() != Some(b':') {
                return Err(self.err("expected ':' after an object key"));
            }
            self.pos += 1;
            self.ws();
            let v = self.value()?;
            members.push((key, v));
            self.ws();
            match self.peek() {
                Some(b',') => self.pos += 1,
                Some(b'}') => {
                    self.pos += 1;
                    self.depth -= 1;
                    return Ok(JValue::Object(members));
                }
                _ => return Err(self.err("expected ',' or '}' in an object")),
            }
        }
    }

    fn array(&mut self) -> Result<JValue, JsonError> {
        self.enter()?;
        self.pos += 1; // '['
        let mut items = Vec::new();
        self.ws();
        if self.peek() == Some(b']') {
            self.pos += 1;
            self.depth -= 1;
            return Ok(JValue::Array(items));
        }
        loop {
            self.ws();
            items.push(self.value()?);
            self.ws();
            match self.peek() {
                Some(b',') => self.pos += 1,
                Some(b']') => {
                    self.pos += 1;
                    self.depth -= 1;
                    return Ok(JValue::Array(items));
                }
                _ => return Err(self.err("expected ',' or ']' in an array")),
            }
        }
    }

    fn hex4(&mut self) -> Result<u32, JsonError> {
        let digits = self
            .b
            .get(self.pos..self.pos + 4)
            .ok_or_else(|| self.err("truncated \\u escape"))?;
        let mut v = 0u32;
        for &d in digits {
            let d = (d as char)
                .to_digit(16)
                .ok_or_else(|| self.err("invalid \\u escape"))?;
            v = v * 16 + d;
        }
        self.pos += 4;
        Ok(v)
    }

    fn string(&mut self) -> Result<String, JsonError> {
        self.pos += 1; // opening quote
        let mut out: Vec<u8> = Vec::new();
        loop {
            let Some(c) = self.peek() else {
                return Err(self.err("unterminated string"));
            };
            self.pos += 1;
            match c {
                b'"' => break,
                b'\\' => {
                    let Some(e) = self.peek() else {
                        return Err(self.err("unterminated escape"));
                    };
                    self.pos += 1;
                    match e {
                        b'"' => out.push(b'"'),
                        b'\\' => out.push(b'\\'),
                        b'/' => out.push(b'/'),
                        b'b' => out.push(0x08),
                        b'f' => out.push(0x0C),
                        b'n' => out.push(b'\n'),
                        b'r' => out.push(b'\r'),
                        b't' => out.push(b'\t'),
                        b'u' => {
                            let hi = self.hex4()?;
                            let code = if (0xD800..0xDC00).contains(&hi) {
                                if self.b.get(self.pos..self.pos + 2) != Some(b"\\u") {
                                    return Err(self.err("unpaired surrogate in \\u escape"));
                                }
                                self.pos += 2;
                                let lo = self.hex4()?;
                                if !(0xDC00..0xE000).contains(&lo) {
                                    return Err(self.err("unpaired surrogate in \\u escape"));
                                }
                                0x10000 + ((hi - 0xD800) << 10) + (lo - 0xDC00)
                            } else {
                                hi
                            };
                            let ch = char::from_u32(code)
                                .ok_or_else(|| self.err("invalid code point in \\u escape"))?;
                            let mut buf = [0u8; 4];
                            out.extend_from_slice(ch.encode_utf8(&mut buf).as_bytes());
                        }
                        _ => return Err(self.err("invalid escape")),
                    }
                }
                c if c < 0x20 => return Err(self.err("control character in string")),
                c => out.push(c),
            }
        }
        // Input is UTF-8 and escapes encode whole characters.
        String::from_utf8(out).map_err(|_| self.err("invalid UTF-8 in string"))
    }

    fn digits(&mut self) -> usize {
        let start = self.pos;
        while matches!(self.peek(), Some(b'0'..=b'9')) {
            self.pos += 1;
        }
        self.pos - start
    }

    fn number(&mut self) -> Result<JValue, JsonError> {
        let start = self.pos;
        if self.peek() == Some(b'-') {
            self.pos += 1;
        }
        match self.peek() {
            Some(b'0') => self.pos += 1,
            Some(b'1'..=b'9') => {
                self.digits();
            }
            _ => return Err(self.err("invalid number")),
        }
        let mut integral = true;
        if self.peek() == Some(b'.') {
            integral = false;
            self.pos += 1;
            if self.digits() == 0 {
                return Err(self.err("invalid number: digits expected after '.'"));
            }
        }
        if matches!(self.peek(), Some(b'e' | b'E')) {
            integral = false;
            self.pos += 1;
            if matches!(self.peek(), Some(b'+' | b'-')) {
                self.pos += 1;
            }
            if self.digits() == 0 {
                return Err(self.err("invalid number: digits expected in the exponent"));
            }
        }
        let text = std::str::from_utf8(self.b.get(start..self.pos).unwrap_or(&[]))
            .map_err(|_| self.err("invalid number"))?;
        let f: f64 = text.parse().map_err(|_| self.err("invalid number"))?;
        if f.is_infinite() {
            return Err(self.err("number out of range"));
        }
        let int = if integral {
            text.parse::<i64>().ok()
        } else {
            None
        };
        Ok(JValue::Number(JNumber { f, int }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_correctly_rounded() {
        // Values where a fast, inexact parser is off by one ulp (found by the
        // round-trip property test with serde_json's default parser).
        for x in [
            3.6869610003768213e-208_f64,
            -1.5171208377926533e181,
            -7.314327560979082e22,
        ] {
            let text = format!("{x:?}");
            match parse(&text).unwrap() {
                JValue::Number(n) => assert_eq!(n.f.to_bits(), x.to_bits(), "{text}"),
                other => panic!("{other:?}"),
            }
        }
        assert_eq!(
            parse("-0").unwrap(),
            JValue::Number(JNumber {
                f: -0.0,
                int: Some(0)
            })
        );
        assert_eq!(
            parse("12345678901234567890").unwrap(),
            JValue::Number(JNumber {
                f: 12345678901234567890.0,
                int: None
            })
        );
    }

    #[test]
    fn strings_objects_and_errors() {
        let v = parse(
            r#"{"a": "x\"q", "b": "a/b\\c", "u": "\u00fc\ud83d\ude00", "a": [1, 2.5, true, null]}"#,
        )
        .unwrap();
        assert_eq!(v.get("b").and_then(JValue::as_str), Some("a/b\\c"));
        assert_eq!(v.get("u").and_then(JValue::as_str), Some("ü😀"));
        assert_eq!(
            v.get("a").and_then(JValue::as_array).map(<[_]>::len),
            Some(4)
        );
        for (bad, line, column) in [
            ("{\"a\": NaN}", 1, 7),
            ("1.5 r", 1, 5),
            ("[1,\n 2,]", 2, 4),
            ("01", 1, 2),
            ("\"abc", 1, 5),
            ("1e999", 1, 6),
            ("", 1, 1),
        ] {
            let e = parse(bad).unwrap_err();
            assert_eq!((e.line, e.column), (line, column), "{bad}: {}", e.message);
        }
        let deep = "[".repeat(200);
        assert!(parse(&deep).unwrap_err().message.contains("nesting"));
    }
}

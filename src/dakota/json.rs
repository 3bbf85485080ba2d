//! JSON texts (parameters files §2.3, results files §3.3 of docs/dakota-protocol.md) parsed by
//! serde_json, whose `float_roundtrip` feature reads every number correctly rounded: Dakota's
//! shortest round-trip doubles come back bit for bit. A repeated key resolves to its last
//! value; nesting deeper than 128 levels is refused (serde_json's recursion limit).
//!
//! serde_json's `preserve_order` is not enabled: no reader here depends on key order (results
//! are looked up by label, a parameters file's lists are arrays), and it would reorder the keys
//! of every JSON file mlsm writes from a `serde_json::Value` (`run.json`, `calibrate --json`),
//! which are sorted today. One literal reads differently from the hand-written reader this
//! replaced: `-0` is the real −0.0 (serde_json), not the integer 0; Dakota writes integer
//! variables without a sign on zero.

use serde_json::Value;

/// A syntax error with its 1-based position.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct JsonError {
    pub line: usize,
    pub column: usize,
    pub message: String,
}

/// Parses a complete JSON text.
pub(crate) fn parse(text: &str) -> Result<Value, JsonError> {
    serde_json::from_str(text).map_err(|e| {
        let full = e.to_string();
        // serde_json appends " at line L column C"; the position is kept apart.
        let message = match full.rsplit_once(" at line ") {
            Some((m, _)) => m.to_string(),
            None => full,
        };
        JsonError {
            line: e.line().max(1),
            // serde_json counts the column of an error at the very start (or of an empty
            // text) as 0.
            column: e.column().max(1),
            message,
        }
    })
}

/// A non-negative integer literal (`-0`, `1.0` and `1e0` are not).
pub(crate) fn as_count(v: &Value) -> Option<u64> {
    v.as_i64().and_then(|i| u64::try_from(i).ok())
}

/// A number's integer value when its literal is an integer that fits an `i64`, else its double
/// (an integer literal is an integer variable, anything else a real: §2.3).
pub(crate) enum JsonNumber {
    Integer(i64),
    Real(f64),
}

pub(crate) fn number(n: &serde_json::Number) -> JsonNumber {
    match (n.as_i64(), n.as_f64()) {
        (Some(i), _) => JsonNumber::Integer(i),
        (None, Some(x)) => JsonNumber::Real(x),
        // Only with serde_json's `arbitrary_precision`, which this crate does not enable.
        (None, None) => JsonNumber::Real(f64::NAN),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values where a fast, inexact parser is off by one ulp (found by the round-trip property
    /// test with serde_json's default parser): `float_roundtrip` reads them exactly.
    #[test]
    fn numbers_are_correctly_rounded() {
        for x in [
            3.6869610003768213e-208_f64,
            -1.5171208377926533e181,
            -7.314327560979082e22,
        ] {
            let text = format!("{x:?}");
            let v = parse(&text).unwrap();
            assert_eq!(v.as_f64().map(f64::to_bits), Some(x.to_bits()), "{text}");
        }
        // Beyond i64: a real.
        let v = parse("12345678901234567890").unwrap();
        match v {
            Value::Number(n) => match number(&n) {
                JsonNumber::Real(x) => assert_eq!(x, 12345678901234567890.0),
                JsonNumber::Integer(i) => panic!("{i}"),
            },
            other => panic!("{other:?}"),
        }
        // `-0`: serde_json reads the real −0.0 (the module docs).
        match parse("-0").unwrap() {
            Value::Number(n) => match number(&n) {
                JsonNumber::Real(x) => assert!(x == 0.0 && x.is_sign_negative(), "{x}"),
                JsonNumber::Integer(i) => panic!("-0 read as the integer {i}"),
            },
            other => panic!("{other:?}"),
        }
        assert_eq!(parse("7").ok().as_ref().and_then(as_count), Some(7));
        assert_eq!(parse("7.0").ok().as_ref().and_then(as_count), None);
        assert_eq!(parse("-1").ok().as_ref().and_then(as_count), None);
    }

    #[test]
    fn strings_objects_and_errors() {
        let v = parse(
            r#"{"a": "x\"q", "b": "a/b\\c", "u": "\u00fc\ud83d\ude00", "a": [1, 2.5, true, null]}"#,
        )
        .unwrap();
        assert_eq!(v.get("b").and_then(Value::as_str), Some("a/b\\c"));
        assert_eq!(v.get("u").and_then(Value::as_str), Some("ü😀"));
        // A repeated key: the last value.
        assert_eq!(v.get("a").and_then(Value::as_array).map(Vec::len), Some(4));
        for (bad, line, column) in [
            ("{\"a\": NaN}", 1, 7),
            ("1.5 r", 1, 5),
            ("[1,\n 2,]", 2, 4),
            ("01", 1, 2),
            ("", 1, 1),
        ] {
            let e = parse(bad).unwrap_err();
            assert_eq!((e.line, e.column), (line, column), "{bad}: {}", e.message);
            assert!(!e.message.contains(" at line "), "{}", e.message);
        }
        for bad in ["\"abc", "1e999", "\"\\ud800\"", "[1, 2", "{\"a\" 1}"] {
            assert!(parse(bad).is_err(), "{bad}");
        }
        let deep = "[".repeat(200);
        assert!(parse(&deep).unwrap_err().message.contains("recursion"));
    }
}

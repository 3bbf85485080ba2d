//! C/C++ number and stream semantics that Dakota 6.24's results reader relies on.
//!
//! Dakota reads a standard-format results file through a `std::istream` with
//! `>> std::string`, `>> char`, `tellg`/`seekg`, and converts tokens with
//! `std::stod` (function values, metadata) or `std::atof` (gradient and Hessian
//! entries).  The observable differences matter (docs/dakota-protocol.md §3.1):
//!
//! * `stod` throws `std::out_of_range` on overflow **and** on underflow to a
//!   subnormal or zero (`1e999`, `1e-310`, `1e-400`: Dakota aborts, rc 134,
//!   s20d–s20f), while `atof` silently returns `inf` or the subnormal (g14, s20i);
//! * `atof` parses the longest numeric prefix (`0.2]` → 0.2, `0.1,` → 0.1) and
//!   returns 0 when there is none;
//! * once an extraction hits end of file the stream's failbit sticks, so later
//!   `seekg` rewinds do nothing and every further read comes back empty.
//!
//! Everything here works on bytes; nothing allocates per token.

/// `isspace` in the C locale: space, `\t`, `\n`, `\v`, `\f`, `\r`.
pub(crate) fn is_c_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\n' | 0x0B | 0x0C | b'\r')
}

/// Result of a `strtod`-style conversion of a prefix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Strtod {
    /// Converted value (correctly rounded, like glibc).
    pub value: f64,
    /// Number of bytes consumed, including leading white space.
    pub consumed: usize,
    /// glibc would set `errno = ERANGE` (overflow to ±inf, or a nonzero value
    /// that rounds into the subnormal range or to zero).
    pub erange: bool,
}

fn eq_ignore_case_prefix(s: &[u8], word: &[u8]) -> bool {
    s.len() >= word.len() && s[..word.len()].eq_ignore_ascii_case(word)
}

/// Emulates C `strtod` on a byte string: skips leading C white space, then
/// converts the longest prefix that is a decimal float, a hexadecimal float,
/// `inf`/`infinity` or `nan`/`nan(...)` (case-insensitive, optional sign).
/// Returns `None` when no conversion can be performed.
pub(crate) fn strtod_prefix(s: &[u8]) -> Option<Strtod> {
    let mut i = 0;
    while i < s.len() && is_c_space(s[i]) {
        i += 1;
    }
    let mut negative = false;
    if i < s.len() && (s[i] == b'+' || s[i] == b'-') {
        negative = s[i] == b'-';
        i += 1;
    }
    let sign = if negative { -1.0 } else { 1.0 };
    let rest = &s[i..];
    if eq_ignore_case_prefix(rest, b"infinity") {
        return Some(Strtod {
            value: sign * f64::INFINITY,
            consumed: i + 8,
            erange: false,
        });
    }
    if eq_ignore_case_prefix(rest, b"inf") {
        return Some(Strtod {
            value: sign * f64::INFINITY,
            consumed: i + 3,
            erange: false,
        });
    }
    if eq_ignore_case_prefix(rest, b"nan") {
        let mut end = i + 3;
        // optional "(n-char-sequence)"
        if end < s.len() && s[end] == b'(' {
            let mut j = end + 1;
            while j < s.len() && (s[j].is_ascii_alphanumeric() || s[j] == b'_') {
                j += 1;
            }
            if j < s.len() && s[j] == b')' {
                end = j + 1;
            }
        }
        return Some(Strtod {
            value: f64::NAN.copysign(sign),
            consumed: end,
            erange: false,
        });
    }
    if rest.len() >= 2 && rest[0] == b'0' && (rest[1] == b'x' || rest[1] == b'X') {
        if let Some((value, used, erange)) = hex_float(&rest[2..]) {
            return Some(Strtod {
                value: sign * value,
                consumed: i + 2 + used,
                erange,
            });
        }
        // "0x" without hex digits: strtod converts just the "0".
        return Some(Strtod {
            value: sign * 0.0,
            consumed: i + 1,
            erange: false,
        });
    }
    let (end, nonzero) = scan_decimal(s, i)?;
    // The scanned bytes are ASCII digits, '.', 'e', sign: valid UTF-8.
    let text = std::str::from_utf8(&s[i..end]).ok()?;
    let magnitude: f64 = text.parse().ok()?;
    let erange = nonzero && (magnitude.is_infinite() || magnitude < f64::MIN_POSITIVE);
    Some(Strtod {
        value: sign * magnitude,
        consumed: end,
        erange,
    })
}

/// Scans `digits [. digits] [e [sign] digits]` from `start`; returns the end
/// offset and whether any mantissa digit is nonzero.  `None` if there is no
/// mantissa digit at all.
fn scan_decimal(s: &[u8], start: usize) -> Option<(usize, bool)> {
    let mut j = start;
    let mut digits = 0usize;
    let mut nonzero = false;
    while j < s.len() && s[j].is_ascii_digit() {
        nonzero |= s[j] != b'0';
        digits += 1;
        j += 1;
    }
    if j < s.len() && s[j] == b'.' {
        j += 1;
        while j < s.len() && s[j].is_ascii_digit() {
            nonzero |= s[j] != b'0';
            digits += 1;
            j += 1;
        }
    }
    if digits == 0 {
        return None;
    }
    if j < s.len() && (s[j] == b'e' || s[j] == b'E') {
        let mut k = j + 1;
        if k < s.len() && (s[k] == b'+' || s[k] == b'-') {
            k += 1;
        }
        if k < s.len() && s[k].is_ascii_digit() {
            while k < s.len() && s[k].is_ascii_digit() {
                k += 1;
            }
            j = k;
        }
    }
    Some((j, nonzero))
}

/// Parses the part of a hexadecimal float after `0x`: hex digits with an
/// optional point, then an optional binary exponent `p[+-]digits`.
/// Returns (magnitude, bytes used, erange).  Up to 15 significant hex digits
/// are kept exactly; further digits only act as a sticky bit.
fn hex_float(s: &[u8]) -> Option<(f64, usize, bool)> {
    let mut j = 0;
    let mut mantissa: u64 = 0;
    let mut kept = 0u32;
    let mut exp2: i64 = 0;
    let mut digits = 0usize;
    let mut sticky = false;
    let mut seen_point = false;
    while j < s.len() {
        let c = s[j];
        if c == b'.' && !seen_point {
            seen_point = true;
            j += 1;
            continue;
        }
        let Some(d) = (c as char).to_digit(16) else {
            break;
        };
        digits += 1;
        if mantissa == 0 && d == 0 {
            // leading zeros carry no information except the point position
            if seen_point {
                exp2 -= 4;
            }
        } else if kept < 15 {
            mantissa = (mantissa << 4) | u64::from(d);
            kept += 1;
            if seen_point {
                exp2 -= 4;
            }
        } else {
            sticky |= d != 0;
            if !seen_point {
                exp2 += 4;
            }
        }
        j += 1;
    }
    if digits == 0 {
        return None;
    }
    if j < s.len() && (s[j] == b'p' || s[j] == b'P') {
        let mut k = j + 1;
        let mut neg = false;
        if k < s.len() && (s[k] == b'+' || s[k] == b'-') {
            neg = s[k] == b'-';
            k += 1;
        }
        if k < s.len() && s[k].is_ascii_digit() {
            let mut e: i64 = 0;
            while k < s.len() && s[k].is_ascii_digit() {
                e = (e * 10 + i64::from(s[k] - b'0')).min(1 << 40);
                k += 1;
            }
            exp2 += if neg { -e } else { e };
            j = k;
        }
    }
    if mantissa == 0 {
        return Some((0.0, j, false));
    }
    // A sticky bit below 60 significant bits only matters for ties; fold it in
    // as the lowest bit of an extended mantissa.
    let (m, e) = if sticky {
        ((mantissa << 1) | 1, exp2 - 1)
    } else {
        (mantissa, exp2)
    };
    let value = ldexp(m as f64, e);
    let erange = value.is_infinite() || value < f64::MIN_POSITIVE;
    Some((value, j, erange))
}

/// `x · 2^e`, stepping so intermediate powers never overflow.
fn ldexp(mut x: f64, mut e: i64) -> f64 {
    let big = 2f64.powi(500);
    let small = 2f64.powi(-500);
    while e > 500 {
        x *= big;
        e -= 500;
        if x.is_infinite() {
            return x;
        }
    }
    while e < -500 {
        x *= small;
        e += 500;
        if x == 0.0 {
            return x;
        }
    }
    // |e| <= 500 here, so the cast cannot truncate.
    x * 2f64.powi(e as i32)
}

/// C `atof`: `strtod` without error reporting; 0 when nothing converts.
pub(crate) fn atof(token: &[u8]) -> f64 {
    strtod_prefix(token).map_or(0.0, |r| r.value)
}

/// Outcome of `std::stod` on a string.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Stod {
    Value(f64),
    /// `std::invalid_argument`: no conversion.
    Invalid,
    /// `std::out_of_range`: ERANGE.
    OutOfRange,
}

/// `std::stod`: longest-prefix conversion that throws on no conversion or ERANGE.
pub(crate) fn stod(s: &[u8]) -> Stod {
    match strtod_prefix(s) {
        None => Stod::Invalid,
        Some(r) if r.erange => Stod::OutOfRange,
        Some(r) => Stod::Value(r.value),
    }
}

/// Dakota's `isfloat` test for a function-value token, reconstructed from the
/// observed behaviour (docs/dakota-protocol.md §3.1, s06–s25): an optional sign, a decimal
/// mantissa (`1`, `1.`, `1.5`, `.5`), an optional exponent introduced by
/// `e`, `E`, `d` or `D`; or `inf`/`infinity` with optional sign; or an
/// unsigned `nan` (any case).  Rejected: `-nan`, `1,5`, `0x1.8p0`, `1_000`,
/// `1.5abc`, `#`.
pub(crate) fn dakota_isfloat(token: &[u8]) -> bool {
    if token.eq_ignore_ascii_case(b"nan") {
        return true;
    }
    let mut i = 0;
    if i < token.len() && (token[i] == b'+' || token[i] == b'-') {
        i += 1;
    }
    let rest = &token[i..];
    if rest.eq_ignore_ascii_case(b"inf") || rest.eq_ignore_ascii_case(b"infinity") {
        return true;
    }
    let mut digits = 0;
    while i < token.len() && token[i].is_ascii_digit() {
        i += 1;
        digits += 1;
    }
    if i < token.len() && token[i] == b'.' {
        i += 1;
        while i < token.len() && token[i].is_ascii_digit() {
            i += 1;
            digits += 1;
        }
    }
    if digits == 0 {
        return false;
    }
    if i < token.len() && matches!(token[i], b'e' | b'E' | b'd' | b'D') {
        i += 1;
        if i < token.len() && (token[i] == b'+' || token[i] == b'-') {
            i += 1;
        }
        let start = i;
        while i < token.len() && token[i].is_ascii_digit() {
            i += 1;
        }
        if i == start {
            return false;
        }
    }
    i == token.len()
}

/// Converts a token accepted by [`dakota_isfloat`] the way `std::stod` would,
/// reading a Fortran `D`/`d` exponent as a decimal exponent.  (Dakota 6.24 was
/// observed only with `1.5D+00` and `2.5d0`, s06, where both readings agree.)
pub(crate) fn dakota_stod(token: &[u8]) -> Stod {
    if token.iter().any(|&b| b == b'd' || b == b'D') {
        let replaced: Vec<u8> = token
            .iter()
            .map(|&b| if b == b'd' || b == b'D' { b'e' } else { b })
            .collect();
        stod(&replaced)
    } else {
        stod(token)
    }
}

/// `%.15e` as C's printf writes it (16 significant digits, exponent with sign
/// and at least two digits; `nan`, `inf`, `-inf` for non-finite values).
pub(crate) fn c_sci15(x: f64) -> String {
    c_sci(x, 15)
}

fn c_sci(x: f64, precision: usize) -> String {
    if x.is_nan() {
        return if x.is_sign_negative() { "-nan" } else { "nan" }.to_string();
    }
    if x.is_infinite() {
        return if x < 0.0 { "-inf" } else { "inf" }.to_string();
    }
    // Rust's `{:e}` is exactly rounded like glibc; only the exponent differs.
    let s = format!("{x:.precision$e}");
    match s.split_once('e') {
        Some((mantissa, exp)) => {
            let (sign, digits) = match exp.strip_prefix('-') {
                Some(d) => ('-', d),
                None => ('+', exp),
            };
            format!("{mantissa}e{sign}{digits:0>2}")
        }
        None => s,
    }
}

/// Formats a response number at 17 significant digits (`{:.16e}`), which
/// round-trips every double and which Dakota 6.24 reads (timing run t01).
/// Subnormals are flushed to zero because `std::stod` aborts Dakota on them
/// (s20e).  The caller has already rejected non-finite values.
pub(crate) fn fmt_response_number(x: f64) -> String {
    let x = if x != 0.0 && x.abs() < f64::MIN_POSITIVE {
        0.0
    } else {
        x
    };
    format!("{x:.16e}")
}

/// Pads `s` on the left with spaces to `width` **bytes**, as `std::setw` does.
pub(crate) fn pad_left_bytes(s: &str, width: usize) -> String {
    let mut out = String::with_capacity(width.max(s.len()));
    for _ in s.len()..width {
        out.push(' ');
    }
    out.push_str(s);
    out
}

/// Pads `s` on the right with spaces to `width` **bytes** (`std::left << setw`).
pub(crate) fn pad_right_bytes(s: &str, width: usize) -> String {
    let mut out = String::with_capacity(width.max(s.len()));
    out.push_str(s);
    for _ in s.len()..width {
        out.push(' ');
    }
    out
}

/// A byte-level emulation of the libstdc++ `std::istream` operations used by
/// Dakota's results reader, including the sticky eof/fail state.
#[derive(Debug)]
pub(crate) struct CStream<'a> {
    buf: &'a [u8],
    pos: usize,
    eof: bool,
    fail: bool,
}

impl<'a> CStream<'a> {
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        Self {
            buf,
            pos: 0,
            eof: false,
            fail: false,
        }
    }

    fn good(&self) -> bool {
        !self.eof && !self.fail
    }

    /// Sentry for formatted input: fails on a bad stream, skips white space,
    /// sets eof|fail when only white space remains.
    fn sentry_skipws(&mut self) -> bool {
        if !self.good() {
            self.fail = true;
            return false;
        }
        while self.pos < self.buf.len() && is_c_space(self.buf[self.pos]) {
            self.pos += 1;
        }
        if self.pos >= self.buf.len() {
            self.eof = true;
            self.fail = true;
            return false;
        }
        true
    }

    /// `s >> std::string`; `None` when the extraction fails (the caller's
    /// string is then whatever it held before).
    pub(crate) fn token(&mut self) -> Option<&'a [u8]> {
        if !self.sentry_skipws() {
            return None;
        }
        let start = self.pos;
        while self.pos < self.buf.len() && !is_c_space(self.buf[self.pos]) {
            self.pos += 1;
        }
        if self.pos >= self.buf.len() {
            self.eof = true;
        }
        self.buf.get(start..self.pos)
    }

    /// `s >> char`; `None` when the extraction fails.
    pub(crate) fn char(&mut self) -> Option<u8> {
        if !self.sentry_skipws() {
            return None;
        }
        let c = self.buf.get(self.pos).copied();
        self.pos += 1;
        c
    }

    /// `s.get(c)` (unformatted, no white-space skipping).
    pub(crate) fn get(&mut self) -> Option<u8> {
        if !self.good() {
            self.fail = true;
            return None;
        }
        match self.buf.get(self.pos).copied() {
            Some(c) => {
                self.pos += 1;
                Some(c)
            }
            None => {
                self.eof = true;
                self.fail = true;
                None
            }
        }
    }

    /// `s.putback(c)` (C++11: clears eofbit first; fails unless the previous
    /// byte is `c`).
    pub(crate) fn putback(&mut self, c: u8) {
        self.eof = false;
        if !self.good() {
            self.fail = true;
            return;
        }
        if self.pos > 0 && self.buf.get(self.pos - 1) == Some(&c) {
            self.pos -= 1;
        } else {
            self.fail = true;
        }
    }

    /// `s.tellg()`; `None` stands for `pos_type(-1)`.
    pub(crate) fn tellg(&mut self) -> Option<usize> {
        if !self.good() {
            self.fail = true;
            return None;
        }
        Some(self.pos)
    }

    /// `s.seekg(pos)` (C++11: clears eofbit first; a no-op on a failed stream).
    pub(crate) fn seekg(&mut self, pos: Option<usize>) {
        self.eof = false;
        if self.fail {
            return;
        }
        match pos {
            Some(p) if p <= self.buf.len() => self.pos = p,
            _ => self.fail = true,
        }
    }

    /// `s.ignore(INT_MAX, delim)`.
    pub(crate) fn ignore_through(&mut self, delim: u8) {
        if !self.good() {
            self.fail = true;
            return;
        }
        while let Some(&c) = self.buf.get(self.pos) {
            self.pos += 1;
            if c == delim {
                return;
            }
        }
        self.eof = true;
    }

    /// `if (s)`: neither failbit nor badbit.
    pub(crate) fn ok(&self) -> bool {
        !self.fail
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strtod_prefix_matches_c_semantics() {
        // Values are exact binary64 roundings of the decimal text.
        let r = strtod_prefix(b"0.2]").unwrap();
        assert_eq!((r.value, r.consumed, r.erange), (0.2, 3, false));
        assert_eq!(strtod_prefix(b"  -1.5e+00x").unwrap().value, -1.5);
        assert_eq!(strtod_prefix(b"0x1.8p0").unwrap().value, 1.5);
        assert_eq!(strtod_prefix(b"0x1p-3").unwrap().value, 0.125);
        assert_eq!(strtod_prefix(b"0xg").unwrap().consumed, 1);
        assert!(strtod_prefix(b"-nan").unwrap().value.is_nan());
        assert_eq!(strtod_prefix(b"Infinity").unwrap().consumed, 8);
        assert_eq!(strtod_prefix(b"1e").unwrap().consumed, 1);
        assert!(strtod_prefix(b"abc").is_none());
        assert!(strtod_prefix(b"").is_none());
        assert!(strtod_prefix(b".").is_none());
        // ERANGE: overflow, subnormal, underflow to zero (s20d–s20f); not for
        // DBL_MAX, DBL_MIN (s20h) or an exact zero.
        assert!(strtod_prefix(b"1e999").unwrap().erange);
        assert!(strtod_prefix(b"1e-310").unwrap().erange);
        assert!(strtod_prefix(b"1e-400").unwrap().erange);
        assert!(!strtod_prefix(b"1.7976931348623157e308").unwrap().erange);
        assert!(!strtod_prefix(b"2.2250738585072014e-308").unwrap().erange);
        assert!(!strtod_prefix(b"0.000e-999").unwrap().erange);
        // atof keeps what stod rejects (g14, s20i).
        assert_eq!(atof(b"1e999"), f64::INFINITY);
        assert_eq!(atof(b"5e-324"), 5e-324);
        assert_eq!(atof(b"]"), 0.0);
        assert_eq!(atof(b"0.1,"), 0.1);
    }

    #[test]
    fn isfloat_follows_observed_rows() {
        for ok in [
            "1.5",
            "1",
            "+1.5e+00",
            "25E-1",
            "1.5D+00",
            "2.5d0",
            "3.00000000000000000e0",
            "nan",
            "NaN",
            "NAN",
            "inf",
            "-Inf",
            "Infinity",
            ".5",
            "5.",
        ] {
            assert!(dakota_isfloat(ok.as_bytes()), "{ok}");
        }
        for bad in [
            "-nan", "1,5", "0x1.8p0", "1_000", "1.5abc", "#", "hello", "FAIL", "", "e5", "1e", "+",
            "[", "1.5]",
        ] {
            assert!(!dakota_isfloat(bad.as_bytes()), "{bad}");
        }
        assert_eq!(dakota_stod(b"1.5D+01"), Stod::Value(15.0));
        assert_eq!(dakota_stod(b"1e-310"), Stod::OutOfRange);
    }

    #[test]
    fn c_sci15_matches_printf() {
        // Strings copied from Dakota-written parameters files (fixtures).
        assert_eq!(c_sci15(-1.2), "-1.200000000000000e+00");
        assert_eq!(c_sci15(300.0), "3.000000000000000e+02");
        assert_eq!(c_sci15(0.0), "0.000000000000000e+00");
        assert_eq!(c_sci15(9.999999344348931e-01), "9.999999344348931e-01");
        assert_eq!(c_sci15(1.1548852194401056), "1.154885219440106e+00");
        assert_eq!(c_sci15(1e-300), "1.000000000000000e-300");
        assert_eq!(c_sci15(f64::NAN), "nan");
        assert_eq!(c_sci15(f64::NEG_INFINITY), "-inf");
    }

    #[test]
    fn stream_failbit_is_sticky() {
        let mut s = CStream::new(b"a b");
        let p0 = s.tellg();
        assert_eq!(s.token(), Some(&b"a"[..]));
        assert_eq!(s.token(), Some(&b"b"[..]));
        // eofbit is set after "b": tellg sets failbit and reports -1
        assert_eq!(s.tellg(), None);
        s.seekg(p0);
        assert_eq!(s.token(), None);
        let mut s = CStream::new(b"a b ");
        let p0 = s.tellg();
        s.token();
        s.token();
        s.seekg(p0);
        assert_eq!(s.token(), Some(&b"a"[..]));
    }
}

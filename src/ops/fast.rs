//! A fast path for the commonest small bodies: the requests of one or two quaternions or one
//! matrix, and the `{"quaternion": Q}` answer.
//!
//! Through serde, with `deny_unknown_fields`, a quaternion object and the proto3-string number
//! visitor, reading and writing these small bodies is most of a small request's cost (the
//! instruction counts are in docs/performance.md). This path only ever answers for a body it fully understands — plain keys in any order, each once, no others,
//! JSON numbers (`true`/`false` for the options) — and gives up on anything else: escapes,
//! `null`, strings (`"NaN"`), duplicates, unknown or missing fields, a number that overflows or
//! underflows. Then the body goes through serde as before, so every error, and every odd but
//! valid body, is answered exactly as serde answers it.
//!
//! Numbers are checked against the JSON grammar and rounded correctly, as serde_json's
//! `float_roundtrip` does: exactly representable digits scaled by an exact power of ten (one
//! rounding, Clinger's fast path) or else `str::parse::<f64>`. serde_json reads integers as
//! u64/i64 and converts them, which rounds the same way, and reads `-0` as -0.0, as here.
//!
//! The answer is written with zmij, the formatter serde_json itself uses, so the bytes are the
//! ones `serde_json::to_vec` gives (tests below).

use super::json::{RequestBody, ResponseBody};
use super::wire::WireQuaternion;
use super::{FromMatrixRequest, PairRequest, QuaternionRequest, QuaternionResponse};

impl RequestBody for PairRequest {
    fn parse_fast(body: &[u8]) -> Option<Self> {
        pair(body)
    }
}

impl RequestBody for QuaternionRequest {
    fn parse_fast(body: &[u8]) -> Option<Self> {
        single(body)
    }
}

impl RequestBody for FromMatrixRequest {
    fn parse_fast(body: &[u8]) -> Option<Self> {
        from_matrix(body)
    }
}

impl ResponseBody for QuaternionResponse {
    fn write_fast(&self) -> Option<Vec<u8>> {
        quaternion_response(self)
    }
}

fn pair(body: &[u8]) -> Option<PairRequest> {
    let mut c = Cursor::new(body);
    let (mut a, mut b) = (None, None);
    c.object(|c, key| {
        let slot = match key {
            b"a" => &mut a,
            b"b" => &mut b,
            _ => return None,
        };
        once(slot, c.quaternion()?)
    })?;
    c.end()?;
    Some(PairRequest { a: a?, b: b? })
}

fn single(body: &[u8]) -> Option<QuaternionRequest> {
    let mut c = Cursor::new(body);
    let mut q = None;
    c.object(|c, key| match key {
        b"q" => once(&mut q, c.quaternion()?),
        _ => None,
    })?;
    c.end()?;
    Some(QuaternionRequest { q: q? })
}

fn from_matrix(body: &[u8]) -> Option<FromMatrixRequest> {
    let mut c = Cursor::new(body);
    let (mut matrix, mut orthonormalize, mut tolerance) = (None, None, None);
    c.object(|c, key| match key {
        b"matrix" => once(&mut matrix, c.mat3()?),
        b"orthonormalize" => once(&mut orthonormalize, c.boolean()?),
        b"tolerance" => once(&mut tolerance, c.number()?),
        _ => None,
    })?;
    c.end()?;
    Some(FromMatrixRequest {
        matrix: matrix?,
        orthonormalize: orthonormalize.unwrap_or(false),
        tolerance,
    })
}

/// Fills `slot`, refusing a second value (serde: "duplicate field").
fn once<T>(slot: &mut Option<T>, value: T) -> Option<()> {
    if slot.is_some() {
        return None;
    }
    *slot = Some(value);
    Some(())
}

struct Cursor<'a> {
    b: &'a [u8],
    i: usize,
}

impl<'a> Cursor<'a> {
    fn new(b: &'a [u8]) -> Self {
        Cursor { b, i: 0 }
    }

    #[inline(always)]
    fn ws(&mut self) {
        while let Some(b' ' | b'\t' | b'\n' | b'\r') = self.b.get(self.i) {
            self.i += 1;
        }
    }

    #[inline(always)]
    fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.b.get(self.i).copied()
    }

    #[inline(always)]
    fn eat(&mut self, c: u8) -> Option<()> {
        (self.peek()? == c).then(|| self.i += 1)
    }

    fn end(mut self) -> Option<()> {
        self.ws();
        (self.i == self.b.len()).then_some(())
    }

    /// A key without escapes, and the colon after it.
    #[inline(always)]
    fn key(&mut self) -> Option<&'a [u8]> {
        self.eat(b'"')?;
        let rest = &self.b[self.i..];
        let len = rest.iter().position(|&c| c == b'"' || c == b'\\' || c < 0x20)?;
        if rest[len] != b'"' {
            return None;
        }
        self.i += len + 1;
        self.eat(b':')?;
        Some(&rest[..len])
    }

    /// An object, each member's value read by `member` (which gives up on a key it does not
    /// take). An empty object is read too: its missing fields are then the caller's to refuse.
    fn object(&mut self, mut member: impl FnMut(&mut Self, &[u8]) -> Option<()>) -> Option<()> {
        self.eat(b'{')?;
        if self.peek()? == b'}' {
            self.i += 1;
            return Some(());
        }
        loop {
            let key = self.key()?;
            member(self, key)?;
            match self.peek()? {
                b',' => self.i += 1,
                b'}' => {
                    self.i += 1;
                    return Some(());
                }
                _ => return None,
            }
        }
    }

    fn quaternion(&mut self) -> Option<WireQuaternion> {
        let mut q = [None; 4];
        self.object(|c, key| {
            let i = match key {
                b"w" => 0,
                b"x" => 1,
                b"y" => 2,
                b"z" => 3,
                _ => return None,
            };
            once(&mut q[i], c.number()?)
        })?;
        Some(WireQuaternion { w: q[0]?, x: q[1]?, y: q[2]?, z: q[3]? })
    }

    fn vec3(&mut self) -> Option<[f64; 3]> {
        self.eat(b'[')?;
        let x = self.number()?;
        self.eat(b',')?;
        let y = self.number()?;
        self.eat(b',')?;
        let z = self.number()?;
        self.eat(b']')?;
        Some([x, y, z])
    }

    fn mat3(&mut self) -> Option<[[f64; 3]; 3]> {
        self.eat(b'[')?;
        let r0 = self.vec3()?;
        self.eat(b',')?;
        let r1 = self.vec3()?;
        self.eat(b',')?;
        let r2 = self.vec3()?;
        self.eat(b']')?;
        Some([r0, r1, r2])
    }

    fn boolean(&mut self) -> Option<bool> {
        self.ws();
        let rest = &self.b[self.i..];
        let (value, len) = if rest.starts_with(b"true") {
            (true, 4)
        } else if rest.starts_with(b"false") {
            (false, 5)
        } else {
            return None;
        };
        self.i += len;
        Some(value)
    }

    /// A JSON number: `-? (0 | [1-9][0-9]*) (. [0-9]+)? ([eE] [+-]? [0-9]+)?`. What follows it is
    /// the caller's to check (`01` ends at `0`, and the `1` is then refused there).
    fn number(&mut self) -> Option<f64> {
        self.ws();
        let b = self.b;
        let start = self.i;
        let mut i = start;
        let neg = b.get(i) == Some(&b'-');
        i += usize::from(neg);
        // The digits, integer and fraction, as one integer `m` (exact while `n` ≤ 19), and the
        // power of ten that scales it; `nonzero` whether any digit is not 0.
        let (mut m, mut n, mut exp, mut nonzero) = (0u64, 0u32, 0i64, false);
        let mut digit = |i: &mut usize| match b.get(*i) {
            Some(&d @ b'0'..=b'9') => {
                m = m.wrapping_mul(10).wrapping_add(u64::from(d - b'0'));
                n += 1;
                nonzero |= d != b'0';
                *i += 1;
                true
            }
            _ => false,
        };
        match b.get(i)? {
            b'0' => i += 1,
            b'1'..=b'9' => while digit(&mut i) {},
            _ => return None,
        }
        if b.get(i) == Some(&b'.') {
            i += 1;
            let frac = i;
            while digit(&mut i) {}
            if i == frac {
                return None;
            }
            exp = -((i - frac) as i64);
        }
        if let Some(b'e' | b'E') = b.get(i) {
            i += 1;
            let exp_neg = b.get(i) == Some(&b'-');
            if let Some(b'+' | b'-') = b.get(i) {
                i += 1;
            }
            let digits = i;
            let mut e = 0i64;
            while let Some(&d @ b'0'..=b'9') = b.get(i) {
                e = (e * 10 + i64::from(d - b'0')).min(1 << 40);
                i += 1;
            }
            if i == digits {
                return None;
            }
            exp += if exp_neg { -e } else { e };
        }
        let x = if n <= 19 && m <= 1 << 53 && (-22..=22).contains(&exp) {
            // Clinger's fast path: m and 10^|exp| are exact doubles, so one multiplication or
            // division rounds the exact decimal value once, correctly. Most numbers clients
            // send (small integers, short decimals) end here.
            let v = m as f64;
            let v = if exp < 0 {
                v / POW10[exp.unsigned_abs() as usize]
            } else {
                v * POW10[exp as usize]
            };
            if neg { -v } else { v }
        } else {
            let x: f64 = std::str::from_utf8(&b[start..i]).ok()?.parse().ok()?;
            // Overflow is serde's `non_finite_input` to word; an underflow to zero is left to it
            // too, rather than depend on two parsers agreeing at that edge.
            if !x.is_finite() || (x == 0.0 && nonzero) {
                return None;
            }
            x
        };
        self.i = i;
        Some(x)
    }
}

/// The powers of ten that are exact doubles.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

fn quaternion_response(resp: &QuaternionResponse) -> Option<Vec<u8>> {
    let q = resp.quaternion;
    // The longest f64 zmij writes is 24 bytes; 36 bytes of keys and braces.
    let mut out = Vec::with_capacity(36 + 4 * 24);
    let mut buf = zmij::Buffer::new();
    let parts: [(&[u8], f64); 4] = [
        (b"{\"quaternion\":{\"w\":", q.w),
        (b",\"x\":", q.x),
        (b",\"y\":", q.y),
        (b",\"z\":", q.z),
    ];
    for (prefix, x) in parts {
        // serde_json writes a non-finite number as `null`; the operations never return one,
        // but should one slip through, serde's answer is the one to give.
        if !x.is_finite() {
            return None;
        }
        out.extend_from_slice(prefix);
        out.extend_from_slice(buf.format_finite(x).as_bytes());
    }
    out.extend_from_slice(b"}}");
    Some(out)
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    /// The fast path agrees with serde wherever it answers: same values, same bits.
    fn agrees<T: RequestBody>(body: &str) -> bool {
        let Some(fast) = T::parse_fast(body.as_bytes()) else {
            return false;
        };
        let slow: T = serde_json::from_str(body)
            .unwrap_or_else(|e| panic!("fast path took what serde refuses: {body}: {e}"));
        let (fast, slow) =
            (serde_json::to_value(&fast).unwrap(), serde_json::to_value(&slow).unwrap());
        assert_eq!(bits(&fast), bits(&slow), "{body}");
        true
    }

    /// Every number of a JSON value as its bits (so -0 and 0 differ), in document order.
    fn bits(v: &serde_json::Value) -> Vec<u64> {
        match v {
            serde_json::Value::Number(n) => vec![n.as_f64().unwrap().to_bits()],
            serde_json::Value::Array(a) => a.iter().flat_map(bits).collect(),
            serde_json::Value::Object(o) => {
                let mut keys: Vec<_> = o.keys().collect();
                keys.sort();
                keys.into_iter().flat_map(|k| bits(&o[k])).collect()
            }
            serde_json::Value::Bool(b) => vec![u64::from(*b)],
            _ => vec![u64::MAX],
        }
    }

    #[test]
    fn takes_the_usual_bodies() {
        for body in [
            r#"{"a": {"w": 1, "x": 1, "y": 0, "z": 0}, "b": {"w": 2, "x": 0, "y": -3.4641016151377544, "z": 0}}"#,
            r#"{"b":{"z":0,"y":-0,"x":0.5,"w":-0.0},"a":{"w":1e-300,"x":1E+2,"y":-2.5e-3,"z":123456789012345678901234567890}}"#,
            " \n{ \"a\" : { \"w\" : 0.1 , \"x\" : 0.2 , \"y\" : 0.3 , \"z\" : 4.9e-324 } ,\t\"b\":{\"w\":1,\"x\":2,\"y\":3,\"z\":4} }\r\n",
        ] {
            assert!(agrees::<PairRequest>(body), "not taken: {body}");
        }
        assert!(agrees::<QuaternionRequest>(
            r#"{"q": {"w": 0.7071067811865476, "x": 0, "y": 0.7071067811865475, "z": 0}}"#
        ));
        for body in [
            r#"{"matrix": [[-0.5, 0, -0.8660254037844386], [0, 1, 0], [0.8660254037844386, 0, -0.5]]}"#,
            r#"{"tolerance": 1e-3, "orthonormalize": true, "matrix": [[1,0,0],[0,1,0],[0,0,1]]}"#,
            r#"{"orthonormalize": false, "matrix": [[1,0,0],[0,1,0],[0,0,1]]}"#,
        ] {
            assert!(agrees::<FromMatrixRequest>(body), "not taken: {body}");
        }
    }

    #[test]
    fn leaves_everything_else_to_serde() {
        for body in [
            r#"{"a": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": {"w": 1, "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0}}"#,
            r#"{"a": {"w": 1, "x": 1, "y": 0, "z": 0, "w": 2}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": {"w": 1, "x": 1, "y": 0, "z": 0}, "a": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": {"w": 1, "x": 1, "y": 0, "z": 0, "t": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": {"w": 1, "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}, "c": 1}"#,
            r#"{"a": {"w": "NaN", "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": {"w": 1e999, "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": {"w": 1e-999, "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": {"w": 01, "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": {"w": 1., "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": {"w": .5, "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": {"w": +1, "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": {"w": 1e, "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": {"w": inf, "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": {"w": null, "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"\u0061": {"w": 1, "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": [1, 1, 0, 0], "b": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": {"w": 1, "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0},}"#,
            r#"{"a": {"w": 1, "x": 1, "y": 0, "z": 0,}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}}"#,
            r#"{"a": {"w": 1, "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}} x"#,
            r#"{"a": {"w": 1, "x": 1, "y": 0, "z": 0}, "b": {"w": 1, "x": 1, "y": 0, "z": 0}"#,
            r#"[{"w": 1, "x": 1, "y": 0, "z": 0}, {"w": 1, "x": 1, "y": 0, "z": 0}]"#,
            "{}",
            "",
        ] {
            assert!(PairRequest::parse_fast(body.as_bytes()).is_none(), "taken: {body}");
        }
        for body in [
            r#"{"matrix": [[1,0,0],[0,1,0]]}"#,
            r#"{"matrix": [[1,0,0],[0,1,0],[0,0,1,0]]}"#,
            r#"{"matrix": [[1,0,0],[0,1,0],[0,0,1]], "tolerance": null}"#,
            r#"{"matrix": [[1,0,0],[0,1,0],[0,0,1]], "orthonormalize": 1}"#,
            r#"{"matrix": [[1,0,0],[0,1,0],[0,0,1]], "degrees": true}"#,
            r#"{"matrix": [[1,0,0],[0,1,0],[0,0,"Infinity"]]}"#,
        ] {
            assert!(FromMatrixRequest::parse_fast(body.as_bytes()).is_none(), "taken: {body}");
        }
        // Types without a fast reader are never taken.
        assert!(
            crate::ops::PowerRequest::parse_fast(
                br#"{"q": {"w": 1, "x": 0, "y": 0, "z": 0}, "t": 1}"#
            )
            .is_none()
        );
    }

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<f64>().prop_filter("finite", |x| x.is_finite()),
            (-1.0f64..1.0),
            (-1_000_000i64..1_000_000).prop_map(|n| n as f64),
            Just(-0.0),
            Just(0.0),
        ]
    }

    /// A JSON spelling of `x`, or of a decimal near it: shortest, exponent, many digits, integer.
    fn spell(x: f64, how: u8) -> String {
        match how % 5 {
            0 => serde_json::to_string(&x).unwrap(),
            1 => format!("{x:e}"),
            2 => format!("{x:.25e}").replace('e', "E"),
            3 => format!("{x:.30}"),
            _ => format!("{}", x.trunc() as i64),
        }
    }

    /// A random JSON number token: sign, integer digits, fraction, exponent, over every range
    /// the fast path treats differently (exact, Clinger's, std's, underflow, overflow).
    fn any_token() -> impl Strategy<Value = String> {
        (
            any::<bool>(),
            "(0|[1-9][0-9]{0,24})",
            prop::option::of("[0-9]{1,30}"),
            prop::option::of(("[eE]", "[+-]?", prop_oneof![0i32..30, 0i32..400])),
        )
            .prop_map(|(neg, int, frac, exp)| {
                let mut t = String::new();
                if neg {
                    t.push('-');
                }
                t.push_str(&int);
                if let Some(f) = frac {
                    t.push('.');
                    t.push_str(&f);
                }
                if let Some((e, sign, v)) = exp {
                    t.push_str(&format!("{e}{sign}{v}"));
                }
                t
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4096))]

        #[test]
        fn number_tokens_round_as_serde_rounds(t in any_token()) {
            let mut c = Cursor::new(t.as_bytes());
            let fast = c.number();
            let slow: Result<f64, _> = serde_json::from_str(&t);
            match (fast, slow) {
                (Some(f), Ok(s)) => {
                    prop_assert_eq!(f.to_bits(), s.to_bits(), "{}", t);
                    prop_assert_eq!(c.i, t.len());
                }
                (Some(f), Err(e)) => prop_assert!(false, "{} read as {} but serde: {}", t, f, e),
                // Left to serde: only overflow and underflow.
                (None, Ok(s)) => prop_assert!(s == 0.0, "{} not taken ({})", t, s),
                (None, Err(_)) => {}
            }
        }

        #[test]
        fn numbers_round_as_serde_rounds(
            q in prop::array::uniform8(any_f64()),
            how in prop::array::uniform8(any::<u8>()),
        ) {
            let s: Vec<String> = q.iter().zip(how).map(|(x, h)| spell(*x, h)).collect();
            let body = format!(
                r#"{{"b": {{"z": {}, "w": {}, "y": {}, "x": {}}}, "a": {{"w": {}, "x": {}, "y": {}, "z": {}}}}}"#,
                s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7]
            );
            prop_assert!(agrees::<PairRequest>(&body), "not taken: {}", body);
        }

        #[test]
        fn answers_are_serde_json_byte_for_byte(q in prop::array::uniform4(any_f64())) {
            let resp = QuaternionResponse {
                quaternion: WireQuaternion { w: q[0], x: q[1], y: q[2], z: q[3] },
            };
            prop_assert_eq!(resp.write_fast().unwrap(), serde_json::to_vec(&resp).unwrap());
        }

        #[test]
        fn mangled_bodies_are_taken_only_as_serde_takes_them(
            cut in 0usize..120,
            byte in any::<u8>(),
        ) {
            let mut body = br#"{"a": {"w": 1, "x": -1.5e3, "y": 0, "z": 0}, "b": {"w": 2, "x": 0, "y": -3.4641016151377544, "z": 0}}"#.to_vec();
            let at = cut.min(body.len() - 1);
            body[at] = byte;
            if let Ok(text) = std::str::from_utf8(&body)
                && PairRequest::parse_fast(text.as_bytes()).is_some()
            {
                prop_assert!(agrees::<PairRequest>(text));
            }
        }
    }
}

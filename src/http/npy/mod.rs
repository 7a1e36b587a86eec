//! NumPy's binary formats, as far as batches need them: `.npy` (versions 1, 2 and 3) holding
//! little-endian `<f8` or `<f4` in C order, `.npz` (a zip of `.npy` members, as `np.savez`
//! writes it), and raw little-endian f64. Written here rather than taken from a crate: the
//! subset is small, and every malformed input must become our own typed error, never a panic.
//!
//! The format: `\x93NUMPY`, the major and minor version, the header length (u16 in version 1,
//! u32 in versions 2 and 3), a Python dict literal such as
//! `{'descr': '<f8', 'fortran_order': False, 'shape': (10, 3, 3), }` padded with spaces to a
//! multiple of 64 bytes and ended by `\n`, then the numbers.

use crate::error::{Error, ErrorCode, Result};
use crate::ops::wire::le_f64s;

mod npz;
mod sink;

pub use npz::{npz_members, read_npz, read_npz_or_indices, write_npz};
pub use sink::Sink;

const MAGIC: &[u8] = b"\x93NUMPY";

/// A decoded array: its shape, and its numbers in C order, widened to f64 where they were f32
/// (exactly: every f32 is an f64).
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    pub shape: Vec<usize>,
    pub data: Vec<f64>,
}

fn malformed(msg: impl Into<String>) -> Error {
    Error::new(ErrorCode::MalformedRequest, msg.into())
}

/// Reads one `.npy` file of `<f8` or `<f4`; `name` is the field it is for, named in errors.
pub fn read_npy(bytes: &[u8], name: &str) -> Result<Array> {
    read(bytes, name, false)
}

/// As [`read_npy`], also taking `<i8` (item indices, such as an `.npz` answer's
/// `gimbal_lock`): for clients of the answers, not for requests, whose numbers are floats.
pub fn read_npy_or_indices(bytes: &[u8], name: &str) -> Result<Array> {
    read(bytes, name, true)
}

fn read(bytes: &[u8], name: &str, indices: bool) -> Result<Array> {
    let bad = |msg: &str| not_readable(name, msg);
    if bytes.len() < 10 || &bytes[..6] != MAGIC {
        return Err(bad("it does not start with the .npy magic \\x93NUMPY"));
    }
    let (header_len, start): (usize, usize) = match bytes[6] {
        1 => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10),
        2 | 3 => {
            if bytes.len() < 12 {
                return Err(bad("the file ends inside its preamble"));
            }
            let n = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
            (usize::try_from(n).unwrap_or(usize::MAX), 12)
        }
        v => return Err(bad(&format!("format version {v} is not 1, 2 or 3"))),
    };
    let Some(header) = bytes.get(start..start.saturating_add(header_len)) else {
        return Err(bad("the file ends inside its header"));
    };
    let header = std::str::from_utf8(header).map_err(|_| bad("the header is not text"))?;
    let h = Header::parse(header).map_err(|e| bad(&e))?;
    let itemsize = match h.descr.as_str() {
        "<f8" => 8,
        "<f4" => 4,
        "<i8" if indices => 8,
        "|b1" if indices => 1,
        d => {
            return Err(bad(&format!(
                "dtype {d:?} is not little-endian float64 ('<f8') or float32 ('<f4')"
            )));
        }
    };
    if h.fortran_order && h.shape.len() > 1 {
        return Err(bad(
            "the array is in Fortran order; send a C-ordered one (np.ascontiguousarray)",
        ));
    }
    let count = h
        .shape
        .iter()
        .try_fold(1usize, |n, d| n.checked_mul(*d))
        .ok_or_else(|| bad("its shape has more elements than memory"))?;
    let body = &bytes[start + header_len..];
    let expected = count.checked_mul(itemsize).ok_or_else(|| bad("its shape is too large"))?;
    if body.len() != expected {
        return Err(bad(&data_length(&h.shape, expected, body.len())));
    }
    let data = if h.descr == "|b1" {
        body.iter().map(|b| f64::from(*b)).collect()
    } else if h.descr == "<i8" {
        body.chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap_or([0; 8])) as f64)
            .collect()
    } else if itemsize == 8 {
        le_f64s(body).collect()
    } else {
        body.chunks_exact(4)
            .map(|c| f64::from(f32::from_le_bytes(c.try_into().unwrap_or([0; 4]))))
            .collect()
    };
    Ok(Array { shape: h.shape, data })
}

fn not_readable(name: &str, msg: &str) -> Error {
    malformed(format!("`{name}` is not a .npy array this service reads: {msg}")).at(name)
}

fn data_length(shape: &[usize], expected: usize, got: usize) -> String {
    format!("shape {shape:?} needs {expected} bytes of data, the file has {got}")
}

fn not_whole_f64(len: usize, name: &str) -> Error {
    malformed(format!(
        "`{name}`: {len} bytes is not a whole number of little-endian f64 (8 bytes each)"
    ))
    .at(name)
}

/// Writes `data` as a version 1 `.npy` of `<f8` with `shape` (whose product must be its length).
#[must_use]
pub fn write_npy(shape: &[usize], data: &[f64]) -> Vec<u8> {
    let mut out = npy_preamble(shape, "<f8", data.len() * 8);
    for x in data {
        out.extend_from_slice(&x.to_le_bytes());
    }
    out
}

/// As [`write_npy`] for integers (`<i8`), such as item indices.
#[must_use]
pub fn write_npy_i64(shape: &[usize], data: &[u64]) -> Vec<u8> {
    let mut out = npy_preamble(shape, "<i8", data.len() * 8);
    for x in data {
        out.extend_from_slice(&i64::try_from(*x).unwrap_or(i64::MAX).to_le_bytes());
    }
    out
}

/// As [`write_npy`] for booleans (`|b1`, one byte each), such as `approx_equal_batch`'s `equal`.
#[must_use]
pub fn write_npy_bool(shape: &[usize], data: &[bool]) -> Vec<u8> {
    let mut out = npy_preamble(shape, "|b1", data.len());
    out.extend(data.iter().map(|b| u8::from(*b)));
    out
}

/// A 1-D array of text (`<U{n}`: UTF-32LE code points, each item padded with zeros to the
/// longest), as NumPy stores `np.array(["mean_not_unique"])`.
#[must_use]
pub fn write_npy_text(data: &[String]) -> Vec<u8> {
    let width = data.iter().map(|s| s.chars().count()).max().unwrap_or(0).max(1);
    let descr = format!("<U{width}");
    let mut out = npy_preamble(&[data.len()], &descr, data.len() * width * 4);
    for s in data {
        let n = s.chars().count();
        out.extend(s.chars().flat_map(|c| u32::from(c).to_le_bytes()));
        out.extend(std::iter::repeat_n(0u8, (width - n) * 4));
    }
    out
}

/// The items of a 1-D `<U{n}` array written by [`write_npy_text`] (or NumPy): for clients of
/// the answers.
pub fn read_npy_text(bytes: &[u8], name: &str) -> Result<Vec<String>> {
    let bad = |msg: &str| malformed(format!("`{name}` is not a text .npy: {msg}")).at(name);
    if bytes.len() < 10 || &bytes[..6] != MAGIC || bytes[6] != 1 {
        return Err(bad("it is not a version 1 .npy"));
    }
    let header_len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
    let header = bytes.get(10..10 + header_len).ok_or_else(|| bad("truncated header"))?;
    let header = std::str::from_utf8(header).map_err(|_| bad("the header is not text"))?;
    let h = Header::parse(header).map_err(|e| bad(&e))?;
    let width: usize = h
        .descr
        .strip_prefix("<U")
        .and_then(|w| w.parse().ok())
        .ok_or_else(|| bad(&format!("dtype {:?} is not <U", h.descr)))?;
    let body = &bytes[10 + header_len..];
    let [n] = h.shape.as_slice() else { return Err(bad("it is not 1-D")) };
    if width == 0 || body.len() != n * width * 4 {
        return Err(bad("its length does not match its shape"));
    }
    Ok(body
        .chunks_exact(width * 4)
        .map(|item| {
            item.chunks_exact(4)
                .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .take_while(|c| *c != 0)
                .filter_map(char::from_u32)
                .collect()
        })
        .collect())
}

fn npy_preamble(shape: &[usize], descr: &str, data_len: usize) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(ToString::to_string).collect();
    let shape = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    // Padded so that the data starts on a 64-byte boundary, as NumPy does (and mmap likes).
    let total = 10 + header.len() + 1;
    header.extend(std::iter::repeat_n(' ', total.next_multiple_of(64) - total));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data_len);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    // The header is short (a few dims), far below u16::MAX.
    out.extend_from_slice(&u16::try_from(header.len()).unwrap_or(u16::MAX).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out
}

/// The preamble and header of a version 1 `.npy` of `<f8` with `shape`, for data sent after it.
#[must_use]
pub fn npy_header(shape: &[usize]) -> Vec<u8> {
    npy_preamble(shape, "<f8", 0)
}

/// Raw little-endian f64, as `a.astype('<f8').tobytes()` gives.
pub fn read_raw(bytes: &[u8], name: &str) -> Result<Vec<f64>> {
    if !bytes.len().is_multiple_of(8) {
        return Err(not_whole_f64(bytes.len(), name));
    }
    Ok(le_f64s(bytes).collect())
}

/// The numbers as raw little-endian f64.
#[must_use]
pub fn write_raw(data: &[f64]) -> Vec<u8> {
    let mut out = Vec::with_capacity(data.len() * 8);
    for x in data {
        out.extend_from_slice(&x.to_le_bytes());
    }
    out
}

/// The dict of a `.npy` header.
struct Header {
    descr: String,
    fortran_order: bool,
    shape: Vec<usize>,
}

impl Header {
    /// Parses the Python literal NumPy writes: a dict of exactly `descr` (a string),
    /// `fortran_order` (True/False) and `shape` (a tuple of integers), in any order.
    fn parse(text: &str) -> std::result::Result<Header, String> {
        let mut p = Lit { s: text.trim_end().as_bytes(), i: 0 };
        let (mut descr, mut fortran, mut shape) = (None, None, None);
        p.expect(b'{')?;
        loop {
            p.skip_ws();
            if p.eat(b'}') {
                break;
            }
            let key = p.string()?;
            p.skip_ws();
            p.expect(b':')?;
            p.skip_ws();
            match key.as_str() {
                "descr" => descr = Some(p.string()?),
                "fortran_order" => fortran = Some(p.boolean()?),
                "shape" => shape = Some(p.tuple()?),
                k => return Err(format!("unknown header key {k:?}")),
            }
            p.skip_ws();
            if !p.eat(b',') {
                p.skip_ws();
                p.expect(b'}')?;
                break;
            }
        }
        p.skip_ws();
        if p.i != p.s.len() {
            return Err("text after the header dict".into());
        }
        match (descr, fortran, shape) {
            (Some(descr), Some(fortran_order), Some(shape)) => {
                Ok(Header { descr, fortran_order, shape })
            }
            _ => Err("the header lacks descr, fortran_order or shape".into()),
        }
    }
}

/// A cursor over the header's Python literal.
struct Lit<'a> {
    s: &'a [u8],
    i: usize,
}

impl Lit<'_> {
    fn skip_ws(&mut self) {
        while self.s.get(self.i).is_some_and(u8::is_ascii_whitespace) {
            self.i += 1;
        }
    }
    fn eat(&mut self, c: u8) -> bool {
        let hit = self.s.get(self.i) == Some(&c);
        self.i += usize::from(hit);
        hit
    }
    fn expect(&mut self, c: u8) -> std::result::Result<(), String> {
        if self.eat(c) { Ok(()) } else { Err(format!("expected {:?} in the header", c as char)) }
    }
    fn string(&mut self) -> std::result::Result<String, String> {
        let quote = match self.s.get(self.i) {
            Some(q @ (b'\'' | b'"')) => *q,
            _ => return Err("expected a quoted string in the header".into()),
        };
        self.i += 1;
        let start = self.i;
        while self.s.get(self.i).is_some_and(|c| *c != quote) {
            self.i += 1;
        }
        let text = std::str::from_utf8(&self.s[start..self.i]).map_err(|e| e.to_string())?;
        self.expect(quote)?;
        Ok(text.to_owned())
    }
    fn boolean(&mut self) -> std::result::Result<bool, String> {
        for (word, v) in [(&b"True"[..], true), (&b"False"[..], false)] {
            if self.s[self.i..].starts_with(word) {
                self.i += word.len();
                return Ok(v);
            }
        }
        Err("fortran_order is not True or False".into())
    }
    fn tuple(&mut self) -> std::result::Result<Vec<usize>, String> {
        self.expect(b'(')?;
        let mut dims = Vec::new();
        loop {
            self.skip_ws();
            if self.eat(b')') {
                return Ok(dims);
            }
            let start = self.i;
            while self.s.get(self.i).is_some_and(u8::is_ascii_digit) {
                self.i += 1;
            }
            let digits = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
            dims.push(digits.parse::<usize>().map_err(|_| "the shape is not a tuple of sizes")?);
            self.skip_ws();
            if !self.eat(b',') {
                self.skip_ws();
                self.expect(b')')?;
                return Ok(dims);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every file through a sink, cut into pieces of every size from 1 byte to the whole: the
    /// same array, or the same error, as `read_npy` (or `read_raw`) of the file at once.
    fn sink_agrees(file: &[u8], raw: bool) {
        let at_once = if raw {
            read_raw(file, "data").map(|data| Array { shape: vec![data.len()], data })
        } else {
            read_npy(file, "data")
        };
        for piece in 1..=file.len().max(1) {
            for declared in [None, Some(file.len())] {
                let mut sink =
                    if raw { Sink::raw("data", declared) } else { Sink::npy("data", declared) };
                for part in file.chunks(piece) {
                    sink.push(part);
                }
                assert_eq!(sink.received(), file.len());
                let got = sink.finish();
                match (&got, &at_once) {
                    (Ok(a), Ok(b)) => assert_eq!(a, b, "pieces of {piece}"),
                    (Err(a), Err(b)) => {
                        assert_eq!((a.code, &a.message, &a.field), (b.code, &b.message, &b.field));
                    }
                    _ => panic!("pieces of {piece}: {got:?} against {at_once:?}"),
                }
            }
        }
    }

    #[test]
    fn a_sink_reads_what_read_npy_reads_however_the_body_is_cut() {
        let good = numpy_file();
        sink_agrees(&good, false);
        sink_agrees(&good[..good.len() - 3], false);
        sink_agrees(&good[..40], false);
        sink_agrees(&good[..7], false);
        sink_agrees(b"", false);
        let mut longer = good.clone();
        longer.extend_from_slice(&[0; 8]);
        sink_agrees(&longer, false);
        let f4 = String::from_utf8_lossy(&good).replace("<f8", "<f4").into_bytes();
        sink_agrees(&f4, false);
        let fortran = String::from_utf8_lossy(&good).replace("False", "True ").into_bytes();
        sink_agrees(&fortran, false);
        let mut v2 = good.clone();
        v2[6] = 9;
        sink_agrees(&v2, false);
        let written = write_npy(&[3, 3, 3], &(0..27).map(f64::from).collect::<Vec<_>>());
        sink_agrees(&written, false);
        sink_agrees(&written[..written.len() - 8], false);
        let raw = write_raw(&[1.5, -2.0, f64::MAX]);
        sink_agrees(&raw, true);
        sink_agrees(&raw[..raw.len() - 1], true);
        sink_agrees(b"", true);
    }

    /// `np.save(f, np.arange(6, dtype='<f8').reshape(2, 3))`, as NumPy 1.26 writes it.
    fn numpy_file() -> Vec<u8> {
        let header = "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }";
        let mut h = header.to_owned();
        h.extend(std::iter::repeat_n(' ', 128 - 10 - header.len() - 1));
        h.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend_from_slice(&(h.len() as u16).to_le_bytes());
        out.extend_from_slice(h.as_bytes());
        for i in 0..6 {
            out.extend_from_slice(&f64::from(i).to_le_bytes());
        }
        out
    }

    #[test]
    fn reads_what_numpy_writes_and_writes_what_it_reads() {
        let a = read_npy(&numpy_file(), "data").unwrap();
        assert_eq!(a.shape, vec![2, 3]);
        assert_eq!(a.data, vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(write_npy(&[2, 3], &a.data), numpy_file());
    }

    #[test]
    fn versions_two_and_three_and_f32_widened_exactly() {
        let header = "{'shape': (3,), 'fortran_order': False, 'descr': '<f4'}\n";
        for v in [2u8, 3] {
            let mut f = vec![0x93, b'N', b'U', b'M', b'P', b'Y', v, 0];
            f.extend_from_slice(&(header.len() as u32).to_le_bytes());
            f.extend_from_slice(header.as_bytes());
            for x in [0.1f32, -2.5, f32::MAX] {
                f.extend_from_slice(&x.to_le_bytes());
            }
            let a = read_npy(&f, "q").unwrap();
            assert_eq!(a.shape, vec![3]);
            assert_eq!(a.data, vec![f64::from(0.1f32), -2.5, f64::from(f32::MAX)]);
        }
    }

    #[test]
    fn wrong_dtype_and_fortran_order_are_refused_by_name() {
        let f = numpy_file();
        for (from, to, says) in [
            (&b"'<f8'"[..], &b"'>f8'"[..], "dtype"),
            (b"'<f8'", b"'<i8'", "dtype"),
            (b"False", b"True ", "Fortran"),
        ] {
            let at = f.windows(from.len()).position(|w| w == from).unwrap();
            let mut bytes = f.clone();
            bytes[at..at + to.len()].copy_from_slice(to);
            let e = read_npy(&bytes, "data").unwrap_err();
            assert_eq!(e.code, ErrorCode::MalformedRequest);
            assert!(e.message.contains(says), "{}", e.message);
            assert_eq!(e.field.as_deref(), Some("data"));
        }
    }

    /// Every truncation and every single-byte corruption of a valid file is an error or a
    /// valid array, never a panic; every truncation is an error.
    #[test]
    fn truncations_and_corruptions_never_panic() {
        let f = numpy_file();
        for n in 0..f.len() {
            assert!(read_npy(&f[..n], "data").is_err(), "truncated to {n} bytes was accepted");
        }
        for i in 0..f.len() {
            for b in [0u8, b'(', b')', b',', b'9', b'\'', 0xff] {
                let mut g = f.clone();
                g[i] = b;
                let _ = read_npy(&g, "data");
            }
        }
        let z = write_npz(&[("a".into(), f.clone()), ("b".into(), f)]);
        for n in 0..z.len() {
            assert!(read_npz(&z[..n]).is_err(), "npz truncated to {n} bytes was accepted");
        }
        for i in 0..z.len() {
            let mut g = z.clone();
            g[i] ^= 0x5a;
            let _ = read_npz(&g);
        }
    }

    #[test]
    fn npz_round_trip_by_name() {
        let a = write_npy(&[1, 4], &[1.0, 0.0, 0.0, 0.0]);
        let b = write_npy(&[2, 3], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let z = write_npz(&[("quaternions".into(), a), ("vectors".into(), b)]);
        let members = read_npz(&z).unwrap();
        assert_eq!(members[0].0, "quaternions");
        assert_eq!(members[1].1.shape, vec![2, 3]);
        assert_eq!(members[1].1.data[5], 6.0);
    }

    #[test]
    fn a_huge_shape_is_an_error_not_an_allocation() {
        let header =
            "{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999, 99999999999), }\n";
        let mut f = b"\x93NUMPY\x01\x00".to_vec();
        f.extend_from_slice(&(header.len() as u16).to_le_bytes());
        f.extend_from_slice(header.as_bytes());
        assert!(read_npy(&f, "data").is_err());
    }

    /// Files written by NumPy 2.4 itself (tests/data/numpy, made with np.save, savez,
    /// savez_compressed and numpy.lib.format.write_array).
    #[test]
    fn files_numpy_wrote() {
        let a =
            read_npy(include_bytes!("../../../tests/data/numpy/arange6_2x3_f8.npy"), "d").unwrap();
        assert_eq!((a.shape, a.data), (vec![2, 3], vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]));
        assert_eq!(
            write_npy(&[2, 3], &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0]),
            include_bytes!("../../../tests/data/numpy/arange6_2x3_f8.npy")
        );
        let a = read_npy(include_bytes!("../../../tests/data/numpy/q_f4_v2.npy"), "d").unwrap();
        assert_eq!(a.data, vec![f64::from(0.1f32), -2.5, 3.0, 4.0]);
        let a = read_npy(include_bytes!("../../../tests/data/numpy/q_f8_v3.npy"), "d").unwrap();
        assert_eq!((a.shape, a.data), (vec![1, 4], vec![1.0, 0.0, 0.0, 0.0]));
        let e =
            read_npy(include_bytes!("../../../tests/data/numpy/fortran_3x3.npy"), "d").unwrap_err();
        assert!(e.message.contains("Fortran"), "{}", e.message);
        // savez writes zip64 local headers (sizes 0xFFFFFFFF) with the true sizes in the
        // central directory.
        let z = read_npz(include_bytes!("../../../tests/data/numpy/q_v.npz")).unwrap();
        assert_eq!(
            z.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>(),
            ["quaternions", "vectors"]
        );
        assert_eq!(z[1].1.shape, vec![2, 3]);
        assert_eq!(z[1].1.data, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let e = read_npz(include_bytes!("../../../tests/data/numpy/compressed.npz")).unwrap_err();
        assert!(e.message.contains("savez_compressed"), "{}", e.message);
    }

    #[test]
    fn raw_must_be_whole_f64() {
        assert_eq!(read_raw(&write_raw(&[1.5, -0.0]), "data").unwrap(), vec![1.5, -0.0]);
        assert_eq!(read_raw(&[0; 9], "data").unwrap_err().code, ErrorCode::MalformedRequest);
    }
}

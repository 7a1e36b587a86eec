//! The streaming [`Sink`]: a `.npy` or raw f64 body decoded as its pieces arrive.

use super::{Array, Header, MAGIC, data_length, not_readable, not_whole_f64, read_npy};
use crate::error::Result;
use crate::ops::wire::le_f64s;

/// A `.npy` or raw f64 body read as it arrives: the numbers of a `<f8` file go straight into
/// the `Vec<f64>` the operation gets, instead of gathering the body and then decoding it into a
/// second buffer as large. For 10⁶ matrices that is 72 MB less to allocate, fault in and copy.
/// Anything but a C-ordered `<f8` `.npy` (`<f4`, a malformed header) is gathered whole and read
/// by [`read_npy`], so every error is the one it gives.
pub struct Sink {
    name: String,
    /// The length the client declared, which bounds what is reserved up front.
    declared: Option<usize>,
    state: SinkState,
    received: usize,
}

enum SinkState {
    /// The start of a `.npy`, until its header is whole.
    Head(Vec<u8>),
    /// The numbers so far and the bytes of one cut in two by the frames; for a `.npy`, the
    /// shape its header gave and that shape's count of numbers.
    Floats { shape: Option<(Vec<usize>, usize)>, data: Vec<f64>, carry: Vec<u8> },
    /// A file [`read_npy`] reads once it is whole.
    Whole(Vec<u8>),
}

impl Sink {
    /// A sink for a `.npy` body for field `name`.
    #[must_use]
    pub fn npy(name: &str, declared: Option<usize>) -> Sink {
        Sink { name: name.to_owned(), declared, state: SinkState::Head(Vec::new()), received: 0 }
    }

    /// A sink for a raw little-endian f64 body for field `name`.
    #[must_use]
    pub fn raw(name: &str, declared: Option<usize>) -> Sink {
        let data = Vec::with_capacity(declared.unwrap_or(0) / 8);
        let state = SinkState::Floats { shape: None, data, carry: Vec::new() };
        Sink { name: name.to_owned(), declared, state, received: 0 }
    }

    /// The field the array is for.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The bytes received so far.
    #[must_use]
    pub fn received(&self) -> usize {
        self.received
    }

    /// Takes the next piece of the body.
    pub fn push(&mut self, bytes: &[u8]) {
        self.received += bytes.len();
        match &mut self.state {
            SinkState::Head(head) => {
                head.extend_from_slice(bytes);
                if let Some(state) = after_header(head, self.declared) {
                    self.state = state;
                }
            }
            SinkState::Floats { data, carry, .. } => extend_le(data, carry, bytes),
            SinkState::Whole(all) => all.extend_from_slice(bytes),
        }
    }

    /// The array, once the body has ended.
    pub fn finish(self) -> Result<Array> {
        let name = self.name.as_str();
        match self.state {
            SinkState::Head(bytes) | SinkState::Whole(bytes) => read_npy(&bytes, name),
            SinkState::Floats { shape: None, data, carry } => {
                if carry.is_empty() {
                    Ok(Array { shape: vec![data.len()], data })
                } else {
                    Err(not_whole_f64(self.received, name))
                }
            }
            SinkState::Floats { shape: Some((shape, count)), data, carry } => {
                let got = data.len() * 8 + carry.len();
                if data.len() != count || !carry.is_empty() {
                    return Err(not_readable(name, &data_length(&shape, count * 8, got)));
                }
                Ok(Array { shape, data })
            }
        }
    }
}

/// What a `.npy` sink does once `head` holds the whole header; `None` while it does not.
fn after_header(head: &mut Vec<u8>, declared: Option<usize>) -> Option<SinkState> {
    match plan(head) {
        Plan::Wait => None,
        Plan::Whole => Some(SinkState::Whole(std::mem::take(head))),
        Plan::Floats { shape, count, start } => {
            // Reserve what the client declared it sends, never what the header alone claims.
            let room = declared.unwrap_or(0).saturating_sub(start) / 8;
            let mut data = Vec::with_capacity(count.min(room));
            let mut carry = Vec::new();
            extend_le(&mut data, &mut carry, &head[start..]);
            Some(SinkState::Floats { shape: Some((shape, count)), data, carry })
        }
    }
}

/// What the start of a `.npy` body calls for.
enum Plan {
    /// Its header is not whole yet.
    Wait,
    /// Not a C-ordered `<f8` (or not a `.npy`): gather it whole for [`read_npy`].
    Whole,
    /// A C-ordered `<f8` of `shape` (`count` numbers) whose data begins at byte `start`.
    Floats { shape: Vec<usize>, count: usize, start: usize },
}

fn plan(head: &[u8]) -> Plan {
    if head.len() < 12 {
        return Plan::Wait;
    }
    if &head[..6] != MAGIC {
        return Plan::Whole;
    }
    let (header_len, at): (usize, usize) = match head[6] {
        1 => (usize::from(u16::from_le_bytes([head[8], head[9]])), 10),
        2 | 3 => {
            let n = u32::from_le_bytes([head[8], head[9], head[10], head[11]]);
            (usize::try_from(n).unwrap_or(usize::MAX), 12)
        }
        _ => return Plan::Whole,
    };
    let start = at.saturating_add(header_len);
    if head.len() < start {
        // A header is a few hundred bytes; one claiming more is left to `read_npy` to judge.
        return if header_len > 65_536 { Plan::Whole } else { Plan::Wait };
    }
    let Some(h) = std::str::from_utf8(&head[at..start]).ok().and_then(|t| Header::parse(t).ok())
    else {
        return Plan::Whole;
    };
    let count = h
        .shape
        .iter()
        .try_fold(1usize, |n, d| n.checked_mul(*d))
        .filter(|n| n.checked_mul(8).is_some());
    match count {
        Some(count) if h.descr == "<f8" && !(h.fortran_order && h.shape.len() > 1) => {
            Plan::Floats { shape: h.shape, count, start }
        }
        _ => Plan::Whole,
    }
}

/// Appends the little-endian f64 in `carry` and then `bytes` to `data`, keeping in `carry` the
/// start of a number the next piece ends.
fn extend_le(data: &mut Vec<f64>, carry: &mut Vec<u8>, mut bytes: &[u8]) {
    if !carry.is_empty() {
        let take = (8 - carry.len()).min(bytes.len());
        carry.extend_from_slice(&bytes[..take]);
        bytes = &bytes[take..];
        if let Ok(b) = <[u8; 8]>::try_from(carry.as_slice()) {
            data.push(f64::from_le_bytes(b));
            carry.clear();
        }
    }
    let whole = bytes.len() / 8 * 8;
    data.extend(le_f64s(&bytes[..whole]));
    carry.extend_from_slice(&bytes[whole..]);
}

//! `.npz`: a zip archive of `NAME.npy` members. Read through the central directory (which
//! `np.savez` always writes with the true sizes, zip64 or not), members stored or deflated
//! are both what NumPy makes (`savez` / `savez_compressed`); only stored ones are read here.

use super::{Array, malformed, read};
use crate::error::Result;

const EOCD: u32 = 0x0605_4b50;
const CENTRAL: u32 = 0x0201_4b50;
const LOCAL: u32 = 0x0403_4b50;

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(at..at + 2)?.try_into().ok()?))
}
fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}
fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
}

/// The members of an `.npz` body, by name (without `.npy`), each decoded by
/// [`read_npy`](super::read_npy).
pub fn read_npz(bytes: &[u8]) -> Result<Vec<(String, Array)>> {
    read_zip(bytes, false)
}

fn read_zip(bytes: &[u8], indices: bool) -> Result<Vec<(String, Array)>> {
    npz_members(bytes)?
        .into_iter()
        .map(|(key, data)| {
            let a = read(data, &key, indices)?;
            Ok((key, a))
        })
        .collect()
}

/// As [`read_npz`], with [`read_npy_or_indices`](super::read_npy_or_indices) for the members.
pub fn read_npz_or_indices(bytes: &[u8]) -> Result<Vec<(String, Array)>> {
    read_zip(bytes, true)
}

/// The members of an `.npz` body undecoded, by name (without `.npy`), their CRC-32 checked:
/// for a member that is not numbers (a text array of an answer,
/// [`read_npy_text`](super::read_npy_text)).
pub fn npz_members(bytes: &[u8]) -> Result<Vec<(String, &[u8])>> {
    let bad =
        |msg: &str| malformed(format!("the body is not an .npz archive this service reads: {msg}"));
    // The end record is the last 22 bytes plus a comment of at most 64 KiB.
    let from = bytes.len().saturating_sub(22 + 65_535);
    let eocd = (from..=bytes.len().saturating_sub(22))
        .rev()
        .find(|&i| u32_at(bytes, i) == Some(EOCD))
        .ok_or_else(|| bad("no end of central directory"))?;
    let entries = u16_at(bytes, eocd + 10).ok_or_else(|| bad("truncated end record"))?;
    let mut at = u32_at(bytes, eocd + 16).ok_or_else(|| bad("truncated end record"))? as usize;
    let mut out = Vec::new();
    for _ in 0..entries {
        let field = |off: usize| u32_at(bytes, at + off);
        if field(0) != Some(CENTRAL) {
            return Err(bad("a central directory entry is missing"));
        }
        let method = u16_at(bytes, at + 10).ok_or_else(|| bad("truncated entry"))?;
        let mut size = u64::from(field(20).ok_or_else(|| bad("truncated entry"))?);
        let name_len = usize::from(u16_at(bytes, at + 28).ok_or_else(|| bad("truncated entry"))?);
        let extra_len = usize::from(u16_at(bytes, at + 30).ok_or_else(|| bad("truncated entry"))?);
        let comment_len =
            usize::from(u16_at(bytes, at + 32).ok_or_else(|| bad("truncated entry"))?);
        let mut local = u64::from(field(42).ok_or_else(|| bad("truncated entry"))?);
        let name = bytes.get(at + 46..at + 46 + name_len).ok_or_else(|| bad("truncated name"))?;
        let name = std::str::from_utf8(name).map_err(|_| bad("a member name is not text"))?;
        let extra = bytes
            .get(at + 46 + name_len..at + 46 + name_len + extra_len)
            .ok_or_else(|| bad("truncated extra field"))?;
        // Zip64: the 64-bit values follow in the extra field, in this order, for each 32-bit
        // field that is all ones.
        let (uncompressed, compressed) = (field(24).unwrap_or(0), field(20).unwrap_or(0));
        let mut e = 0;
        while e + 4 <= extra.len() {
            let (id, len) =
                (u16_at(extra, e).unwrap_or(0), usize::from(u16_at(extra, e + 2).unwrap_or(0)));
            if id == 1 {
                let mut p = e + 4;
                let mut next = || {
                    let v = u64_at(extra, p);
                    p += 8;
                    v.ok_or_else(|| bad("truncated zip64 field"))
                };
                if uncompressed == u32::MAX {
                    next()?;
                }
                if compressed == u32::MAX {
                    size = next()?;
                }
                if local == u64::from(u32::MAX) {
                    local = next()?;
                }
            }
            e += 4 + len;
        }
        if method != 0 {
            return Err(bad(&format!(
                "member {name:?} is compressed (method {method}); send np.savez, not savez_compressed"
            )));
        }
        let key = name.strip_suffix(".npy").unwrap_or(name).to_owned();
        let local = usize::try_from(local)
            .ok()
            .filter(|l| *l < bytes.len())
            .ok_or_else(|| bad(&format!("member {name:?} starts past the end")))?;
        if u32_at(bytes, local) != Some(LOCAL) {
            return Err(bad(&format!("member {name:?} has no local header")));
        }
        let lname = usize::from(u16_at(bytes, local + 26).ok_or_else(|| bad("truncated"))?);
        let lextra = usize::from(u16_at(bytes, local + 28).ok_or_else(|| bad("truncated"))?);
        let start = local + 30 + lname + lextra;
        let size = usize::try_from(size).map_err(|_| bad("member too large"))?;
        let data = bytes
            .get(start..start.saturating_add(size))
            .ok_or_else(|| bad(&format!("member {name:?} is truncated")))?;
        let crc = field(16).ok_or_else(|| bad("truncated entry"))?;
        if crc32fast::hash(data) != crc {
            return Err(bad(&format!("member {name:?} fails its CRC-32 check")));
        }
        out.push((key, data));
        at += 46 + name_len + extra_len + comment_len;
    }
    Ok(out)
}

/// An `.npz` (stored, no zip64: answers are bounded far below 4 GiB) of the given members.
#[must_use]
pub fn write_npz(members: &[(String, Vec<u8>)]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut central = Vec::new();
    for (name, data) in members {
        let file = format!("{name}.npy");
        let crc = crc32fast::hash(data);
        let offset = out.len() as u32;
        let size = data.len() as u32;
        // Version needed 2.0, no flags, stored, no time (1980-01-01).
        let common = |v: &mut Vec<u8>| {
            v.extend_from_slice(&20u16.to_le_bytes());
            v.extend_from_slice(&0u16.to_le_bytes());
            v.extend_from_slice(&0u16.to_le_bytes());
            v.extend_from_slice(&0u16.to_le_bytes());
            v.extend_from_slice(&0x21u16.to_le_bytes());
            v.extend_from_slice(&crc.to_le_bytes());
            v.extend_from_slice(&size.to_le_bytes());
            v.extend_from_slice(&size.to_le_bytes());
            v.extend_from_slice(&(file.len() as u16).to_le_bytes());
            v.extend_from_slice(&0u16.to_le_bytes());
        };
        out.extend_from_slice(&LOCAL.to_le_bytes());
        common(&mut out);
        out.extend_from_slice(file.as_bytes());
        out.extend_from_slice(data);
        central.extend_from_slice(&CENTRAL.to_le_bytes());
        central.extend_from_slice(&20u16.to_le_bytes());
        common(&mut central);
        central.extend_from_slice(&[0; 6]); // comment length, disk, internal attributes
        central.extend_from_slice(&0u32.to_le_bytes()); // external attributes
        central.extend_from_slice(&offset.to_le_bytes());
        central.extend_from_slice(file.as_bytes());
    }
    let cd_offset = out.len() as u32;
    let cd_len = central.len() as u32;
    out.extend_from_slice(&central);
    out.extend_from_slice(&EOCD.to_le_bytes());
    out.extend_from_slice(&[0; 4]);
    let n = members.len() as u16;
    out.extend_from_slice(&n.to_le_bytes());
    out.extend_from_slice(&n.to_le_bytes());
    out.extend_from_slice(&cd_len.to_le_bytes());
    out.extend_from_slice(&cd_offset.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out
}

//! Serialized FMU states: a versioned, checksummed envelope around the bincode encoding
//! of a [`Snapshot`].
//!
//! Layout (little endian):
//! `magic "QFMUSTAT" | format version u32 | model identifier (u16 length + bytes) |
//!  GUID (u16 length + bytes) | payload length u64 | payload | FNV-1a 64 of all before`.
//! Every field is checked on the way in: truncated, corrupted bytes, a state of another
//! FMU or of another build of this one are refused with a message, never undefined
//! behaviour.

use super::state_machine::MachineState;
use bincode::Options;
use serde::{Deserialize, Serialize};

const MAGIC: &[u8; 8] = b"QFMUSTAT";
/// Bumped whenever the layout of any model's state changes.
/// 2: the plant's expansion references and the generator's held normal.
/// 3: the charger's `flown`, the controller's no-plant detection.
/// 4: the mission automaton's mode machine (mode, time in mode, transition count) and its
///    return policy's state (voltage filter or thrust reserve) as one enum.
pub const FORMAT_VERSION: u32 = 4;

/// Everything an instance needs to continue exactly where it was.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Snapshot<M> {
    pub machine: MachineState,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub tunables_changed: bool,
    pub model: M,
}

fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn options(limit: u64) -> impl Options {
    bincode::DefaultOptions::new()
        .with_fixint_encoding()
        .with_little_endian()
        .with_limit(limit)
}

fn push_str(out: &mut Vec<u8>, s: &str) {
    let len = u16::try_from(s.len()).expect("identifier shorter than 64 KiB");
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

pub fn encode<M: Serialize>(
    snapshot: &Snapshot<M>,
    identifier: &str,
    guid: &str,
) -> Result<Vec<u8>, String> {
    let payload = options(u64::MAX)
        .serialize(snapshot)
        .map_err(|e| format!("cannot serialize the FMU state: {e}"))?;
    let mut out = Vec::with_capacity(payload.len() + 96);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    push_str(&mut out, identifier);
    push_str(&mut out, guid);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let sum = fnv1a(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    Ok(out)
}

struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let end = self.pos.checked_add(n).filter(|e| *e <= self.bytes.len());
        let Some(end) = end else {
            return Err(format!(
                "serialized FMU state is truncated: {} bytes, ended inside the {what}",
                self.bytes.len()
            ));
        };
        let s = &self.bytes[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn u16(&mut self, what: &str) -> Result<u16, String> {
        Ok(u16::from_le_bytes(
            self.take(2, what)?.try_into().expect("2 bytes"),
        ))
    }
    fn str(&mut self, what: &str) -> Result<&'a str, String> {
        let n = self.u16(what)? as usize;
        std::str::from_utf8(self.take(n, what)?).map_err(|_| format!("the {what} is not UTF-8"))
    }
}

pub fn decode<M: for<'de> Deserialize<'de>>(
    bytes: &[u8],
    identifier: &str,
    guid: &str,
) -> Result<Snapshot<M>, String> {
    let mut c = Cursor { bytes, pos: 0 };
    if c.take(8, "magic number")? != MAGIC {
        return Err(
            "these bytes are not a serialized FMU state of this library (bad magic number)".into(),
        );
    }
    let version = u32::from_le_bytes(c.take(4, "format version")?.try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(format!(
            "serialized FMU state has format version {version}, this FMU reads version {FORMAT_VERSION}"
        ));
    }
    let id = c.str("model identifier")?;
    if id != identifier {
        return Err(format!(
            "serialized FMU state belongs to {id}, not to {identifier}"
        ));
    }
    let their_guid = c.str("GUID")?;
    if their_guid != guid {
        return Err(format!(
            "serialized FMU state was made by a build with GUID {their_guid}, this FMU is {guid}"
        ));
    }
    let len = u64::from_le_bytes(c.take(8, "payload length")?.try_into().expect("8 bytes"));
    let len = usize::try_from(len).map_err(|_| "payload length too large".to_string())?;
    let payload = c.take(len, "payload")?;
    let body_end = c.pos;
    let sum = u64::from_le_bytes(c.take(8, "checksum")?.try_into().expect("8 bytes"));
    if c.pos != bytes.len() {
        return Err(format!(
            "serialized FMU state has {} unexpected bytes after its end",
            bytes.len() - c.pos
        ));
    }
    if fnv1a(&bytes[..body_end]) != sum {
        return Err("serialized FMU state is corrupted (checksum mismatch)".into());
    }
    options(len as u64)
        .reject_trailing_bytes()
        .deserialize(payload)
        .map_err(|e| format!("serialized FMU state cannot be decoded: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap() -> Snapshot<Vec<f64>> {
        Snapshot {
            machine: MachineState::StepComplete,
            time: 1.25,
            start_time: 0.0,
            stop_time: Some(10.0),
            tunables_changed: false,
            model: vec![1.0, f64::MIN_POSITIVE, -0.0],
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let b = encode(&snap(), "M", "{g}").unwrap();
        let s: Snapshot<Vec<f64>> = decode(&b, "M", "{g}").unwrap();
        assert_eq!(s.time, 1.25);
        assert_eq!(s.model[2].to_bits(), (-0.0f64).to_bits());
    }

    #[test]
    fn every_damage_is_refused_with_a_reason() {
        let b = encode(&snap(), "M", "{g}").unwrap();
        for n in 0..b.len() {
            let e = decode::<Vec<f64>>(&b[..n], "M", "{g}").unwrap_err();
            assert!(e.contains("truncated") || e.contains("magic"), "{n}: {e}");
        }
        for i in 0..b.len() {
            let mut c = b.clone();
            c[i] ^= 0x40;
            assert!(
                decode::<Vec<f64>>(&c, "M", "{g}").is_err(),
                "flip at {i} accepted"
            );
        }
        assert!(decode::<Vec<f64>>(&b, "N", "{g}")
            .unwrap_err()
            .contains("belongs to M"));
        assert!(decode::<Vec<f64>>(&b, "M", "{h}")
            .unwrap_err()
            .contains("GUID"));
        let mut long = b.clone();
        long.push(0);
        assert!(decode::<Vec<f64>>(&long, "M", "{g}")
            .unwrap_err()
            .contains("after its end"));
    }
}

//! The binary encoding of a checkpoint: named, typed columns in a fixed order, little-endian, so
//! that a state read back is the state written bit for bit, and a checkpoint from another build
//! (a column added, renamed or resized) is refused by name instead of being misread.
//!
//! Each entry is: name length (u16), name (UTF-8), type tag (u8), count (u64), then the values.

use nalgebra::SVector;
use std::fmt;

/// Why a checkpoint does not read back.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("checkpoint: {0}")]
pub struct StateError(pub String);

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Tag {
    F64 = 1,
    U64 = 2,
    U8 = 3,
    U16 = 4,
}

impl fmt::Display for Tag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self {
            Tag::F64 => "f64",
            Tag::U64 => "u64",
            Tag::U8 => "u8",
            Tag::U16 => "u16",
        };
        f.write_str(name)
    }
}

/// Appends named columns to a byte buffer.
#[derive(Default)]
pub struct StateWriter {
    bytes: Vec<u8>,
}

impl StateWriter {
    /// An empty checkpoint.
    pub fn new() -> Self {
        StateWriter::default()
    }

    /// The encoded checkpoint.
    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }

    fn header(&mut self, name: &str, tag: Tag, count: usize) {
        self.bytes
            .extend_from_slice(&(name.len() as u16).to_le_bytes());
        self.bytes.extend_from_slice(name.as_bytes());
        self.bytes.push(tag as u8);
        self.bytes.extend_from_slice(&(count as u64).to_le_bytes());
    }

    /// A column of floats.
    pub fn f64s(&mut self, name: &str, values: impl ExactSizeIterator<Item = f64>) {
        self.header(name, Tag::F64, values.len());
        for v in values {
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
    }

    /// A column of unsigned integers.
    pub fn u64s(&mut self, name: &str, values: impl ExactSizeIterator<Item = u64>) {
        self.header(name, Tag::U64, values.len());
        for v in values {
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
    }

    /// A column of bytes (flags, kinds).
    pub fn u8s(&mut self, name: &str, values: impl ExactSizeIterator<Item = u8>) {
        self.header(name, Tag::U8, values.len());
        self.bytes.extend(values);
    }

    /// A column of 16-bit indices (materials, bodies).
    pub fn u16s(&mut self, name: &str, values: impl ExactSizeIterator<Item = u16>) {
        self.header(name, Tag::U16, values.len());
        for v in values {
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
    }

    /// A column of N-vectors, flattened (the components of each vector in turn).
    pub fn vectors<const N: usize>(&mut self, name: &str, v: &[SVector<f64, N>]) {
        self.header(name, Tag::F64, v.len() * N);
        for x in v {
            for c in x.iter() {
                self.bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
    }

    /// A column of flags.
    pub fn flags(&mut self, name: &str, v: &[bool]) {
        self.u8s(name, v.iter().map(|&b| b as u8));
    }

    /// One float.
    pub fn f64(&mut self, name: &str, value: f64) {
        self.f64s(name, std::iter::once(value));
    }

    /// One unsigned integer.
    pub fn u64(&mut self, name: &str, value: u64) {
        self.u64s(name, std::iter::once(value));
    }
}

/// Reads the columns of a checkpoint back, in the order they were written.
pub struct StateReader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> StateReader<'a> {
    /// A reader at the start of `bytes`.
    pub fn new(bytes: &'a [u8]) -> Self {
        StateReader { bytes, at: 0 }
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], StateError> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or_else(|| StateError(format!("ends inside `{what}`")))?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }

    /// The next column's values as raw bytes, after checking its name and type.
    fn column(&mut self, name: &str, tag: Tag, width: usize) -> Result<&'a [u8], StateError> {
        let len = u16::from_le_bytes(self.take(2, name)?.try_into().unwrap_or([0; 2])) as usize;
        let found = std::str::from_utf8(self.take(len, name)?).unwrap_or("?");
        if found != name {
            return Err(StateError(format!(
                "expected `{name}`, found `{found}` (written by another version of isph?)"
            )));
        }
        let t = self.take(1, name)?[0];
        if t != tag as u8 {
            return Err(StateError(format!("`{name}` is not of type {tag}")));
        }
        let count = u64::from_le_bytes(self.take(8, name)?.try_into().unwrap_or([0; 8]));
        let bytes = usize::try_from(count)
            .ok()
            .and_then(|c| c.checked_mul(width))
            .ok_or_else(|| StateError(format!("`{name}` is too long")))?;
        self.take(bytes, name)
    }

    /// A column of floats.
    pub fn f64s(&mut self, name: &str) -> Result<Vec<f64>, StateError> {
        let raw = self.column(name, Tag::F64, 8)?;
        Ok(raw
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
            .collect())
    }

    /// A column of unsigned integers.
    pub fn u64s(&mut self, name: &str) -> Result<Vec<u64>, StateError> {
        let raw = self.column(name, Tag::U64, 8)?;
        Ok(raw
            .chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
            .collect())
    }

    /// A column of bytes.
    pub fn u8s(&mut self, name: &str) -> Result<Vec<u8>, StateError> {
        Ok(self.column(name, Tag::U8, 1)?.to_vec())
    }

    /// A column of 16-bit indices.
    pub fn u16s(&mut self, name: &str) -> Result<Vec<u16>, StateError> {
        let raw = self.column(name, Tag::U16, 2)?;
        Ok(raw
            .chunks_exact(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]))
            .collect())
    }

    /// A column of N-vectors ([`StateWriter::vectors`]).
    pub fn vectors<const N: usize>(
        &mut self,
        name: &str,
    ) -> Result<Vec<SVector<f64, N>>, StateError> {
        let values = self.f64s(name)?;
        if values.len() % N != 0 {
            return Err(StateError(format!(
                "`{name}` is not a column of {N}-vectors"
            )));
        }
        Ok(values
            .chunks_exact(N)
            .map(SVector::<f64, N>::from_column_slice)
            .collect())
    }

    /// A column of flags.
    pub fn flags(&mut self, name: &str) -> Result<Vec<bool>, StateError> {
        Ok(self.u8s(name)?.into_iter().map(|b| b != 0).collect())
    }

    /// One float.
    pub fn f64(&mut self, name: &str) -> Result<f64, StateError> {
        one(name, self.f64s(name)?)
    }

    /// One unsigned integer.
    pub fn u64(&mut self, name: &str) -> Result<u64, StateError> {
        one(name, self.u64s(name)?)
    }

    /// A column that must have `n` entries.
    pub fn sized<T>(name: &str, values: Vec<T>, n: usize) -> Result<Vec<T>, StateError> {
        if values.len() == n {
            Ok(values)
        } else {
            Err(StateError(format!(
                "`{name}` has {} entries, expected {n}",
                values.len()
            )))
        }
    }

    /// True when every byte has been read.
    pub fn at_end(&self) -> bool {
        self.at == self.bytes.len()
    }
}

fn one<T: Copy>(name: &str, v: Vec<T>) -> Result<T, StateError> {
    match v.as_slice() {
        [x] => Ok(*x),
        _ => Err(StateError(format!("`{name}` is not a single value"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_read_back_bit_for_bit_and_a_wrong_name_is_refused() {
        let floats = [0.1, -0.0, f64::MIN_POSITIVE, 1.0 / 3.0, f64::NAN];
        let mut w = StateWriter::new();
        w.f64s("x", floats.iter().copied());
        w.u8s("kind", [3u8, 0, 5].into_iter());
        w.u16s("body", [7u16, 65535].into_iter());
        w.u64("step", 12345);
        let bytes = w.into_bytes();
        let mut r = StateReader::new(&bytes);
        let back = r.f64s("x").unwrap();
        assert!(
            floats
                .iter()
                .zip(&back)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        assert_eq!(r.u8s("kind").unwrap(), vec![3, 0, 5]);
        assert_eq!(r.u16s("body").unwrap(), vec![7, 65535]);
        assert_eq!(r.u64("step").unwrap(), 12345);
        assert!(r.at_end());
        let mut r = StateReader::new(&bytes);
        let e = r.f64s("v").unwrap_err();
        assert!(e.0.contains("expected `v`, found `x`"), "{e}");
        let mut r = StateReader::new(&bytes[..bytes.len() - 3]);
        r.f64s("x").unwrap();
        r.u8s("kind").unwrap();
        r.u16s("body").unwrap();
        assert!(r.u64("step").unwrap_err().0.contains("ends inside `step`"));
    }
}

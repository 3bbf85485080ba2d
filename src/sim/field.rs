//! Grid fields placed so that no two of them share their low 12 address bits.
//!
//! Large `Vec`s come from `mmap` and all start at the same offset within a 4 KiB page. The
//! kernel streams a dozen such arrays at the same index, so every load and store would then
//! alias in the low address bits, which the load/store unit uses to guess memory dependencies
//! (4K aliasing) and the L1 uses to pick a set. Each field is therefore placed at its own
//! multiple of 320 bytes (5 cache lines) modulo 4 KiB, 64-byte aligned; see
//! docs/performance.md for what this bought.

use std::ops::{Deref, DerefMut};

const PAGE: usize = 4096;
const STAGGER: usize = 320;
const PAD: usize = PAGE / 8;

/// A field of `f64` over the padded grid; dereferences to a slice of `len` values.
pub struct Field {
    buf: Vec<f64>,
    off: usize,
    len: usize,
    slot: usize,
}

impl Field {
    /// `len` copies of `value`, placed at slot `slot` (fields of one simulation take
    /// different slots).
    pub fn filled(len: usize, value: f64, slot: usize) -> Field {
        let buf = vec![value; len + PAD];
        let base = buf.as_ptr() as usize;
        let want = (slot * STAGGER) % PAGE;
        // `base` is at least 8-byte aligned, so the shift is a whole number of values.
        let off = ((want + PAGE - base % PAGE) % PAGE) / 8;
        Field {
            buf,
            off,
            len,
            slot,
        }
    }

    /// A copy of `values` at slot `slot`.
    pub fn from_slice(values: &[f64], slot: usize) -> Field {
        let mut f = Field::filled(values.len(), 0.0, slot);
        f.copy_from_slice(values);
        f
    }
}

impl Clone for Field {
    fn clone(&self) -> Field {
        Field::from_slice(self, self.slot)
    }
}

impl std::fmt::Debug for Field {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Field")
            .field("len", &self.len)
            .field("slot", &self.slot)
            .finish()
    }
}

impl Deref for Field {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.buf[self.off..self.off + self.len]
    }
}

impl DerefMut for Field {
    fn deref_mut(&mut self) -> &mut [f64] {
        &mut self.buf[self.off..self.off + self.len]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_staggered_and_aligned() {
        let fields: Vec<Field> = (0..12).map(|k| Field::filled(300_000, 1.5, k)).collect();
        let mut low: Vec<usize> = fields.iter().map(|f| f.as_ptr() as usize % PAGE).collect();
        for f in &fields {
            assert_eq!(f.len(), 300_000);
            assert!(f.iter().all(|&v| v == 1.5));
            assert_eq!(f.as_ptr() as usize % 64, 0);
        }
        low.sort_unstable();
        low.dedup();
        assert_eq!(low.len(), 12, "two fields share their page offset");
        let c = fields[3].clone();
        assert_eq!(
            c.as_ptr() as usize % PAGE,
            fields[3].as_ptr() as usize % PAGE
        );
        assert_eq!(&c[..], &fields[3][..]);
    }
}

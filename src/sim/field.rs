//! Grid fields: one memory arena per simulation, placed so that no two fields share their low
//! 12 address bits, and backed by transparent huge pages where the kernel grants them.
//!
//! - **4K aliasing.** Separately allocated large arrays all start at the same offset within a
//!   4 KiB page. The kernel streams a dozen of them at the same index, so every load and store
//!   would alias in the low address bits, which the load/store unit uses to guess memory
//!   dependencies and the L1 uses to pick a set. Field k therefore starts at (320 k mod 4096)
//!   bytes past a page boundary (5 cache lines apart), 64-byte aligned.
//! - **Page faults.** A fresh field is zero pages that the kernel maps on first touch, one
//!   4 KiB page per fault: 3,600 faults for the paper model's twelve fields, a large part of a
//!   Dakota evaluation's set-up (docs/performance.md). The fields of one simulation share one
//!   anonymous mapping, aligned to 2 MiB and madvised `MADV_HUGEPAGE` on Linux, so the kernel
//!   can map it 2 MiB at a time. The advice is only a hint: without it the fields work the same.

use std::ops::{Deref, DerefMut};
use std::sync::Arc;

const PAGE: usize = 4096;
const STAGGER: usize = 320;
/// The alignment of an arena: one transparent huge page on x86-64 and aarch64 (4 KiB base).
const HUGE: usize = 2 << 20;

/// One zero-initialised allocation holding fields; freed when its last field is dropped.
struct Arena {
    ptr: *mut u8,
    /// Bytes reserved at `ptr` (what `unmap` releases).
    size: usize,
    /// Offset of the first 2 MiB boundary at or after `ptr`, where the fields begin.
    start: usize,
}

// SAFETY: the arena is plain memory owned by this value; the fields hand out disjoint ranges
// of it, and no interior pointer is shared except through those fields' borrow rules.
unsafe impl Send for Arena {}
unsafe impl Sync for Arena {}

impl Arena {
    /// `bytes` zeroed bytes, 2 MiB-aligned.
    fn zeroed(bytes: usize) -> Arena {
        let size = bytes + HUGE;
        let ptr = map_zeroed(size);
        let start = (HUGE - ptr as usize % HUGE) % HUGE;
        // SAFETY: [ptr + start, ptr + start + bytes) lies within the `size` bytes mapped.
        unsafe { advise_huge(ptr.add(start), bytes) };
        Arena { ptr, size, start }
    }
}

impl Drop for Arena {
    fn drop(&mut self) {
        // SAFETY: `ptr` and `size` are exactly what `map_zeroed` returned and reserved.
        unsafe { unmap(self.ptr, self.size) }
    }
}

#[cfg(unix)]
fn map_zeroed(size: usize) -> *mut u8 {
    // SAFETY: an anonymous private mapping with no address hint; the result is checked.
    let p = unsafe {
        libc::mmap(
            std::ptr::null_mut(),
            size,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
            -1,
            0,
        )
    };
    if p == libc::MAP_FAILED {
        std::alloc::handle_alloc_error(layout(size));
    }
    p.cast()
}

#[cfg(unix)]
unsafe fn unmap(ptr: *mut u8, size: usize) {
    // SAFETY (caller): `ptr`/`size` describe a mapping made by `map_zeroed`.
    unsafe { libc::munmap(ptr.cast(), size) };
}

#[cfg(not(unix))]
fn map_zeroed(size: usize) -> *mut u8 {
    // SAFETY: the layout has a non-zero size.
    let p = unsafe { std::alloc::alloc_zeroed(layout(size)) };
    if p.is_null() {
        std::alloc::handle_alloc_error(layout(size));
    }
    p
}

#[cfg(not(unix))]
unsafe fn unmap(ptr: *mut u8, size: usize) {
    // SAFETY (caller): `ptr` came from `alloc_zeroed` with this layout.
    unsafe { std::alloc::dealloc(ptr, layout(size)) };
}

fn layout(size: usize) -> std::alloc::Layout {
    std::alloc::Layout::from_size_align(size.max(1), PAGE).expect("field arena layout")
}

#[cfg(target_os = "linux")]
unsafe fn advise_huge(ptr: *mut u8, bytes: usize) {
    // A hint: EINVAL (no THP support) or any other failure leaves ordinary pages.
    // SAFETY (caller): the range lies within one mapping made by `map_zeroed`.
    unsafe { libc::madvise(ptr.cast(), bytes, libc::MADV_HUGEPAGE) };
}

#[cfg(not(target_os = "linux"))]
unsafe fn advise_huge(_ptr: *mut u8, _bytes: usize) {}

/// A field of `f64` over the padded grid; dereferences to a slice of `len` values.
pub struct Field {
    ptr: *mut f64,
    len: usize,
    slot: usize,
    _arena: Arc<Arena>,
}

// SAFETY: a field owns its range of the arena exclusively (like a `Vec<f64>`), and the arena is
// kept alive by the `Arc`.
unsafe impl Send for Field {}
unsafe impl Sync for Field {}

impl Field {
    /// Fields of `len` values each, field k filled with `fills[k]` and placed at slot k (its
    /// 4K-aliasing offset), all in one arena.
    pub fn set(len: usize, fills: &[f64]) -> Vec<Field> {
        Field::set_at(len, fills.iter().copied().enumerate())
    }

    /// `len` copies of `value`, at slot `slot`, in an arena of its own.
    pub fn filled(len: usize, value: f64, slot: usize) -> Field {
        Field::set_at(len, [(slot, value)])
            .pop()
            .expect("one field")
    }

    /// A copy of `values` at slot `slot`.
    pub fn from_slice(values: &[f64], slot: usize) -> Field {
        let mut f = Field::filled(values.len(), 0.0, slot);
        f.copy_from_slice(values);
        f
    }

    fn set_at(len: usize, slots: impl IntoIterator<Item = (usize, f64)>) -> Vec<Field> {
        let slots: Vec<(usize, f64)> = slots.into_iter().collect();
        // Each field takes whole pages plus one spare page for its stagger.
        let stride = (len * 8).div_ceil(PAGE) * PAGE + PAGE;
        let arena = Arc::new(Arena::zeroed(stride * slots.len()));
        slots
            .iter()
            .enumerate()
            .map(|(k, &(slot, value))| {
                let off = arena.start + k * stride + (slot * STAGGER) % PAGE;
                // SAFETY: off + 8 len ≤ start + (k + 1) stride ≤ the arena's size, and the
                // offset is 64-byte aligned within a page-aligned start.
                let ptr = unsafe { arena.ptr.add(off) }.cast::<f64>();
                let mut f = Field {
                    ptr,
                    len,
                    slot,
                    _arena: Arc::clone(&arena),
                };
                // The arena is zeroed; only other fill values are written.
                if value.to_bits() != 0 {
                    f.fill(value);
                }
                f
            })
            .collect()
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
        // SAFETY: `ptr` points to `len` initialised (zeroed or filled) f64s that this field
        // alone may access, kept alive by `_arena`.
        unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
    }
}

impl DerefMut for Field {
    fn deref_mut(&mut self) -> &mut [f64] {
        // SAFETY: as in `deref`, and `&mut self` makes the access exclusive.
        unsafe { std::slice::from_raw_parts_mut(self.ptr, self.len) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_staggered_aligned_and_disjoint() {
        let fills: Vec<f64> = (0..12).map(|k| 1.5 * k as f64).collect();
        let mut fields = Field::set(300_000, &fills);
        let mut low: Vec<usize> = fields.iter().map(|f| f.as_ptr() as usize % PAGE).collect();
        for (k, f) in fields.iter().enumerate() {
            assert_eq!(f.len(), 300_000);
            assert!(f.iter().all(|&v| v == fills[k]), "field {k} not filled");
            assert_eq!(f.as_ptr() as usize % 64, 0);
        }
        low.sort_unstable();
        low.dedup();
        assert_eq!(low.len(), 12, "two fields share their page offset");
        // Writing every value of one field changes no other.
        for v in fields[4].iter_mut() {
            *v = -7.0;
        }
        for (k, f) in fields.iter().enumerate() {
            let want = if k == 4 { -7.0 } else { fills[k] };
            assert!(f.iter().all(|&v| v == want), "field {k} overwritten");
        }
        let c = fields[3].clone();
        assert_eq!(
            c.as_ptr() as usize % PAGE,
            fields[3].as_ptr() as usize % PAGE
        );
        assert_eq!(&c[..], &fields[3][..]);
        // The clone outlives the set it was copied from.
        drop(fields);
        assert!(c.iter().all(|&v| v == 4.5));
    }

    #[test]
    fn empty_and_single_fields_work() {
        let e = Field::filled(0, 1.0, 0);
        assert!(e.is_empty());
        let f = Field::from_slice(&[1.0, 2.0, 3.0], 7);
        assert_eq!(&f[..], &[1.0, 2.0, 3.0]);
        assert_eq!(f.as_ptr() as usize % PAGE, (7 * STAGGER) % PAGE);
    }
}

//! Memory hints for the big buffers a call fills once (a map's features read from a file,
//! its cost map, the grid search's copy of the map, a one-to-all search's distances), and
//! [`F32Array`], a float32 array that is either owned or read in place from a mapped file.
//!
//! A fresh buffer of tens of MiB costs one page fault per 4 KiB page when it is first
//! written — on a 1024² map with four features about 10 000 faults, a third of `mmp plan`'s
//! time as a whole process. Backed by 2 MiB transparent huge pages it costs one per 2 MiB.
//! Linux gives them to regions marked with `madvise(MADV_HUGEPAGE)` under its default
//! `madvise` policy (`/sys/kernel/mm/transparent_hugepage/enabled`); the mark must come
//! before the pages are touched. Everywhere else, and when the kernel declines, nothing
//! changes: this is a hint with no effect on any value.

/// Buffers smaller than this are left alone: they hold at most one whole 2 MiB page.
const LARGE: usize = 4 << 20;

/// A vector with room for `n` elements whose buffer the kernel is asked to back with
/// transparent huge pages (see the module documentation).
pub fn vec_with_huge_pages<T>(n: usize) -> Vec<T> {
    let mut v = Vec::new();
    reserve_huge(&mut v, n);
    v
}

/// Makes room for `n` elements in `v` (empty or not), asking for huge pages when that
/// takes a new buffer of at least 4 MiB, and mapping its pages at once (for a caller that
/// fills all `n` next).
pub fn reserve_huge<T>(v: &mut Vec<T>, n: usize) {
    let before = v.capacity();
    v.reserve(n.saturating_sub(v.len()));
    if v.capacity() != before {
        advise(v);
    }
}

#[cfg(target_os = "linux")]
fn advise<T>(v: &Vec<T>) {
    let bytes = v.capacity().saturating_mul(std::mem::size_of::<T>());
    if bytes < LARGE {
        return;
    }
    const PAGE: usize = 4096;
    let start = v.as_ptr() as usize;
    let first = start.div_ceil(PAGE) * PAGE;
    let end = (start + bytes) / PAGE * PAGE;
    if end > first {
        let (addr, len) = (first as *mut libc::c_void, end - first);
        // SAFETY: both calls concern the pages of [first, end), which lie inside this
        // vector's allocation: MADV_HUGEPAGE changes how the kernel backs them,
        // MADV_POPULATE_WRITE maps them now (zeroed, as a first write would) in one call
        // instead of one fault per 4 KiB page where no huge page fits (the caller fills the
        // whole buffer next). Neither moves or changes data the program sees; their
        // failure (an old kernel, THP disabled) is harmless, hence ignored.
        unsafe {
            libc::madvise(addr, len, libc::MADV_HUGEPAGE);
            libc::madvise(addr, len, libc::MADV_POPULATE_WRITE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise<T>(_: &Vec<T>) {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hints_change_no_value() {
        // a fresh buffer well over the threshold, filled after the hint
        let mut v: Vec<u64> = vec_with_huge_pages(3 << 20);
        assert!(v.capacity() >= 3 << 20);
        v.extend(0..3 << 20);
        assert!(v.iter().enumerate().all(|(i, &x)| x == i as u64));
        // a buffer that grows: the data copied into the new one survive its hint
        reserve_huge(&mut v, 5 << 20);
        assert!(v.capacity() >= 5 << 20);
        assert!(v.iter().enumerate().all(|(i, &x)| x == i as u64));
        // enough room already: nothing happens
        let cap = v.capacity();
        reserve_huge(&mut v, 1 << 20);
        assert_eq!(v.capacity(), cap);
        // small buffers are left alone
        let mut w: Vec<u8> = vec_with_huge_pages(10);
        w.extend_from_slice(b"0123456789");
        assert_eq!(&w, b"0123456789");
    }
}

/// A read-only float32 array: an owned vector, or the little-endian float32 data of a
/// memory-mapped file read in place (no copy, no fresh pages to fill). Dereferences to
/// `[f32]`; clones share a mapping.
#[derive(Clone)]
pub struct F32Array(Repr);

#[derive(Clone)]
enum Repr {
    Owned(Vec<f32>),
    Mapped {
        map: std::sync::Arc<memmap2::Mmap>,
        start: usize,
        len: usize,
    },
}

impl F32Array {
    /// The `len` values stored from byte `start` of `map` in little-endian float32, read in
    /// place; `None` when they do not fit in the map, are not 4-byte aligned, or the machine
    /// is big-endian (the caller then reads them into a vector).
    pub fn mapped(map: std::sync::Arc<memmap2::Mmap>, start: usize, len: usize) -> Option<Self> {
        if cfg!(target_endian = "big") {
            return None;
        }
        let bytes = map.get(start..start.checked_add(len.checked_mul(4)?)?)?;
        bytemuck::try_cast_slice::<u8, f32>(bytes).ok()?;
        Some(F32Array(Repr::Mapped { map, start, len }))
    }

    /// Whether the values are read in place from a mapped file.
    pub fn is_mapped(&self) -> bool {
        matches!(self.0, Repr::Mapped { .. })
    }

    /// The values.
    #[inline]
    pub fn as_slice(&self) -> &[f32] {
        match &self.0 {
            Repr::Owned(v) => v,
            // checked in `mapped`: in bounds and aligned
            Repr::Mapped { map, start, len } => bytemuck::cast_slice(&map[*start..start + 4 * len]),
        }
    }
}

impl From<Vec<f32>> for F32Array {
    fn from(v: Vec<f32>) -> Self {
        F32Array(Repr::Owned(v))
    }
}

impl std::ops::Deref for F32Array {
    type Target = [f32];
    #[inline]
    fn deref(&self) -> &[f32] {
        self.as_slice()
    }
}

impl PartialEq for F32Array {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

impl std::fmt::Debug for F32Array {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("F32Array")
            .field("len", &self.len())
            .field("mapped", &self.is_mapped())
            .finish()
    }
}

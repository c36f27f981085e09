//! A global allocator for programs that build large scenes: the system's, asking Linux for
//! transparent huge pages on large blocks.
//!
//! Loading a large mesh touches a few hundred megabytes of fresh memory (the file's text, the
//! parser's lists, the BVH's references, the mesh's arrays). Each new 4 KiB page costs a page
//! fault, and loading `benches/scenes/mesh-1m.toml` took 77,000 of them: a quarter of the
//! load's CPU time was the kernel's. With 2 MiB pages a block of 56 MB faults 28 times instead
//! of 14,000. Linux gives such pages to memory that asks for them (`madvise(MADV_HUGEPAGE)`)
//! when `/sys/kernel/mm/transparent_hugepage/enabled` is `madvise`, Debian's default, or
//! `always`; with `never` the advice is kept and ignored. BENCHMARKS.md has the figures.
//!
//! A library does not choose its program's allocator, so nothing here is in force until a
//! program names it:
//!
//! ```
//! #[global_allocator]
//! static ALLOCATOR: illum::memory::HugePages = illum::memory::HugePages;
//!
//! let v = vec![0u8; 8 << 20]; // 8 MiB: its whole 2 MiB pages are advised
//! assert_eq!(v.len(), 8 << 20);
//! ```
//!
//! The `illum` command does. On other systems [`HugePages`] is the system allocator.

use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks of at least this many bytes are advised: two huge pages, so that even a block that
/// starts just past a 2 MiB boundary holds one whole huge page.
pub const LARGE_BLOCK: usize = 2 * HUGE_PAGE;

/// The size of an x86-64 (and arm64 4 KiB-granule) transparent huge page: 2 MiB.
pub const HUGE_PAGE: usize = 2 << 20;

/// The system allocator ([`System`]), with every block of [`LARGE_BLOCK`] bytes or more
/// advised for transparent huge pages on Linux (see the [module](self) docs). What it hands
/// out, and when it frees it, is exactly [`System`]'s.
#[derive(Clone, Copy, Debug, Default)]
pub struct HugePages;

/// The whole huge pages inside the block of `len` bytes at address `start`: the first 2 MiB
/// boundary at or after `start` up to the last at or before `start + len`, as (address,
/// length), or `None` when no whole huge page fits.
///
/// ```
/// use illum::memory::{huge_pages_within, HUGE_PAGE};
/// // 8 MiB starting 4 KiB past a boundary: the three whole pages from the next boundary.
/// let start = 10 * HUGE_PAGE + 4096;
/// assert_eq!(huge_pages_within(start, 8 << 20), Some((11 * HUGE_PAGE, 3 * HUGE_PAGE)));
/// // Aligned at both ends: all of it.
/// assert_eq!(huge_pages_within(4 * HUGE_PAGE, 4 << 20), Some((4 * HUGE_PAGE, 4 << 20)));
/// // 3 MiB starting 1 MiB past a boundary ends exactly on the next but one: one page.
/// assert_eq!(huge_pages_within(HUGE_PAGE + (1 << 20), 3 << 20), Some((2 * HUGE_PAGE, HUGE_PAGE)));
/// // 3 MiB starting 4 KiB past a boundary holds none.
/// assert_eq!(huge_pages_within(HUGE_PAGE + 4096, 3 << 20), None);
/// ```
#[must_use]
pub fn huge_pages_within(start: usize, len: usize) -> Option<(usize, usize)> {
    let first = start.checked_next_multiple_of(HUGE_PAGE)?;
    let end = start.checked_add(len)? / HUGE_PAGE * HUGE_PAGE;
    (end > first).then(|| (first, end - first))
}

/// Advises the whole huge pages of the block at `ptr` (`len` bytes); the advice only ever
/// changes how the kernel backs the memory, so its result does not matter.
#[inline]
fn advise(ptr: *mut u8, len: usize) {
    #[cfg(target_os = "linux")]
    if len >= LARGE_BLOCK && !ptr.is_null() {
        if let Some((start, len)) = huge_pages_within(ptr as usize, len) {
            // SAFETY: the range lies within a block the allocator just handed out (whole pages
            // of it), and MADV_HUGEPAGE changes no byte of memory, only its backing.
            unsafe {
                libc::madvise(start as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (ptr, len);
}

// SAFETY: every block is System's, allocated, resized and freed by System with the caller's
// layout; `advise` only adds advice on memory inside a block just returned.
unsafe impl GlobalAlloc for HugePages {
    #[inline]
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc`, passed on.
        let ptr = unsafe { System.alloc(layout) };
        advise(ptr, layout.size());
        ptr
    }

    #[inline]
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc_zeroed`, passed on.
        let ptr = unsafe { System.alloc_zeroed(layout) };
        advise(ptr, layout.size());
        ptr
    }

    #[inline]
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract for `dealloc`, passed on: `ptr` came from System.
        unsafe { System.dealloc(ptr, layout) }
    }

    #[inline]
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size < LARGE_BLOCK || new_size <= layout.size() {
            // SAFETY: the caller's contract for `realloc`, passed on: `ptr` came from System.
            return unsafe { System.realloc(ptr, layout, new_size) };
        }
        // Grown to a large block: a new block, advised before the old bytes are copied into
        // it. System's `realloc` may copy inside the call (glibc does for a block in one of
        // its heaps, where the parser's lists grow), and the copy would fault the new block's
        // pages one by one before any advice could reach them. (A block already mapped on its
        // own could have grown by `mremap` without a copy; fixing glibc's threshold so that
        // every large block is one measured the same, BENCHMARKS.md.)
        // SAFETY: `new_size` is non-zero and, rounded up to the alignment, does not overflow
        // (the caller's contract for `realloc`).
        let new_layout = unsafe { Layout::from_size_align_unchecked(new_size, layout.align()) };
        // SAFETY: a non-zero layout; both blocks are valid for `layout.size()` bytes (the
        // smaller) and distinct; the old one came from System with `layout`.
        unsafe {
            let new = self.alloc(new_layout);
            if !new.is_null() {
                std::ptr::copy_nonoverlapping(ptr, new, layout.size());
                System.dealloc(ptr, layout);
            }
            new
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `VmFlags` line of the mapping in `/proc/self/smaps` that holds `addr`.
    #[cfg(target_os = "linux")]
    fn vm_flags(addr: usize) -> String {
        let smaps = std::fs::read_to_string("/proc/self/smaps").expect("smaps");
        let mut inside = false;
        for line in smaps.lines() {
            let first = line.split_whitespace().next().unwrap_or("");
            if let Some((a, b)) = first.split_once('-') {
                if let (Ok(a), Ok(b)) = (usize::from_str_radix(a, 16), usize::from_str_radix(b, 16))
                {
                    inside = (a..b).contains(&addr);
                    continue;
                }
            }
            if inside {
                if let Some(flags) = line.strip_prefix("VmFlags:") {
                    return flags.to_owned();
                }
            }
        }
        panic!("no mapping holds {addr:#x}")
    }

    /// A large block's memory is marked for huge pages (`hg` in the mapping's flags, set by
    /// MADV_HUGEPAGE whatever the system's THP setting), still after it grows, and a small
    /// block's is left alone; the bytes are the caller's throughout.
    #[cfg(target_os = "linux")]
    #[test]
    fn large_blocks_are_advised_and_keep_their_bytes() {
        let a = HugePages;
        let layout = Layout::from_size_align(16 << 20, 64).unwrap();
        // SAFETY: a non-zero layout; the block is written within its size and freed with the
        // layout it has at that point.
        unsafe {
            let p = a.alloc(layout);
            assert!(!p.is_null());
            for i in (0..layout.size()).step_by(4096) {
                *p.add(i) = (i / 4096) as u8;
            }
            let (start, _) = huge_pages_within(p as usize, layout.size()).unwrap();
            let flags = vm_flags(start);
            assert!(
                flags.split_whitespace().any(|f| f == "hg"),
                "flags: {flags}"
            );
            // Grown to 40 MiB (a new block): the bytes kept, its pages advised to the last.
            let q = a.realloc(p, layout, 40 << 20);
            assert!(!q.is_null());
            for i in (0..layout.size()).step_by(4096) {
                assert_eq!(*q.add(i), (i / 4096) as u8);
            }
            let (start, len) = huge_pages_within(q as usize, 40 << 20).unwrap();
            let flags = vm_flags(start + len - HUGE_PAGE);
            assert!(
                flags.split_whitespace().any(|f| f == "hg"),
                "flags: {flags}"
            );
            a.dealloc(q, Layout::from_size_align(40 << 20, 64).unwrap());
            // A zeroed large block reads as zeros.
            let z = a.alloc_zeroed(layout);
            assert!((0..layout.size()).step_by(4093).all(|i| *z.add(i) == 0));
            a.dealloc(z, layout);
        }
    }

    /// The interior's ends, by hand: boundaries are multiples of 2,097,152.
    #[test]
    fn the_interior_is_whole_pages_only() {
        assert_eq!(huge_pages_within(0, HUGE_PAGE - 1), None);
        assert_eq!(huge_pages_within(0, HUGE_PAGE), Some((0, HUGE_PAGE)));
        assert_eq!(
            huge_pages_within(1, 2 * HUGE_PAGE),
            Some((HUGE_PAGE, HUGE_PAGE))
        );
        assert_eq!(huge_pages_within(usize::MAX - 10, 100), None);
        // 2,097,153 to 8,388,609: the boundaries 4,194,304 and 8,388,608 inside it.
        assert_eq!(
            huge_pages_within(2_097_153, 6_291_456),
            Some((4_194_304, 4_194_304))
        );
    }
}

//! The heap held at the peak of a piece of work, counted by the allocator the `phong` binary
//! installs: exact where the resident set is not (freed memory the C allocator keeps, pages
//! touched before), and blind to memory mapped outside the heap.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// The system allocator, keeping score of the allocations made, the bytes held now and the most
/// held since the last [`heap_during`]. Four relaxed atomic operations an allocation: nothing
/// a frame would notice.
pub struct CountingAllocator;

static HELD: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
/// Set by the first allocation through [`CountingAllocator`]: a program without it installed
/// measures nothing.
static COUNTING: AtomicBool = AtomicBool::new(false);

// SAFETY: every call goes to `System` unchanged; the counters only watch.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let pointer = unsafe { System.alloc(layout) };
        if !pointer.is_null() {
            held_more(layout.size());
        }
        pointer
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let pointer = unsafe { System.alloc_zeroed(layout) };
        if !pointer.is_null() {
            held_more(layout.size());
        }
        pointer
    }

    unsafe fn dealloc(&self, pointer: *mut u8, layout: Layout) {
        unsafe { System.dealloc(pointer, layout) };
        HELD.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn realloc(&self, pointer: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let moved = unsafe { System.realloc(pointer, layout, new_size) };
        if !moved.is_null() {
            HELD.fetch_sub(layout.size(), Ordering::Relaxed);
            held_more(new_size);
        }
        moved
    }
}

fn held_more(bytes: usize) {
    COUNTING.store(true, Ordering::Relaxed);
    ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    let held = HELD.fetch_add(bytes, Ordering::Relaxed) + bytes;
    PEAK.fetch_max(held, Ordering::Relaxed);
}

/// What a piece of work asked of the heap.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HeapUse {
    /// The most bytes held at once beyond what was held before.
    pub peak_bytes: usize,
    /// The bytes still held after, beyond what was held before: what the result keeps.
    pub kept_bytes: usize,
    /// Allocations and reallocations made.
    pub allocations: usize,
}

/// `work`'s result and what it asked of the heap; `None` where the program does not install
/// [`CountingAllocator`]. The counts are the process's: work on other threads meanwhile
/// counts too.
pub fn heap_during<T>(work: impl FnOnce() -> T) -> (T, Option<HeapUse>) {
    let before = HELD.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let allocations_before = ALLOCATIONS.load(Ordering::Relaxed);
    let result = work();
    let heap = HeapUse {
        peak_bytes: PEAK.load(Ordering::Relaxed).saturating_sub(before),
        kept_bytes: HELD.load(Ordering::Relaxed).saturating_sub(before),
        allocations: ALLOCATIONS.load(Ordering::Relaxed) - allocations_before,
    };
    let counting = COUNTING.load(Ordering::Relaxed);
    (result, counting.then_some(heap))
}

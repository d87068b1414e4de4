//! The allocator's settings, made once at start-up (glibc on Linux only; elsewhere nothing).
//!
//! glibc's malloc serves a block of 128 KiB or more by its own `mmap` and returns it to the
//! system on `free`, and trims the top of each heap above 128 KiB of free space. A campaign
//! allocates and frees such blocks per equation and per case (a 5000 x 6 regression matrix is
//! 240 KiB, a record channel 40 KiB, the transform buffers 64 KiB), so every case touched fresh
//! pages again: one Table 1 run took 3 949 minor page faults. With the thresholds raised the
//! blocks are reused from the heaps: 2 731 faults, and the run 2 ms (about 6 %) shorter
//! (issue 19, docs/PERFORMANCE.md).
//!
//! The mmap threshold is 1 GiB, not the 64 MiB it was first: an identification of 10 million
//! samples (`aeroid identify` of several long records, on the main thread) allocates about
//! twenty blocks of 80 MB, each one fresh pages from `mmap` under a 64 MiB threshold, so it
//! took 221 ns per sample against 128 ns at one million; served from the heap and reused, it
//! takes 128 ns (docs/PERFORMANCE.md, "the new machine"). The trim threshold is the largest
//! `mallopt` takes (2 GiB), so such blocks stay in the heap between equations. (Worker
//! threads' heaps hold at most 64 MiB each: larger blocks there are still `mmap`ed.)
//!
//! Memory the run has freed is kept for its later cases instead of being returned at once; it
//! all goes at exit. No result depends on this.
//!
//! **Huge pages.** Even reused, every page of a heap is touched a first time, and each first
//! touch of a 4 KiB page is a page fault (the kernel maps and zeroes the page): one Table 1
//! run took 4 200 of them, about a quarter of its CPU time (`perf record`: page-fault
//! handling in the kernel under `memmove`, `memset` and the first stores of each buffer).
//! The kernel can serve a region advised `MADV_HUGEPAGE` with 2 MiB pages instead, one fault
//! for 512 small ones, where transparent huge pages are enabled for advised regions (the
//! default, `madvise`, in `/sys/kernel/mm/transparent_hugepage/enabled`; under `never` the
//! advice does nothing, under `always` it is already so). glibc advises its heaps itself only
//! under the `glibc.malloc.hugetlb=1` tunable, which an environment variable sets before the
//! process starts; so [`advise_main_heap`] advises the main heap once it has grown by its top
//! pad, and the binary's allocator, [`HeapAdvising`] (glibc's, with a look at the first block
//! of each thread), advises the heap of each other thread's arena at its first allocation. A
//! thread heap's first 2 MiB hold the arena's header, touched before the advice, so they can
//! only be small pages: the thread takes them as one block it never frees (address space
//! only, its pages untouched), and its later blocks come from huge pages.
//! One Table 1 run then takes about 330 page faults instead of 4 200, and 19.7 ms instead of
//! 25.6 (medians of 100 interleaved runs; docs/PERFORMANCE.md, issue 19). The advice changes
//! where memory comes from, never its contents: no result depends on it.

/// glibc's mmap threshold (1 GiB), trim threshold (2 GiB, `mallopt`'s largest) and top pad
/// (64 MiB) set by [`tune`] (`crates/bench/scale_pair.py --cli-allocator` reads these three
/// lines).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const MMAP_THRESHOLD_BYTES: i32 = 1 << 30;
/// See [`MMAP_THRESHOLD_BYTES`].
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const TRIM_THRESHOLD_BYTES: i32 = i32::MAX;
/// See [`MMAP_THRESHOLD_BYTES`].
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const TOP_PAD_BYTES: i32 = 64 << 20;

/// Raises glibc's mmap and trim thresholds and its top pad (the constants above).
pub fn tune() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: `mallopt` only sets malloc's parameters (it takes no pointer and is safe to call
    // at any time); it is called first thing in `main`, before any other thread exists. A
    // refused setting (return value 0) leaves glibc's default, which is correct, only slower.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES);
        libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES);
        libc::mallopt(libc::M_TOP_PAD, TOP_PAD_BYTES);
    }
}

/// The size of glibc's per-thread heaps on 64-bit targets (`HEAP_MAX_SIZE`, twice the largest
/// mmap threshold glibc picks by itself); each is mapped at an address that is a multiple of it.
#[cfg(all(target_os = "linux", target_env = "gnu", target_pointer_width = "64"))]
const THREAD_HEAP_BYTES: usize = 64 << 20;

/// A transparent huge page on x86_64 and most aarch64 kernels (2 MiB): the part of a thread
/// heap [`advise_thread_heap`] sets aside.
#[cfg(all(target_os = "linux", target_env = "gnu", target_pointer_width = "64"))]
const HUGE_PAGE_BYTES: usize = 2 << 20;

/// The first block [`advise_main_heap`] allocates: larger than the main heap's initial top, so
/// glibc grows the heap by it and the top pad at once.
#[cfg(all(target_os = "linux", target_env = "gnu", target_pointer_width = "64"))]
const FIRST_BLOCK_BYTES: usize = 256 << 10;

/// Set once [`advise_main_heap`] has advised the main heap, the contiguous one below the
/// program break; unset, no thread heap is advised either.
#[cfg(all(target_os = "linux", target_env = "gnu", target_pointer_width = "64"))]
static MAIN_HEAP_ADVISED: std::sync::OnceLock<()> = std::sync::OnceLock::new();

/// Advises transparent huge pages for the main heap (see the module's overview); call it after
/// [`tune`], before the other threads start.
///
/// It allocates and frees one block larger than the heap's initial top, so that glibc extends
/// the heap by the block and the top pad (64 MiB), then advises the heap from that block to
/// the program break. When the main heap is not the contiguous one below the break (glibc
/// falls back to `mmap` if the break cannot grow), nothing is advised, neither here nor in the
/// thread heaps. Call it before the first thread is spawned: a thread that allocates before
/// it has its heap looked at on its first allocation after it.
pub fn advise_main_heap() {
    #[cfg(all(target_os = "linux", target_env = "gnu", target_pointer_width = "64"))]
    // SAFETY: `malloc` and `free` of a block that is never read or written; `sbrk(0)` only reads
    // the program break; `madvise(MADV_HUGEPAGE)` changes how the kernel backs the range's
    // future pages, not their contents, and on a range that is not mapped it only fails.
    unsafe {
        let block = libc::malloc(FIRST_BLOCK_BYTES);
        if block.is_null() {
            return;
        }
        let start = (block as usize) & !(page_bytes() - 1);
        libc::free(block);
        let brk = libc::sbrk(0) as usize;
        if brk <= start || brk - start > 1 << 30 {
            return;
        }
        if libc::madvise(start as *mut libc::c_void, brk - start, libc::MADV_HUGEPAGE) == 0 {
            let _ = MAIN_HEAP_ADVISED.set(());
        }
    }
}

/// The binary's global allocator: the system's (glibc's `malloc`), which also advises each
/// thread's heap for huge pages at the thread's first allocation (see the module's overview).
/// Every call is the system allocator's; the first allocation of a thread (after
/// [`advise_main_heap`]) also runs [`advise_thread_heap`] on the block it returned.
pub struct HeapAdvising;

// SAFETY: every method forwards to `System` with the caller's arguments and returns its
// result; the only addition reads the returned pointer's address (never the memory).
unsafe impl std::alloc::GlobalAlloc for HeapAdvising {
    #[inline]
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { std::alloc::System.alloc(layout) };
        first_block(p);
        p
    }

    #[inline]
    unsafe fn alloc_zeroed(&self, layout: std::alloc::Layout) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { std::alloc::System.alloc_zeroed(layout) };
        first_block(p);
        p
    }

    #[inline]
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        // SAFETY: the caller's contract, passed on.
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }

    #[inline]
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        unsafe { std::alloc::System.realloc(ptr, layout, new_size) }
    }
}

/// Runs [`advise_thread_heap`] once per thread, on its first block after [`advise_main_heap`].
///
/// Only the first block is looked at. glibc 2.36 can serve a new thread's first `malloc` from
/// the main heap (seen for the signal thread, and for threads spawned early in `main` in an
/// experiment; docs/PERFORMANCE.md, issue 19, "fourth"): such a thread's own heap then stays
/// in small pages. The rayon workers' first blocks come from their own heaps (both advised in
/// every run checked); if that changed, looking at a thread's first few blocks instead would
/// be the mend.
#[inline(always)]
fn first_block(p: *mut u8) {
    #[cfg(all(target_os = "linux", target_env = "gnu", target_pointer_width = "64"))]
    {
        thread_local! {
            /// Whether this thread's heap has been looked at (a `const` thread local without a
            /// destructor: reading it never allocates and works until the thread ends).
            static LOOKED_AT: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
        }
        if !LOOKED_AT.get() && !p.is_null() && MAIN_HEAP_ADVISED.get().is_some() {
            LOOKED_AT.set(true);
            advise_thread_heap(p as usize);
        }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu", target_pointer_width = "64")))]
    let _ = p;
}

/// Advises transparent huge pages for the heap that holds the block at `at` (see the module's
/// overview): the 64 MiB thread heap of glibc's arena, then takes the heap's first 2 MiB
/// (small pages, its header's) as a block that is never freed.
///
/// It does nothing for a block below the program break: the main heap lies there (below the
/// break, above the program's data), and the main thread's blocks come from it, as do any
/// thread's once glibc shares its arenas (when there are more threads than it makes arenas
/// for). Thread heaps are mapped above the break in the usual address-space layout; in the
/// legacy one (`ulimit -s unlimited`) they may lie below it, and are then left in small pages.
#[cfg(all(target_os = "linux", target_env = "gnu", target_pointer_width = "64"))]
#[cold]
#[inline(never)]
fn advise_thread_heap(at: usize) {
    // SAFETY: `sbrk(0)` only reads the program break; `madvise(MADV_HUGEPAGE)` changes how the
    // kernel backs the range's future pages, not their contents (the range is the one glibc
    // mapped for the arena that served the block: its heaps are aligned to their size); the
    // block `malloc` returns is never read, written or freed.
    unsafe {
        if at < libc::sbrk(0) as usize {
            return;
        }
        let heap = at & !(THREAD_HEAP_BYTES - 1);
        libc::madvise(
            heap as *mut libc::c_void,
            THREAD_HEAP_BYTES,
            libc::MADV_HUGEPAGE,
        );
        // Kept for the thread's life (`black_box`: the compiler may drop an unused malloc).
        std::hint::black_box(libc::malloc(HUGE_PAGE_BYTES));
    }
}

/// The system's page size (4 KiB where `sysconf` cannot tell).
#[cfg(all(target_os = "linux", target_env = "gnu", target_pointer_width = "64"))]
fn page_bytes() -> usize {
    // SAFETY: `sysconf` only reads a system setting.
    match unsafe { libc::sysconf(libc::_SC_PAGESIZE) } {
        n if n > 0 && (n as usize).is_power_of_two() => n as usize,
        _ => 4096,
    }
}

#[cfg(all(
    test,
    target_os = "linux",
    target_env = "gnu",
    target_pointer_width = "64"
))]
mod tests {
    use super::*;

    /// The `VmFlags` line of the mapping that holds `addr` (`/proc/self/smaps`).
    fn vm_flags(addr: usize) -> Option<String> {
        let smaps = std::fs::read_to_string("/proc/self/smaps").ok()?;
        let mut inside = false;
        for line in smaps.lines() {
            let range = line.split(' ').next().and_then(|r| r.split_once('-'));
            if let Some((lo, hi)) = range {
                if let (Ok(lo), Ok(hi)) =
                    (usize::from_str_radix(lo, 16), usize::from_str_radix(hi, 16))
                {
                    inside = (lo..hi).contains(&addr);
                    continue;
                }
            }
            if inside {
                if let Some(flags) = line.strip_prefix("VmFlags:") {
                    return Some(flags.to_string());
                }
            }
        }
        None
    }

    #[test]
    fn a_threads_heap_found_from_its_block_is_advised_for_huge_pages() {
        if !std::path::Path::new("/sys/kernel/mm/transparent_hugepage/enabled").exists() {
            eprintln!("skipped: this kernel has no transparent huge pages");
            return;
        }
        std::thread::spawn(|| {
            // a block of this thread's own arena (a thread heap, mapped above the break)
            let block = std::hint::black_box(vec![1u8; 64]);
            let at = block.as_ptr() as usize;
            // SAFETY: `sbrk(0)` only reads the program break.
            if at < unsafe { libc::sbrk(0) } as usize {
                eprintln!("skipped: the thread's block lies below the break (shared arena)");
                return;
            }
            let before = vm_flags(at).expect("the block is mapped");
            let advised = |flags: &str| flags.split_whitespace().any(|f| f == "hg");
            assert!(!advised(&before), "{before}");
            advise_thread_heap(at);
            let after = vm_flags(at).expect("the block is mapped");
            // `hg`: advised MADV_HUGEPAGE; the mapping found from the block's address is the
            // one that holds it
            assert!(advised(&after), "{before} -> {after}");
            assert_eq!(block, vec![1u8; 64], "the advice changes no content");
        })
        .join()
        .unwrap();
    }
}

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

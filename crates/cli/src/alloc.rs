//! The allocator's settings, made once at start-up (glibc on Linux only; elsewhere nothing).
//!
//! glibc's malloc serves a block of 128 KiB or more by its own `mmap` and returns it to the
//! system on `free`, and trims the top of each heap above 128 KiB of free space. A campaign
//! allocates and frees such blocks per equation and per case (a 5000 x 6 regression matrix is
//! 240 KiB, a record channel 40 KiB, the transform buffers 64 KiB), so every case touched fresh
//! pages again: one Table 1 run took 3 949 minor page faults. With the thresholds raised the
//! blocks are reused from the heaps: 2 731 faults, and the run 2 ms (about 6 %) shorter
//! (issue 19, docs/PERFORMANCE.md). Memory the run has freed is kept for its later cases
//! instead of being returned at once; it all goes at exit. No result depends on this.

/// Raises glibc's mmap and trim thresholds (64 MiB and 256 MiB) and its top pad (64 MiB).
pub fn tune() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: `mallopt` only sets malloc's parameters (it takes no pointer and is safe to call
    // at any time); it is called first thing in `main`, before any other thread exists. A
    // refused setting (return value 0) leaves glibc's default, which is correct, only slower.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 64 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 256 << 20);
        libc::mallopt(libc::M_TOP_PAD, 64 << 20);
    }
}

//! # ballast-testkit
//!
//! Dev-only helpers shared by the tests and benches of the Ballast crates (`publish = false`,
//! only ever a `[dev-dependencies]` entry):
//!
//! - [`CountingAllocator`], a global allocator that counts the allocations (and
//!   reallocations) **of the calling thread**, for the "no allocation after setup" tests of
//!   the hot paths. Install it in a test binary with
//!   `#[global_allocator] static GLOBAL: CountingAllocator = CountingAllocator;` and measure
//!   with [`allocations`] or [`count_allocations`]. Counting per thread means that whatever
//!   the test harness's other threads allocate meanwhile never counts (a process-wide counter
//!   once saw stray allocations in CI that a re-run did not reproduce).
//! - [`uniform`]: fixed-seed pseudo-random test data.
//! - [`repo_root`], [`data_dir`], [`models_dir`], [`scenarios_dir`]: absolute paths of the
//!   repository's shared inputs, independent of the working directory of the test.
//!
//! ```
//! let n = ballast_testkit::count_allocations(|| {
//!     let _ = 1.0f64 + 2.0;
//! });
//! assert_eq!(n, 0); // nothing installed here, and nothing allocated either way
//! assert!(ballast_testkit::models_dir().join("panda.urdf").is_file());
//! ```
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::PathBuf;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    // `try_with`: the thread-local may already be gone while a thread shuts down.
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

/// A global allocator that forwards to [`System`] and counts, per thread, every `alloc` and
/// `realloc` (deallocations are free and not counted).
pub struct CountingAllocator;

// SAFETY: every call is forwarded unchanged to `System`, which upholds the `GlobalAlloc`
// contract; the counter is a thread-local `Cell` and never allocates.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        // SAFETY: same layout as given to us.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System` through this allocator with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        // SAFETY: as for `dealloc`; `new_size` is passed on unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations (and reallocations) made so far on the calling thread through
/// [`CountingAllocator`]; always 0 in a binary that does not install it.
pub fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}

/// Number of allocations `f` makes on the calling thread (see [`allocations`]).
pub fn count_allocations<F: FnOnce()>(f: F) -> usize {
    let before = allocations();
    f();
    allocations() - before
}

/// Absolute path of the repository root (the workspace directory).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("..")
}

/// `tests/data`: the repository's copies of the reference data (see its README).
pub fn data_dir() -> PathBuf {
    repo_root().join("tests").join("data")
}

/// `models/`: the shipped robot files (URDF, vehicle TOML).
pub fn models_dir() -> PathBuf {
    repo_root().join("models")
}

/// `scenarios/`: the shipped scenario files.
pub fn scenarios_dir() -> PathBuf {
    repo_root().join("scenarios")
}

/// `len` numbers uniform in [−1, 1) from the xorshift64 generator with state `seed` (updated;
/// a fixed seed gives a fixed sequence on every machine): test matrices without a random
/// number crate.
pub fn uniform(len: usize, seed: &mut u64) -> Vec<f64> {
    (0..len)
        .map(|_| {
            *seed ^= *seed << 13;
            *seed ^= *seed >> 7;
            *seed ^= *seed << 17;
            (*seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
        .collect()
}

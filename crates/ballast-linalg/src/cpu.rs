//! The one run-time CPU test of the workspace: whether the code compiled with
//! `#[target_feature(enable = "avx2,fma")]` (or `"avx2"`) may run (here: products, the small-n
//! Schur form, the QR's delayed flushes, the right-solve, the small LU; in the crates above:
//! the hot paths compiled twice, e.g. ballast-dynamics' ABA). Cached after the first call.

/// AVX2 and FMA both present (x86-64), cached in a relaxed atomic (0 = unknown, 1 = yes, 2 = no).
#[cfg(target_arch = "x86_64")]
#[inline]
pub fn has_avx2_fma() -> bool {
    use std::sync::atomic::{AtomicU8, Ordering};
    static STATE: AtomicU8 = AtomicU8::new(0);
    match STATE.load(Ordering::Relaxed) {
        1 => true,
        2 => false,
        _ => {
            let yes = std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma");
            STATE.store(if yes { 1 } else { 2 }, Ordering::Relaxed);
            yes
        }
    }
}

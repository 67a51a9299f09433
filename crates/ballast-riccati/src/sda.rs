//! The doubling iteration of the structure-preserving doubling algorithm (SDA; Chu, Fan & Lin
//! 2005), shared by the CARE (after the Cayley transform) and the DARE: with `W = I + G H`,
//! `E ← E W⁻¹ E`, `G ← G + E W⁻¹ G Eᵀ`, `H ← H + Eᵀ H W⁻¹ E`; `H` converges quadratically to
//! the stabilizing solution while `E → 0`.
use crate::RiccatiError;
use ballast_linalg::{fro_fast, gemm_tn, lu_factor, lu_solve, mm, symmetrize, transpose};

pub(crate) const MAX_SDA: usize = 60;
/// ‖E_k‖_F below which a stalled doubling step counts as converged (see [`doubling`]).
pub(crate) const SDA_E_SMALL: f64 = 1e-6;
/// ‖E_k‖_F below which doubling is past its slow phase, and the number of steps without a new
/// minimum of ‖E_k‖ after which it counts as stalled at the rounding floor (see [`doubling`]).
pub(crate) const SDA_E_STALL: f64 = 1e-4;
pub(crate) const SDA_STALL: usize = 8;
/// Predicted relative change of H below which the next doubling step is not taken (a tenth of
/// the `1e-15` stop on the change actually made; see [`doubling`]).
pub(crate) const SDA_SKIP_BELOW: f64 = 1e-16;

/// Doubling iteration (SSF-1 form): with `W = I + G H`,
/// `E ← E W⁻¹ E`, `G ← G + E W⁻¹ G Eᵀ`, `H ← H + Eᵀ H W⁻¹ E`; `H → X`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn doubling(
    n: usize,
    e: &mut [f64],
    gk: &mut [f64],
    hk: &mut [f64],
    w: &mut [f64],
    rhs: &mut [f64],
    t1: &mut [f64],
    t2: &mut [f64],
    et: &mut [f64],
    piv: &mut [usize],
) -> Result<usize, RiccatiError> {
    let nn = n * n;
    let mut prev_delta = f64::INFINITY;
    let (mut min_e, mut since_min) = (f64::INFINITY, 0usize);
    let mut prev_e = fro_fast(e);
    for it in 1..=MAX_SDA {
        // W = I + G H
        mm(n, 1.0, gk, hk, 0.0, w);
        for i in 0..n {
            w[i + i * n] += 1.0;
        }
        if !(lu_factor(n, w, piv) > 0.0) {
            return Err(RiccatiError::NoStabilizingSolution {
                reason: "doubling: I + G H became singular".into(),
            });
        }
        // [Y1 Y2] = W⁻¹ [E G]
        rhs[..nn].copy_from_slice(e);
        rhs[nn..2 * nn].copy_from_slice(gk);
        lu_solve(n, w, piv, rhs, 2 * n);
        let (y1, y2) = rhs.split_at(nn);
        transpose(n, n, e, et);
        // G += E Y2 Eᵀ
        mm(n, 1.0, e, &y2[..nn], 0.0, t1);
        mm(n, 1.0, t1, et, 1.0, gk);
        // H += Eᵀ H Y1
        mm(n, 1.0, hk, y1, 0.0, t1);
        gemm_tn(n, n, n, 1.0, e, n, t1, n, 0.0, t2, n);
        let delta = fro_fast(t2);
        for i in 0..nn {
            hk[i] += t2[i];
        }
        // E = E Y1
        mm(n, 1.0, e, y1, 0.0, t1);
        e.copy_from_slice(&t1[..nn]);
        symmetrize(n, gk);
        symmetrize(n, hk);
        let hn = fro_fast(hk);
        if !hn.is_finite() || !fro_fast(gk).is_finite() {
            return Err(RiccatiError::NoStabilizingSolution {
                reason: "doubling diverged (no stabilizing solution: unstabilizable or \
                         undetectable mode)"
                    .into(),
            });
        }
        let ne = fro_fast(e);
        // Converged when H stops changing at rounding level. A stalled change (delta no longer
        // halving) counts only once E is small too: ρ(E_k) = ρ₀^(2^k) ≤ ‖E_k‖, so ‖E_k‖ ≤ 1e-6
        // says the slow phase is over. Near-axis eigenvalues (CAREX 2.8: ρ₀ = 1 − 4e-13) give a
        // long plateau where H barely moves but is still far from X (about 45 steps there).
        if delta <= 1e-15 * hn
            || (delta <= 1e-9 * hn && delta >= 0.5 * prev_delta && ne <= SDA_E_SMALL)
        {
            return Ok(it);
        }
        // The next step would change H by below its rounding: that change is
        // `E₊ᵀ H₊ W₊⁻¹ E₊`, this one's `Eᵀ H W⁻¹ E` (`delta`), and past the slow phase (‖E₊‖ ≤
        // 1e-6, contracting) `H W⁻¹` has settled, so the next change is ≈ `delta (‖E₊‖/‖E‖)²`
        // (quadratic convergence; the random n = 6 / 14 / 24 references: predicted 1.2e-28 /
        // 1.8e-18 / 3.6e-20 relative, taken 1.1e-28 / 1.7e-18 / 4.2e-20). Below
        // [`SDA_SKIP_BELOW`] ‖H‖ that confirming step is skipped (Newton and the final checks
        // follow as after any stop).
        if ne <= SDA_E_SMALL
            && ne <= 0.5 * prev_e
            && delta * (ne / prev_e).powi(2) <= SDA_SKIP_BELOW * hn
        {
            return Ok(it);
        }
        prev_e = ne;
        // Rounding floor: E has decayed (past any plateau) but stopped decreasing for
        // SDA_STALL steps, so H changes only by noise (CAREX 2.5 with ε = 1e-7: nearly
        // defective pairs −ε ± i, E stalls at 2e-6). H is then as accurate as doubling can make
        // it; Newton and the final checks take over.
        if ne < min_e {
            min_e = ne;
            since_min = 0;
        } else {
            since_min += 1;
        }
        if min_e <= SDA_E_STALL && since_min >= SDA_STALL && delta <= 1e-5 * hn {
            return Ok(it);
        }
        prev_delta = delta;
    }
    Err(RiccatiError::NoConvergence {
        iterations: MAX_SDA,
        reason: "doubling did not converge (eigenvalues on or near the stability boundary)".into(),
    })
}

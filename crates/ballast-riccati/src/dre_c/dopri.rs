//! Route (b) of the Riccati differential equation: Dormand–Prince 5(4) with adaptive steps
//! (Dormand & Prince 1980; Hairer, Nørsett & Wanner, vol. I, II.4) on the symmetric n x n
//! state `dK/dτ = ArᵀK + KAr − KGK + Qr`, mixed error test `|err_ij| ≤ rtol (|K_ij| + ‖K‖_max)`,
//! step factor `0.9 err^(−1/5)` clamped to (0.2, 5) after an accepted and (0.1, 0.9) after a
//! rejected step, stopping exactly at each requested time-to-go.
use super::*;

/// Dormand–Prince 5(4) state for an n x n symmetric matrix ODE.
pub(super) struct Ode {
    n: usize,
    pub(super) k: Vec<f64>,
    stages: [Vec<f64>; 7],
    y: Vec<f64>,
    ynew: Vec<f64>,
    t1: Vec<f64>,
    t2: Vec<f64>,
}

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const AC: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
// 5th-order weights are AC[6] (FSAL); error = b5 − b4
const E: [f64; 7] = [
    35.0 / 384.0 - 5179.0 / 57600.0,
    0.0,
    500.0 / 1113.0 - 7571.0 / 16695.0,
    125.0 / 192.0 - 393.0 / 640.0,
    -2187.0 / 6784.0 + 92097.0 / 339200.0,
    11.0 / 84.0 - 187.0 / 2100.0,
    -1.0 / 40.0,
];

type Rhs<'a> = dyn FnMut(f64, &[f64], &mut [f64], &mut [f64], &mut [f64]) + 'a;

impl Ode {
    pub(super) fn new(n: usize) -> Self {
        let z = || vec![0.0; n * n];
        Ode {
            n,
            k: z(),
            stages: [z(), z(), z(), z(), z(), z(), z()],
            y: z(),
            ynew: z(),
            t1: z(),
            t2: z(),
        }
    }

    /// Integrate `self.k` from `t0` to `t1` (t1 ≥ t0); `h` carries the step size between calls
    /// (0 = choose).
    pub(super) fn integrate(
        &mut self,
        t0: f64,
        tend: f64,
        rtol: f64,
        h: &mut f64,
        rhs: &mut Rhs<'_>,
    ) -> Result<(), RiccatiError> {
        let nn = self.n * self.n;
        let span = tend - t0;
        if span <= 0.0 {
            return Ok(());
        }
        let mut t = t0;
        self.y.copy_from_slice(&self.k[..nn]);
        rhs(t, &self.y, &mut self.stages[0], &mut self.t1, &mut self.t2);
        if *h <= 0.0 {
            // initial step from ‖f‖ / ‖y‖ (Hairer's heuristic, simplified)
            let ny = self
                .y
                .iter()
                .fold(0.0f64, |a, v| a.max(v.abs()))
                .max(1e-300);
            let nf = self.stages[0].iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let h0 = if nf > 0.0 { 0.01 * ny / nf } else { span };
            *h = h0.min(span).max(1e-12 * span);
        }
        let mut steps = 0;
        while t < tend {
            if steps > MAX_STEPS {
                return Err(RiccatiError::NoConvergence {
                    iterations: steps,
                    reason: "Riccati ODE integration: step limit reached".into(),
                });
            }
            steps += 1;
            let mut last = false;
            if t + *h >= tend || t + 1.01 * *h >= tend {
                *h = tend - t;
                last = true;
            }
            let hh = *h;
            for st in 1..7 {
                self.ynew.copy_from_slice(&self.y);
                for (j, &a) in AC[st].iter().enumerate().take(st) {
                    if a != 0.0 {
                        let kj = &self.stages[j];
                        for i in 0..nn {
                            self.ynew[i] += hh * a * kj[i];
                        }
                    }
                }
                let (before, after) = self.stages.split_at_mut(st);
                let _ = before;
                rhs(
                    t + C[st] * hh,
                    &self.ynew,
                    &mut after[0],
                    &mut self.t1,
                    &mut self.t2,
                );
            }
            // ynew holds the 5th-order solution (stage 7 argument); error estimate
            let ymax = self.y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let ynmax = self.ynew.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let scale_norm = ymax.max(ynmax);
            let mut err = 0.0f64;
            for i in 0..nn {
                let mut e = 0.0;
                for (j, &ej) in E.iter().enumerate() {
                    e += ej * self.stages[j][i];
                }
                let sc = rtol * (scale_norm + self.y[i].abs().max(self.ynew[i].abs()))
                    + f64::MIN_POSITIVE;
                err = err.max((hh * e).abs() / sc);
            }
            if !err.is_finite() {
                return Err(RiccatiError::NoStabilizingSolution {
                    reason: "Riccati ODE solution escaped to infinity".into(),
                });
            }
            if err <= 1.0 {
                t = if last { tend } else { t + hh };
                std::mem::swap(&mut self.y, &mut self.ynew);
                // FSAL: derivative at the new point is stage 7
                let (first, rest) = self.stages.split_at_mut(1);
                first[0].copy_from_slice(&rest[5]);
                let fac = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                if !last {
                    *h = hh * fac;
                }
            } else {
                *h = hh * (0.9 * err.powf(-0.2)).clamp(0.1, 0.9);
                if *h < 1e-14 * span.max(t.abs()) {
                    return Err(RiccatiError::NoConvergence {
                        iterations: steps,
                        reason: "Riccati ODE integration: step size underflow".into(),
                    });
                }
            }
        }
        self.k[..nn].copy_from_slice(&self.y);
        symmetrize(self.n, &mut self.k);
        Ok(())
    }
}

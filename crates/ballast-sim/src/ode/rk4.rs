//! Classical fourth-order Runge–Kutta, fixed step `h`:
//!
//! ```text
//!   k1 = f(t, x),             k2 = f(t + h/2, x + h/2 k1),
//!   k3 = f(t + h/2, x + h/2 k2),  k4 = f(t + h, x + h k3),
//!   x⁺ = x + h/6 (k1 + 2 k2 + 2 k3 + k4)          (local error O(h⁵))
//! ```
//!
//! Stability function `R(z) = 1 + z + z²/2 + z³/6 + z⁴/24` ([`rk4_amplification`]).

use super::OdeSystem;
use crate::SimError;
use nalgebra::DVector;

/// The stability function of classical RK4, R(z) = 1 + z + z²/2 + z³/6 + z⁴/24: a mode
/// ẋ = λx is damped by one RK4 step of size h when |R(hλ)| ≤ 1.
pub fn rk4_amplification(z: nalgebra::Complex<f64>) -> f64 {
    let z2 = z * z;
    let r = nalgebra::Complex::new(1.0, 0.0) + z + z2 / 2.0 + z2 * z / 6.0 + z2 * z2 / 24.0;
    r.norm()
}

/// Classical fourth-order Runge–Kutta, fixed step `h`:
/// `x⁺ = x + h/6 (k1 + 2 k2 + 2 k3 + k4)`, local error O(h⁵).
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: DVector<f64>,
    k2: DVector<f64>,
    k3: DVector<f64>,
    k4: DVector<f64>,
    tmp: DVector<f64>,
}

impl Rk4 {
    /// Buffers for an `n`-dimensional state.
    pub fn new(n: usize) -> Self {
        let z = DVector::zeros(n);
        Rk4 {
            k1: z.clone(),
            k2: z.clone(),
            k3: z.clone(),
            k4: z.clone(),
            tmp: z,
        }
    }

    /// One step of size `h` from `(t, x)`; `x` is overwritten with `x(t + h)`.
    pub fn step(
        &mut self,
        sys: &mut dyn OdeSystem,
        t: f64,
        x: &mut DVector<f64>,
        h: f64,
    ) -> Result<(), SimError> {
        sys.rhs(t, x, &mut self.k1)?;
        stage(&mut self.tmp, x, 0.5 * h, &self.k1);
        sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k2)?;
        stage(&mut self.tmp, x, 0.5 * h, &self.k2);
        sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k3)?;
        stage(&mut self.tmp, x, h, &self.k3);
        sys.rhs(t + h, &self.tmp, &mut self.k4)?;
        let w = h / 6.0;
        let (k1, k2, k3, k4) = (
            self.k1.as_slice(),
            self.k2.as_slice(),
            self.k3.as_slice(),
            self.k4.as_slice(),
        );
        for (i, xi) in x.as_mut_slice().iter_mut().enumerate().take(k1.len()) {
            *xi += w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        Ok(())
    }
}

/// `tmp = x + c k`, entry by entry (the stage states; the same arithmetic as nalgebra's
/// `axpy(c, k, 1.0)` on a copy of `x`, on slices).
#[inline(always)]
fn stage(tmp: &mut DVector<f64>, x: &DVector<f64>, c: f64, k: &DVector<f64>) {
    for ((t, &xi), &ki) in tmp
        .as_mut_slice()
        .iter_mut()
        .zip(x.as_slice())
        .zip(k.as_slice())
    {
        *t = c * ki + xi;
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_systems::global_error;
    use super::*;

    #[test]
    fn rk4_is_fourth_order() {
        // Halving h must divide the global error by ~16 (between 12 and 20 allows for the
        // pre-asymptotic regime at these step sizes).
        let err = |h: f64| {
            let mut rk = Rk4::new(2);
            global_error(h, |sys, t, x, h| rk.step(sys, t, x, h))
        };
        let ratio = err(0.02) / err(0.01);
        assert!((12.0..20.0).contains(&ratio), "ratio {ratio}");
    }
}

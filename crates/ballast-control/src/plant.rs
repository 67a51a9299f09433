//! The plant interface and a few analytic plants (used in tests, examples and benches).

use nalgebra::{DMatrix, DVector};

use crate::error::{dim, ControlError};

/// A plant seen by the controllers. Gravity is EXCLUDED from the state-dependent coefficients
/// (paper eq. 7):
///
/// ```text
///   ẋ = A(x) x + B(x) u + g_r(x),    g_r(x) = −B(x) g(x)
/// ```
///
/// so that a gravity-compensated law u = −R⁻¹BᵀK e + g(x) cancels g_r exactly (Theorem 1).
/// Implementations write into caller buffers and must not allocate per call.
pub trait Plant {
    /// State dimension n.
    fn state_dim(&self) -> usize;
    /// Input dimension m.
    fn input_dim(&self) -> usize;
    /// A(x) (n × n) and B(x) (n × m) of the gravity-free SDC, written into caller buffers.
    fn sdc(
        &mut self,
        x: &DVector<f64>,
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
    ) -> Result<(), ControlError>;
    /// Gravity in input space, g(x) (length m); zeros for plants without gravity.
    fn gravity(&mut self, x: &DVector<f64>, g: &mut DVector<f64>) -> Result<(), ControlError>;
    /// True dynamics for simulation: ẋ = f(x, u) (including gravity, damping, anything modelled).
    fn dynamics(
        &mut self,
        x: &DVector<f64>,
        u: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), ControlError>;
    /// Per-input bounds (lo, hi) if the plant has them (arm: URDF effort limits).
    fn input_bounds(&self) -> Option<(&DVector<f64>, &DVector<f64>)> {
        None
    }
    /// Mechanical terms for computed torque / PD baselines: M(q) and the bias
    /// h(q, q̇) = C q̇ + D q̇ + g. Returns Ok(false) if the plant is not mechanical.
    fn mechanical(
        &mut self,
        _x: &DVector<f64>,
        _m: &mut DMatrix<f64>,
        _bias: &mut DVector<f64>,
    ) -> Result<bool, ControlError> {
        Ok(false)
    }
    /// The stiff part of the Jacobian ∂f/∂x of the true dynamics at (x, u) with u held, for
    /// linearly implicit integrators: writes an n × n approximation `jac` that contains the
    /// fast linear modes (arms: the joint damping, `[[0, I], [0, −M⁻¹D]]`) and returns
    /// Ok(true), or Ok(false) when the plant offers none (the integrator then differences
    /// `dynamics`). No allocation.
    fn stiff_jacobian(
        &mut self,
        _x: &DVector<f64>,
        _u: &DVector<f64>,
        _jac: &mut DMatrix<f64>,
    ) -> Result<bool, ControlError> {
        Ok(false)
    }
    /// Whether (A(x), B(x)) of [`Plant::sdc`] is controllable at every x by construction
    /// (default false). When true, the per-step controllability rank test of the controllers
    /// (`CommonOptions::check_controllability`) is skipped for the SDC pair and reports rank n:
    /// it could only confirm what the structure proves (an arm: `B = [0; M⁻¹]`, see
    /// [`crate::arm::ArmPlant`]). Discretised pairs are still tested.
    fn controllable_by_structure(&self) -> bool {
        false
    }
    /// Number of generalized coordinates (state is [q; q̇] for mechanical plants); default n/2.
    fn dof(&self) -> usize {
        self.state_dim() / 2
    }
}

pub(crate) fn check_vec(
    what: &'static str,
    v: &DVector<f64>,
    n: usize,
) -> Result<(), ControlError> {
    if v.len() != n {
        return Err(dim(what, (n, 1), (v.len(), 1)));
    }
    Ok(())
}

pub(crate) fn check_mat(
    what: &'static str,
    a: &DMatrix<f64>,
    r: usize,
    c: usize,
) -> Result<(), ControlError> {
    if a.nrows() != r || a.ncols() != c {
        return Err(dim(what, (r, c), (a.nrows(), a.ncols())));
    }
    Ok(())
}

/// A linear time-invariant plant with a constant gravity term:
/// ẋ = A x + B u − B g  (g constant, length m; zero for no gravity).
#[derive(Clone, Debug)]
pub struct LinearPlant {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    g: DVector<f64>,
    bounds: Option<(DVector<f64>, DVector<f64>)>,
    tmp: DVector<f64>,
}

impl LinearPlant {
    /// ẋ = A x + B (u − g). `g` of length m.
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>, g: DVector<f64>) -> Result<Self, ControlError> {
        let n = a.nrows();
        check_mat("A", &a, n, n)?;
        if b.nrows() != n {
            return Err(dim("B", (n, b.ncols()), (b.nrows(), b.ncols())));
        }
        let m = b.ncols();
        check_vec("g", &g, m)?;
        Ok(LinearPlant {
            a,
            b,
            g,
            bounds: None,
            tmp: DVector::zeros(m),
        })
    }

    /// A chain of `k` double integrators (n = 2k, m = k), state [q; q̇], no gravity.
    pub fn double_integrator_chain(k: usize) -> Self {
        let n = 2 * k;
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, k);
        for i in 0..k {
            a[(i, k + i)] = 1.0;
            b[(k + i, i)] = 1.0;
        }
        LinearPlant {
            a,
            b,
            g: DVector::zeros(k),
            bounds: None,
            tmp: DVector::zeros(k),
        }
    }

    /// Set per-input bounds (lo ≤ u ≤ hi).
    pub fn with_bounds(mut self, lo: DVector<f64>, hi: DVector<f64>) -> Self {
        self.bounds = Some((lo, hi));
        self
    }
}

impl Plant for LinearPlant {
    fn state_dim(&self) -> usize {
        self.a.nrows()
    }
    fn input_dim(&self) -> usize {
        self.b.ncols()
    }
    fn sdc(
        &mut self,
        _x: &DVector<f64>,
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
    ) -> Result<(), ControlError> {
        a.copy_from(&self.a);
        b.copy_from(&self.b);
        Ok(())
    }
    fn gravity(&mut self, _x: &DVector<f64>, g: &mut DVector<f64>) -> Result<(), ControlError> {
        g.copy_from(&self.g);
        Ok(())
    }
    fn dynamics(
        &mut self,
        x: &DVector<f64>,
        u: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        self.tmp.copy_from(u);
        self.tmp -= &self.g;
        xdot.gemv(1.0, &self.a, x, 0.0);
        xdot.gemv(1.0, &self.b, &self.tmp, 1.0);
        Ok(())
    }
    fn input_bounds(&self) -> Option<(&DVector<f64>, &DVector<f64>)> {
        self.bounds.as_ref().map(|(l, h)| (l, h))
    }
}

/// A point mass on a vertical line under constant gravity: m q̈ = u − m g0, state [q; q̇].
/// SDC: A = [[0, 1], [0, 0]], B = [0; 1/m], g(x) = m g0 (input space).
#[derive(Clone, Debug)]
pub struct PointMass {
    /// Mass, kg.
    pub mass: f64,
    /// Gravitational acceleration, m/s² (positive: pulls q down).
    pub g0: f64,
}

impl Plant for PointMass {
    fn state_dim(&self) -> usize {
        2
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn sdc(
        &mut self,
        _x: &DVector<f64>,
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
    ) -> Result<(), ControlError> {
        a.fill(0.0);
        a[(0, 1)] = 1.0;
        b.fill(0.0);
        b[(1, 0)] = 1.0 / self.mass;
        Ok(())
    }
    fn gravity(&mut self, _x: &DVector<f64>, g: &mut DVector<f64>) -> Result<(), ControlError> {
        g[0] = self.mass * self.g0;
        Ok(())
    }
    fn dynamics(
        &mut self,
        x: &DVector<f64>,
        u: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        xdot[0] = x[1];
        xdot[1] = u[0] / self.mass - self.g0;
        Ok(())
    }
    fn mechanical(
        &mut self,
        _x: &DVector<f64>,
        m: &mut DMatrix<f64>,
        bias: &mut DVector<f64>,
    ) -> Result<bool, ControlError> {
        m[(0, 0)] = self.mass;
        bias[0] = self.mass * self.g0;
        Ok(true)
    }
}

/// A damped pendulum, angle q from the downward vertical:
/// m l² q̈ + d q̇ + m g0 l sin q = u, state [q; q̇].
/// SDC: A = [[0, 1], [0, −d/(m l²)]], B = [0; 1/(m l²)], g(q) = m g0 l sin q.
#[derive(Clone, Debug)]
pub struct Pendulum {
    /// Bob mass, kg.
    pub mass: f64,
    /// Rod length, m.
    pub length: f64,
    /// Viscous damping, N m s/rad.
    pub damping: f64,
    /// Gravitational acceleration, m/s².
    pub g0: f64,
}

impl Pendulum {
    fn inertia(&self) -> f64 {
        self.mass * self.length * self.length
    }
}

impl Plant for Pendulum {
    fn state_dim(&self) -> usize {
        2
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn sdc(
        &mut self,
        _x: &DVector<f64>,
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
    ) -> Result<(), ControlError> {
        let i = self.inertia();
        a.fill(0.0);
        a[(0, 1)] = 1.0;
        a[(1, 1)] = -self.damping / i;
        b.fill(0.0);
        b[(1, 0)] = 1.0 / i;
        Ok(())
    }
    fn gravity(&mut self, x: &DVector<f64>, g: &mut DVector<f64>) -> Result<(), ControlError> {
        g[0] = self.mass * self.g0 * self.length * x[0].sin();
        Ok(())
    }
    fn dynamics(
        &mut self,
        x: &DVector<f64>,
        u: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        let i = self.inertia();
        xdot[0] = x[1];
        xdot[1] = (u[0] - self.damping * x[1] - self.mass * self.g0 * self.length * x[0].sin()) / i;
        Ok(())
    }
    fn mechanical(
        &mut self,
        x: &DVector<f64>,
        m: &mut DMatrix<f64>,
        bias: &mut DVector<f64>,
    ) -> Result<bool, ControlError> {
        m[(0, 0)] = self.inertia();
        bias[0] = self.damping * x[1] + self.mass * self.g0 * self.length * x[0].sin();
        Ok(true)
    }
}

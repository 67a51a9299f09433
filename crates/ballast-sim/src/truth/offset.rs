//! The predicted rest offset under a gravity mismatch (the module docs of `crate::truth`):
//! e ≈ (k ∘ K_q + ∂g_t − k ∘ ∂g_m)⁻¹ (k ∘ g_m(q_des) − g_t(q_des)), with K_q the position block
//! of the law's gain at the target.

use crate::scenario::{ControllerKind, ControllerSpec};
use ballast_control::arm::ArmPlant;
use ballast_control::Plant;
use nalgebra::{DMatrix, DVector};

/// The gain K_q (m × nv, position block) of the law at the target, for the predicted offset.
/// `None` when it cannot be formed (e.g. the Riccati solve fails).
pub fn target_position_gain(
    spec: &ControllerSpec,
    plant: &mut dyn Plant,
    x_des: &DVector<f64>,
    q: Option<&DMatrix<f64>>,
    r: Option<&DMatrix<f64>>,
) -> Option<DMatrix<f64>> {
    let n = plant.state_dim();
    let m = plant.input_dim();
    let nv = n / 2;
    match spec.kind {
        ControllerKind::PdGravity | ControllerKind::ComputedTorque => {
            let kp = match &spec.kp {
                None => DVector::from_element(
                    nv,
                    if spec.kind == ControllerKind::ComputedTorque {
                        100.0
                    } else {
                        50.0
                    },
                ),
                Some(crate::scenario::MatrixSpec::Scalar(s)) => DVector::from_element(nv, *s),
                Some(crate::scenario::MatrixSpec::Diag(v)) if v.len() == nv => {
                    DVector::from_column_slice(v)
                }
                _ => return None,
            };
            let k = DMatrix::from_diagonal(&kp);
            if spec.kind == ControllerKind::ComputedTorque {
                // u = M(q)(−kp e − kd ė) + h: at rest K_q = M(q_des) kp; M from the SDC's B block.
                let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, m));
                plant.sdc(x_des, &mut a, &mut b).ok()?;
                let minv = b.view((nv, 0), (nv, m)).into_owned();
                Some(minv.try_inverse()? * k)
            } else {
                Some(k)
            }
        }
        _ => {
            let (q, r) = (q?, r?);
            let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, m));
            plant.sdc(x_des, &mut a, &mut b).ok()?;
            let gain = match spec.kind {
                ControllerKind::Dlqr | ControllerKind::Dsdre => {
                    let ts = spec.sample_time.or_else(|| {
                        spec.horizon
                            .zip(spec.steps)
                            .map(|(h, s)| h / s.max(1) as f64)
                    })?;
                    let (ad, bd) = ballast_riccati::zoh(&a, &b, ts).ok()?;
                    ballast_riccati::dare(&ad, &bd, q, r, None).ok()?.gain
                }
                _ => ballast_riccati::care(&a, &b, q, r, None).ok()?.gain,
            };
            Some(gain.columns(0, nv).into_owned())
        }
    }
}

/// The predicted rest offset e (rad) of the module docs: gravity mismatch at the target through
/// the linearised loop. `g_m`, `g_t`: nominal and truth gravity torques; central differences
/// (step 1e-6 rad) for their Jacobians.
pub fn predicted_offset(
    k_q: &DMatrix<f64>,
    gain: &DVector<f64>,
    g_m: &mut dyn FnMut(&[f64]) -> Option<DVector<f64>>,
    g_t: &mut dyn FnMut(&[f64]) -> Option<DVector<f64>>,
    q_des: &[f64],
) -> Option<Vec<f64>> {
    let nv = q_des.len();
    let gm0 = g_m(q_des)?;
    let gt0 = g_t(q_des)?;
    let h = 1e-6;
    let mut jac = DMatrix::zeros(nv, nv);
    let mut q = q_des.to_vec();
    for j in 0..nv {
        q[j] = q_des[j] + h;
        let (mp, tp) = (g_m(&q)?, g_t(&q)?);
        q[j] = q_des[j] - h;
        let (mm, tm) = (g_m(&q)?, g_t(&q)?);
        q[j] = q_des[j];
        for i in 0..nv {
            let dgm = (mp[i] - mm[i]) / (2.0 * h);
            let dgt = (tp[i] - tm[i]) / (2.0 * h);
            jac[(i, j)] = gain[i] * k_q[(i, j)] + dgt - gain[i] * dgm;
        }
    }
    let rhs = DVector::from_fn(nv, |i, _| gain[i] * gm0[i] - gt0[i]);
    let e = jac.lu().solve(&rhs)?;
    Some(e.iter().copied().collect())
}

/// The predicted rest offset of an arm run (module docs), with the truth's gravity and input
/// gain when there is a `[truth]`, else the model's own (then nonzero only without gravity
/// compensation). `None` when the target gain cannot be formed.
pub fn arm_predicted_offset(
    file: &str,
    spec: &ControllerSpec,
    plant: &mut ArmPlant,
    x_des: &DVector<f64>,
    truth: Option<(&mut ArmPlant, &DVector<f64>)>,
) -> Option<Vec<f64>> {
    let n = plant.state_dim();
    let nv = n / 2;
    let m = plant.input_dim();
    let q = spec
        .q
        .as_ref()
        .and_then(|s| s.to_matrix(file, "controller.Q", n).ok());
    let r = spec
        .r
        .as_ref()
        .and_then(|s| s.to_matrix(file, "controller.R", m).ok());
    let k_q = target_position_gain(spec, plant, x_des, q.as_ref(), r.as_ref())?;
    let q_des: Vec<f64> = x_des.iter().take(nv).copied().collect();
    let gc = spec.gravity_compensation;
    let grav = |p: &mut ArmPlant, q: &[f64]| -> Option<DVector<f64>> {
        let mut x = DVector::zeros(2 * nv);
        x.rows_mut(0, nv).copy_from_slice(q);
        let mut g = DVector::zeros(nv);
        p.gravity(&x, &mut g).ok()?;
        Some(g)
    };
    let ones = DVector::from_element(nv, 1.0);
    match truth {
        Some((tp, gain)) => {
            let mut gm = |q: &[f64]| {
                if gc {
                    grav(plant, q)
                } else {
                    Some(DVector::zeros(nv))
                }
            };
            let mut gt = |q: &[f64]| grav(tp, q);
            predicted_offset(&k_q, gain, &mut gm, &mut gt, &q_des)
        }
        None => {
            let mut tp = plant.clone();
            let mut gm = |q: &[f64]| {
                if gc {
                    grav(plant, q)
                } else {
                    Some(DVector::zeros(nv))
                }
            };
            let mut gt = |q: &[f64]| grav(&mut tp, q);
            predicted_offset(&k_q, &ones, &mut gm, &mut gt, &q_des)
        }
    }
}

//! Vehicle-model tests: the SDC against eq. 38, hover vs full model, energy balance of the full
//! model, and the actuated vehicle at hover and without gravity compensation.

use ballast_multirotor::model::{SdcA, SdcB};
use ballast_multirotor::{
    geometry::r_zyx, ActuatedVehicle, AllocationStrategy, HoverModel, RigidBodyModel, State,
    VehicleParams,
};
use nalgebra::{Vector3, Vector6};

struct Rng(u64);
impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sym(&mut self, a: f64) -> f64 {
        a * (2.0 * self.next_f64() - 1.0)
    }
}

fn state(rng: &mut Rng, pos: f64, ang: f64, yaw: f64, vel: f64, rate: f64) -> State {
    let mut x = State::zeros();
    for i in 0..3 {
        x[i] = rng.sym(pos);
        x[6 + i] = rng.sym(vel);
        x[9 + i] = rng.sym(rate);
    }
    x[3] = rng.sym(ang);
    x[4] = rng.sym(ang);
    x[5] = rng.sym(yaw);
    x
}

#[test]
fn sdc_reproduces_hover_model_exactly() {
    let p = VehicleParams::default();
    let h = HoverModel::new(&p).unwrap();
    let mut rng = Rng(39);
    let (mut a, mut b) = (SdcA::zeros(), SdcB::zeros());
    let mut xd = State::zeros();
    for _ in 0..500 {
        // Far from hover on purpose: the SDC is an exact factorization, not an approximation.
        let x = state(&mut rng, 5.0, 1.2, 3.0, 3.0, 3.0);
        let u = Vector6::from_fn(|j, _| if j < 3 { rng.sym(20.0) } else { rng.sym(0.5) });
        h.derivative(&x, &u, &mut xd).unwrap();
        h.sdc(&x, &mut a, &mut b).unwrap();
        let g = h.gravity_input(&x).unwrap();
        let gr = -(b * g);
        let sdc = a * x + b * u + gr;
        // eq. 38 solves J by Cholesky, the SDC uses J⁻¹ = T I⁻¹ Tᵀ: they agree to rounding,
        // cond(J) · eps · |ẋ| ≲ 1e-12 relative at |θ| ≤ 1.2.
        let scale = xd.norm().max(1.0);
        assert!((sdc - xd).norm() < 1e-12 * scale, "{}", (sdc - xd).norm());
    }
    // g(x) at R = I is the weight [0, 0, m g, 0, 0, 0].
    let g = h.gravity_input(&State::zeros()).unwrap();
    assert!((g - Vector6::new(0.0, 0.0, 1.2 * 9.81, 0.0, 0.0, 0.0)).norm() < 1e-15);
}

#[test]
fn hover_equals_full_at_level_hover() {
    let p = VehicleParams::default();
    let (h, f) = (
        HoverModel::new(&p).unwrap(),
        RigidBodyModel::new(&p).unwrap(),
    );
    let mut rng = Rng(7);
    let (mut xh, mut xf) = (State::zeros(), State::zeros());
    for _ in 0..50 {
        let mut x = State::zeros();
        x[0] = rng.sym(3.0);
        x[1] = rng.sym(3.0);
        x[2] = rng.sym(3.0);
        let u = Vector6::from_fn(|j, _| if j < 3 { rng.sym(20.0) } else { rng.sym(0.5) });
        h.derivative(&x, &u, &mut xh).unwrap();
        f.derivative(&x, &h.body_wrench(&x, &u).unwrap(), &mut xf)
            .unwrap();
        // Same equations, different rounding ((F − m g)/m vs F/m − g, Cholesky vs division):
        // a few ulps of |u|/m ≈ 20 m/s², i.e. < 5e-14.
        assert!((xh - xf).abs().max() < 5e-14, "{}", (xh - xf).abs().max());
    }
}

/// Max |ẋ_hover − ẋ_full| over |φ|, |θ|, |ψ| ≤ 0.1 rad, |p|, |q|, |r| ≤ 0.5 rad/s, |u|, |v|, |w|
/// ≤ 0.5 m/s, input u = g(x) + δ with |δF_j| ≤ 1 N, |δτ_j| ≤ 0.02 N m. Returns (translational
/// m/s², rotational rad/s²) maxima.
fn measured_bound(samples: usize) -> (f64, f64) {
    let p = VehicleParams::default();
    let (h, f) = (
        HoverModel::new(&p).unwrap(),
        RigidBodyModel::new(&p).unwrap(),
    );
    let mut rng = Rng(0xB0_0D);
    let (mut xh, mut xf) = (State::zeros(), State::zeros());
    let (mut et, mut er) = (0.0f64, 0.0f64);
    for k in 0..samples {
        let mut x = state(&mut rng, 1.0, 0.1, 0.1, 0.5, 0.5);
        if k < 64 {
            // corners of the box, where the bound is attained
            for (bit, idx) in [3usize, 4, 5, 9, 10, 11].iter().enumerate() {
                let lim = if *idx < 6 { 0.1 } else { 0.5 };
                x[*idx] = if k >> bit & 1 == 1 { lim } else { -lim };
            }
        }
        let mut u = h.gravity_input(&x).unwrap();
        for j in 0..6 {
            u[j] += if j < 3 { rng.sym(1.0) } else { rng.sym(0.02) };
        }
        h.derivative(&x, &u, &mut xh).unwrap();
        f.derivative(&x, &h.body_wrench(&x, &u).unwrap(), &mut xf)
            .unwrap();
        let d = xh - xf;
        // ξ̇ rows are identical by construction (same kinematics).
        assert!(d.fixed_rows::<6>(0).abs().max() < 1e-15);
        et = et.max(d.fixed_rows::<3>(6).abs().max());
        er = er.max(d.fixed_rows::<3>(9).abs().max());
    }
    (et, er)
}

#[test]
fn hover_vs_full_bound_near_hover() {
    let (et, er) = measured_bound(20_000);
    println!("max |dv1/dt| difference {et:.4} m/s^2, max |dv2/dt| difference {er:.4} rad/s^2");
    // Measured (docs/multirotor.md): 0.5685 m/s² and 0.8668 rad/s² over 20 000 seeded samples
    // and the 64 corners. Asserted with 5 % margin so a model change that widens the gap fails.
    assert!(et < 0.60 && er < 0.91, "{et} {er}");
    // and the gap is real (the hover model is an approximation): not below 50 % of it.
    assert!(et > 0.28 && er > 0.43);
}

#[test]
fn full_model_power_balance() {
    // Independent check of the rigid body: dE/dt of E = ½ m |υ1|² + ½ υ2ᵀ I υ2 + m g z computed
    // from ẋ must equal the power of the body wrench minus the drag dissipation.
    let p = VehicleParams::default();
    let f = RigidBodyModel::new(&p).unwrap();
    let i = Vector3::from(p.inertia);
    let mut rng = Rng(11);
    let mut xd = State::zeros();
    for _ in 0..200 {
        let x = state(&mut rng, 3.0, 1.2, 3.0, 3.0, 3.0);
        let w = Vector6::from_fn(|j, _| if j < 3 { rng.sym(20.0) } else { rng.sym(0.5) });
        f.derivative(&x, &w, &mut xd).unwrap();
        let v = x.fixed_rows::<3>(6);
        let om = x.fixed_rows::<3>(9);
        let edot = p.mass * v.dot(&xd.fixed_rows::<3>(6))
            + om.dot(&i.component_mul(&xd.fixed_rows::<3>(9)))
            + p.mass * p.gravity * xd[2];
        let vw = r_zyx(x[3], x[4], x[5]) * v;
        let power = w.fixed_rows::<3>(0).dot(&v) + w.fixed_rows::<3>(3).dot(&om)
            - vw.dot(&Vector3::from(p.drag_f).component_mul(&vw));
        assert!(
            (edot - power).abs() < 1e-12 * (1.0 + power.abs()),
            "{edot} vs {power}"
        );
    }
}

#[test]
fn actuated_vehicle_holds_hover_and_falls_without_compensation() {
    let p = VehicleParams::default();
    for strategy in [
        AllocationStrategy::Clip,
        AllocationStrategy::BoundedLeastSquares,
    ] {
        let mut v = ActuatedVehicle::new(&p, strategy).unwrap();
        let x = State::zeros();
        let mut xd = State::zeros();
        let g = v.hover_model().gravity_input(&x).unwrap();
        v.derivative(&x, &g, &mut xd).unwrap();
        assert!(xd.norm() < 1e-12, "hover is an equilibrium: {}", xd.norm());
        assert_eq!(v.last_allocation().saturated_count, 0);
        // Slightly tilted hover: g(x) = m g Rᵀ e3 holds it too, within the band. (The paper's
        // target attitude (0.1, 0.05, −0.05) does not fit the band: see the next test.)
        let mut xt = State::zeros();
        xt[3] = 0.02;
        xt[4] = 0.01;
        xt[5] = -0.05;
        let gt = v.hover_model().gravity_input(&xt).unwrap();
        let rep = v.allocate(&xt, &gt).unwrap().clone();
        v.dynamics_with_rotor_speeds(&xt, rep.omega_sq.as_slice(), &mut xd)
            .unwrap();
        // Rounding of M_X⁻¹ then M_X (cond 13) on ω² ≈ 9e4: ~1e-15 N, over I ≈ 3e-3 kg m².
        assert!(xd.norm() < 1e-12, "{}", xd.norm());
        assert_eq!(rep.saturated_count, 0);
        // Without gravity compensation the regulator's u settles near 0; take a slightly
        // downward force (F_z = −0.1 N): every ω² is negative, clipped to ω_min; the
        // six rotors at ω_min lift 6 k ω_min² cos α cos β = 6 · 2.98e-5 · 79992.8 · 0.75
        // = 10.727 N < m g = 11.772 N, so the vehicle sinks at (10.727 − 11.772) / 1.2
        // = −0.871 m/s².
        v.reset_stats();
        let u0 = Vector6::new(0.0, 0.0, -0.1, 0.0, 0.0, 0.0);
        v.derivative(&x, &u0, &mut xd).unwrap();
        let rep = v.last_allocation();
        if strategy == AllocationStrategy::Clip {
            assert_eq!(rep.negative_count, 6);
            assert!((xd[8] + 0.871).abs() < 1e-3, "{}", xd[8]);
        }
        assert!(xd[8] < -0.8);
        assert!(xd.iter().all(|v| v.is_finite()));
        assert_eq!(v.stats().negative_calls, 1);
        assert_eq!(v.stats().first_negative_call, Some(0));
    }
}

#[test]
fn errors_name_the_state() {
    let p = VehicleParams::default();
    let h = HoverModel::new(&p).unwrap();
    let mut x = State::zeros();
    x[4] = std::f64::consts::FRAC_PI_2;
    let mut xd = State::zeros();
    let e = h.derivative(&x, &Vector6::zeros(), &mut xd).unwrap_err();
    assert_eq!(e.variant_name(), "SingularEulerMap");
    x[4] = 0.0;
    x[7] = f64::NAN;
    let e = h.derivative(&x, &Vector6::zeros(), &mut xd).unwrap_err();
    assert!(e.to_string().contains("index 7"), "{e}");
}

#[test]
fn paper_target_attitude_cannot_be_held_inside_the_band() {
    // The paper's x_des attitude (φ, θ, ψ) = (0.1, 0.05, −0.05) needs the body force m g Rᵀ e3
    // (lateral parts ≈ −1.17 N, +0.58 N). Whatever the input reading, the mixer gets this F_B, and
    // M_X⁻¹ asks for [2318.0, 3226.1, 2903.3, 2377.9, 3172.2, 2793.4] rpm: four rotors outside
    // [2700, 2970] rpm. Reference for the numbers: examples/hover_speeds.rs (same computation,
    // printed); the check here is that the mixer reports the saturation rather than hiding it.
    let p = VehicleParams::default();
    let mut v = ActuatedVehicle::new(&p, AllocationStrategy::Clip).unwrap();
    let mut x = State::zeros();
    x[3] = 0.1;
    x[4] = 0.05;
    x[5] = -0.05;
    let g = v.hover_model().gravity_input(&x).unwrap();
    let r = v.allocate(&x, &g).unwrap();
    let rpm: Vec<f64> = r
        .omega_sq_unconstrained
        .iter()
        .map(|w2| w2.sqrt() * 60.0 / std::f64::consts::TAU)
        .collect();
    let expect = [2318.0, 3226.1, 2903.3, 2377.9, 3172.2, 2793.4];
    for i in 0..6 {
        assert!((rpm[i] - expect[i]).abs() < 0.1, "rotor {i}: {}", rpm[i]);
    }
    assert_eq!(r.saturated_rotors().collect::<Vec<_>>(), vec![0, 1, 3, 4]);
    assert!(r.unallocated.norm() > 0.1);
}

/// The paper-Fig. 12 reading: the world force R F_B fed to the mixer unrotated. At the paper's
/// tilted target, holding the weight (u = g(x), the body force m g Rᵀ e3) then asks for the level
/// hover speed on every rotor, ω² = m g / (n k cos α cos β) (the six tilted thrust axes share
/// the weight equally and their horizontal parts cancel), while the physical body-force reading
/// needs the spread [2318, 3226] rpm of docs/multirotor.md.
#[test]
fn world_unrotated_force_input_gives_level_hover_speeds_at_a_tilt() {
    use ballast_multirotor::{rad_s_to_rpm, MixerForceInput};
    // No saturation: compare the allocations themselves.
    let p = VehicleParams {
        omega_min: 0.0,
        omega_max: 1e4,
        ..VehicleParams::default()
    };
    let x = {
        let mut x = State::zeros();
        x[3] = 0.1;
        x[4] = 0.05;
        x[5] = -0.05;
        x
    };
    let level = (p.mass * p.gravity / (6.0 * p.lift_k * p.alpha.cos() * p.beta.cos())).sqrt();
    let mut v = ActuatedVehicle::new(&p, AllocationStrategy::Clip)
        .unwrap()
        .with_force_input(MixerForceInput::WorldUnrotated);
    assert_eq!(v.force_input(), MixerForceInput::WorldUnrotated);
    let g = v.hover_model().gravity_input(&x).unwrap();
    let rep = v.allocate(&x, &g).unwrap();
    for i in 0..6 {
        // M_X⁻¹ applied to [0, 0, m g, 0, 0, 0]: rounding of the LU inverse, ~1e-12 relative.
        assert!(
            (rep.omega[i] - level).abs() < 1e-9 * level,
            "rotor {}: {} vs {level}",
            i + 1,
            rep.omega[i]
        );
    }
    // The requested wrench is the world weight, not the body force.
    assert!((rep.requested[2] - p.mass * p.gravity).abs() < 1e-12);
    assert!(rep.requested[0].abs() < 1e-12 && rep.requested[1].abs() < 1e-12);
    // Default: the physical reading, four rotors off the level speed by > 2 % at this tilt.
    let mut b = ActuatedVehicle::new(&p, AllocationStrategy::Clip).unwrap();
    assert_eq!(b.force_input(), MixerForceInput::Body);
    let rep = b.allocate(&x, &g).unwrap();
    let (lo, hi) = rep
        .omega
        .iter()
        .fold((f64::INFINITY, 0.0f64), |a, w| (a.0.min(*w), a.1.max(*w)));
    assert!(
        (rad_s_to_rpm(lo) - 2318.0).abs() < 2.0,
        "{}",
        rad_s_to_rpm(lo)
    );
    assert!(
        (rad_s_to_rpm(hi) - 3226.0).abs() < 2.0,
        "{}",
        rad_s_to_rpm(hi)
    );
}

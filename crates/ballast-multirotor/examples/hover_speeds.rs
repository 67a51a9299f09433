//! Prints the rotor speeds that hold the vehicle at a given attitude (level and the paper's target).
use ballast_multirotor::{
    rad_s_to_rpm, ActuatedVehicle, AllocationStrategy, Spin, State, VehicleParams,
};

fn main() {
    for spin in [Spin::Cw, Spin::Ccw] {
        println!("first_rotor_spin = {spin:?}");
        let p = VehicleParams {
            first_rotor_spin: spin,
            ..VehicleParams::default()
        };
        let mut v = ActuatedVehicle::new(&p, AllocationStrategy::Clip).unwrap();
        println!(
            "cond(M_X) = {:.4}",
            v.mixer().conditioning().condition_number
        );
        for (phi, theta, psi) in [
            (0.0, 0.0, 0.0),
            (0.1, 0.05, -0.05),
            (0.1, 0.0, 0.0),
            (0.0, 0.05, 0.0),
            (0.02, 0.01, -0.05),
            (0.02, 0.0, 0.0),
        ] {
            let mut x = State::zeros();
            x[3] = phi;
            x[4] = theta;
            x[5] = psi;
            let g = v.hover_model().gravity_input(&x).unwrap();
            let r = v.allocate(&x, &g).unwrap();
            let unc: Vec<String> = r
                .omega_sq_unconstrained
                .iter()
                .map(|w2| format!("{:.1}", rad_s_to_rpm(w2.max(0.0).sqrt())))
                .collect();
            println!(
                "phi {phi} theta {theta} psi {psi}: unconstrained rpm [{}], saturated {}",
                unc.join(", "),
                r.saturated_count
            );
        }
    }
}

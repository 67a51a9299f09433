//! Keys that are valid but have no effect with the chosen controller kind or plant.
//!
//! Contract: [`inert_keys`] gives one message per such key, naming it and the kinds that read
//! it (`controller.F` with `kind = "sdre"`); `ballast run` prints them, the run goes on.

use super::controller::{ControllerKind, RawController};

/// Controller keys and the kinds that read them; a key given with another kind has no effect.
pub(super) const KEY_KINDS: &[(&str, &[ControllerKind])] = {
    use ControllerKind::*;
    &[
        ("Q", &[Lqr, Dlqr, Sdre, Sddre, Dsdre]),
        ("R", &[Lqr, Dlqr, Sdre, Sddre, Dsdre]),
        ("F", &[Sddre, Dsdre]),
        ("horizon", &[Sddre, Dsdre]),
        ("after_horizon", &[Sddre, Dsdre]),
        ("sample_time", &[Dlqr, Dsdre]),
        ("steps", &[Dsdre]),
        ("kp", &[PdGravity, ComputedTorque]),
        ("kd", &[PdGravity, ComputedTorque]),
        ("on_failure", &[Sdre, Sddre, Dsdre]),
        ("route", &[Sddre]),
    ]
};

/// Messages for the keys of `ctrl` that its kind does not read (and, on a `vehicle`, the
/// arm-only `input_limits`).
pub(super) fn inert_keys(ctrl: &RawController, vehicle: bool) -> Vec<String> {
    let kind = ctrl.kind.0;
    let mut w = Vec::new();
    for (k, kinds) in KEY_KINDS {
        if ctrl.given(k) && !kinds.contains(&kind) {
            let users: Vec<&str> = kinds.iter().map(|k| k.name()).collect();
            w.push(format!(
                "`controller.{k}` has no effect with kind {:?} (read by: {})",
                kind.name(),
                users.join(", ")
            ));
        }
    }
    if vehicle && ctrl.given("input_limits") {
        w.push(
            "`controller.input_limits` has no effect on a vehicle (rotor limits act through the \
             mixer: `plant.rotor_limits_rpm`)"
                .into(),
        );
    }
    w
}

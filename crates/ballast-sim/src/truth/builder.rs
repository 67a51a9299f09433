//! The truth arm's model spec: the nominal URDF's parsed spec with every link's mass m → s_m m
//! and inertia about the CoM I → s_I I (per link or for all), and the payload welded to its
//! frame by a fixed joint (mass, CoM, inertia in that frame's axes).

use super::spec::{err, LinkScale, TruthSpec};
use crate::SimError;
use ballast_dynamics::{InertialSpec, JointSpec, JointType, LinkSpec, ModelBuilder};

/// The truth arm's spec: the nominal URDF's `spec` with the link scales and the payload
/// applied (a link `ballast_truth_payload` welded by a fixed joint to the payload frame, appended
/// after the URDF's links and joints, as a URDF author would write it). `tip` is the default
/// payload frame. Errors name the `truth.*` key (an unknown link or frame).
pub fn truth_builder(
    file: &str,
    spec: &ModelBuilder,
    truth: &TruthSpec,
    tip: &str,
) -> Result<ModelBuilder, SimError> {
    let has_link = |name: &str| spec.links.iter().any(|l| l.name == name);
    for (key, sc) in [
        ("link_mass_scale", &truth.link_mass_scale),
        ("link_inertia_scale", &truth.link_inertia_scale),
    ] {
        if let Some(LinkScale::Links(m)) = sc {
            if let Some(bad) = m.keys().find(|l| !has_link(l)) {
                return Err(err(
                    file,
                    &format!("{key}.{bad}"),
                    format!("no link named {bad:?} in the URDF"),
                ));
            }
        }
    }
    let mut b = spec.clone();
    for l in b.links.iter_mut() {
        let ms = truth
            .link_mass_scale
            .as_ref()
            .map_or(1.0, |s| s.factor(&l.name));
        let is = truth
            .link_inertia_scale
            .as_ref()
            .map_or(1.0, |s| s.factor(&l.name));
        if let Some(i) = l.inertial.as_mut() {
            i.mass *= ms;
            for v in i.inertia.iter_mut() {
                *v *= is;
            }
        }
    }
    if let Some(p) = &truth.payload {
        let frame = p.frame.clone().unwrap_or_else(|| tip.to_string());
        let parent = if has_link(&frame) {
            frame.clone()
        } else {
            // A joint frame coincides with its child link's frame.
            spec.joints
                .iter()
                .find(|j| j.name == frame)
                .map(|j| j.child.clone())
                .ok_or_else(|| {
                    err(
                        file,
                        "payload.frame",
                        format!("no link or joint named {frame:?} in the URDF"),
                    )
                })?
        };
        let mut name = "ballast_truth_payload".to_string();
        while has_link(&name) {
            name.push('_');
        }
        b.links.push(LinkSpec {
            name: name.clone(),
            inertial: Some(InertialSpec {
                mass: p.mass,
                xyz: p.com,
                rpy: [0.0; 3],
                inertia: p.inertia,
            }),
        });
        b.joints.push(JointSpec::new(
            &format!("{name}_joint"),
            JointType::Fixed,
            &parent,
            &name,
        ));
    }
    Ok(b)
}

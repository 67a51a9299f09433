//! URDF text to [`ModelBuilder`].
//!
//! Our side reads the text once: one streaming pass of the XML parser that `urdf-rs` itself
//! uses (RustyXML) checks every event — malformed or too deeply nested XML is rejected before
//! any tree is built, joint types and names are reported with typed errors (urdf-rs would only
//! give a generic deserialisation message) — and feeds the same events to the DOM builder.
//! The pruned DOM is then handed to `urdf_rs::read_from_string` as text for the data, which
//! parses it again (twice: its own link/joint sort, then serde-xml-rs); so a URDF is parsed
//! three times in all, no longer four. Not done (issue 14 item 3): reading the data from our
//! DOM and dropping urdf-rs, which means re-implementing its version rules (URDF 1.1
//! `quat_xyzw`, 1.2 limits) and defaults. The semantic checks (links, cycles, inertias, ...)
//! happen in the builder.
//!
//! Before urdf-rs sees the document, everything the dynamics does not use is removed:
//! `<visual>` and `<collision>` of links (urdf-rs rejects geometry that urdfdom and
//! Pinocchio accept, e.g. a `<mesh>` without `filename` or an empty `<texture/>`, as in
//! iCub and Romeo) and every top-level element other than `<link>` and `<joint>`
//! (`<material>`, `<gazebo>`, `<transmission>`, ...).
use crate::error::DynamicsError;
use crate::model::{Loaded, Model};
use crate::spec::{InertialSpec, JointSpec, JointType, LinkSpec, LoadOptions, Mimic, ModelBuilder};

/// Deepest element nesting accepted (URDF needs 5; urdf-rs re-serialises recursively).
const MAX_DEPTH: usize = 64;

/// One streaming pass of the XML parser over the text: the checks (well-formed, one `<robot>`
/// root, nesting at most [`MAX_DEPTH`], every top-level `<joint>` named and of a known type,
/// every top-level `<link>` named) on each event, and the same events fed to the DOM builder
/// (stopped at the first builder error, which is reported only if the whole text passes the
/// checks, so that the checks' typed errors come first as they always did). Returns the
/// document with only `<link>` (without `<visual>`, `<collision>`) and `<joint>` elements under
/// `<robot>` (its attributes kept).
fn scan(xml: &str) -> Result<xml::Element, DynamicsError> {
    let mut p = xml::Parser::new();
    p.feed_str(xml);
    let mut builder = xml::ElementBuilder::new();
    let mut built: Option<Result<xml::Element, xml::BuilderError>> = None;
    let mut depth = 0usize;
    let mut saw_root = false;
    for ev in p {
        let ev = ev.map_err(|e| DynamicsError::MalformedXml {
            message: e.to_string(),
        })?;
        match &ev {
            xml::Event::ElementStart(tag) => {
                if depth == 0 {
                    if saw_root {
                        return Err(DynamicsError::MalformedXml {
                            message: "more than one top-level element".into(),
                        });
                    }
                    saw_root = true;
                    if tag.name != "robot" {
                        return Err(DynamicsError::MalformedUrdf {
                            what: format!("element <{}>", tag.name),
                            message: "the top-level element must be <robot>".into(),
                        });
                    }
                }
                if depth == 1 && tag.name == "joint" {
                    let name = tag.attributes.get(&("name".to_string(), None)).cloned();
                    let ty = tag.attributes.get(&("type".to_string(), None)).cloned();
                    let Some(name) = name else {
                        return Err(DynamicsError::MalformedUrdf {
                            what: "a <joint>".into(),
                            message: "missing attribute 'name'".into(),
                        });
                    };
                    let Some(ty) = ty else {
                        return Err(DynamicsError::MalformedUrdf {
                            what: format!("joint '{name}'"),
                            message: "missing attribute 'type'".into(),
                        });
                    };
                    match ty.as_str() {
                        // floating, planar and spherical joints are rejected by the builder
                        // only if they are part of the model (not above a chain's base)
                        "revolute" | "continuous" | "prismatic" | "fixed" | "floating"
                        | "planar" | "spherical" => {}
                        _ => {
                            return Err(DynamicsError::UnknownJointType {
                                joint: name,
                                joint_type: ty,
                            })
                        }
                    }
                }
                if depth == 1
                    && tag.name == "link"
                    && !tag.attributes.contains_key(&("name".to_string(), None))
                {
                    return Err(DynamicsError::MalformedUrdf {
                        what: "a <link>".into(),
                        message: "missing attribute 'name'".into(),
                    });
                }
                depth += 1;
                if depth > MAX_DEPTH {
                    return Err(DynamicsError::MalformedXml {
                        message: format!("elements nest deeper than {MAX_DEPTH} levels"),
                    });
                }
            }
            xml::Event::ElementEnd(_) => depth = depth.saturating_sub(1),
            _ => {}
        }
        if !matches!(built, Some(Err(_))) {
            if let Some(r) = builder.handle_event(Ok(ev)) {
                // the root element (the checks refuse a second one) or a nesting error
                if built.is_none() || r.is_err() {
                    built = Some(r);
                }
            }
        }
    }
    if !saw_root {
        return Err(DynamicsError::MalformedXml {
            message: "no element found".into(),
        });
    }
    if depth != 0 {
        return Err(DynamicsError::MalformedXml {
            message: "unexpected end of document".into(),
        });
    }
    let mut root = built
        .unwrap_or(Err(xml::BuilderError::NoElement))
        .map_err(|e| DynamicsError::MalformedXml {
            message: e.to_string(),
        })?;
    root.children.retain_mut(|c| match c {
        xml::Xml::ElementNode(e) if e.name == "link" => {
            e.children.retain(|c| {
                !matches!(c, xml::Xml::ElementNode(x) if x.name == "visual" || x.name == "collision")
            });
            true
        }
        xml::Xml::ElementNode(e) => e.name == "joint",
        _ => false,
    });
    Ok(root)
}

/// Parse URDF text into a builder (named after the robot).
fn parse(xml: &str) -> Result<ModelBuilder, DynamicsError> {
    let stripped = format!("{}", scan(xml)?);
    let robot = urdf_rs::read_from_string(&stripped).map_err(|e| DynamicsError::MalformedUrdf {
        what: "document".into(),
        message: e.to_string().replace('\n', " "),
    })?;
    let mut b = ModelBuilder::new();
    for l in &robot.links {
        // urdf-rs gives a zero inertial for links without <inertial>
        let i = &l.inertial;
        let spec = InertialSpec {
            mass: i.mass.value,
            xyz: i.origin.xyz.0,
            rpy: i.origin.rpy.0,
            inertia: [
                i.inertia.ixx,
                i.inertia.ixy,
                i.inertia.ixz,
                i.inertia.iyy,
                i.inertia.iyz,
                i.inertia.izz,
            ],
        };
        b.links.push(LinkSpec {
            name: l.name.clone(),
            inertial: Some(spec),
        });
    }
    for j in &robot.joints {
        let joint_type = match j.joint_type {
            urdf_rs::JointType::Revolute => JointType::Revolute,
            urdf_rs::JointType::Continuous => JointType::Continuous,
            urdf_rs::JointType::Prismatic => JointType::Prismatic,
            urdf_rs::JointType::Fixed => JointType::Fixed,
            urdf_rs::JointType::Floating => JointType::Floating,
            urdf_rs::JointType::Planar => JointType::Planar,
            urdf_rs::JointType::Spherical => JointType::Spherical,
        };
        let (damping, friction) = j
            .dynamics
            .as_ref()
            .map(|d| (d.damping, d.friction))
            .unwrap_or((0.0, 0.0));
        b.joints.push(JointSpec {
            name: j.name.clone(),
            joint_type,
            parent: j.parent.link.clone(),
            child: j.child.link.clone(),
            xyz: j.origin.xyz.0,
            rpy: j.origin.rpy.0,
            axis: j.axis.xyz.0,
            lower: j.limit.lower,
            upper: j.limit.upper,
            effort: j.limit.effort,
            velocity: j.limit.velocity,
            damping,
            friction,
            mimic: j.mimic.as_ref().map(|m| Mimic {
                joint: m.joint.clone(),
                multiplier: m.multiplier.unwrap_or(1.0),
                offset: m.offset.unwrap_or(0.0),
            }),
        });
    }
    b.name = robot.name;
    Ok(b)
}

fn read(path: &std::path::Path) -> Result<String, DynamicsError> {
    std::fs::read_to_string(path).map_err(|e| DynamicsError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

impl ModelBuilder {
    /// Parse URDF text into a builder, once: the links and joints as written (nothing
    /// validated, no option applied) and the robot's name. [`ModelBuilder::build`] then makes
    /// a [`Model`] with any [`LoadOptions`]; `Model::from_urdf_str(xml, opts)` is
    /// `ModelBuilder::from_urdf_str(xml)?.build(opts)` (for a robot named `""` the model keeps
    /// that name).
    pub fn from_urdf_str(xml: &str) -> Result<ModelBuilder, DynamicsError> {
        parse(xml)
    }

    /// [`ModelBuilder::from_urdf_str`] of a file's text (an `Io` error naming the path when it
    /// cannot be read).
    pub fn from_urdf_file(
        path: impl AsRef<std::path::Path>,
    ) -> Result<ModelBuilder, DynamicsError> {
        parse(&read(path.as_ref())?)
    }
}

impl Model {
    /// Load from a URDF file.
    pub fn from_urdf_file(
        path: impl AsRef<std::path::Path>,
        opts: &LoadOptions,
    ) -> Result<Loaded, DynamicsError> {
        Self::from_urdf_str(&read(path.as_ref())?, opts)
    }

    /// Load from URDF text.
    pub fn from_urdf_str(xml: &str, opts: &LoadOptions) -> Result<Loaded, DynamicsError> {
        let builder = parse(xml)?;
        crate::build::build(&builder, &builder.name, opts)
    }
}

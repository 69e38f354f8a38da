//! Loading a six-revolute-joint serial chain from URDF (with `urdf-rs`).
//!
//! The chain runs from the base link (named, or the one root of the link tree) to the
//! flange link (named, or the one leaf when the tree does not branch). Fixed joints on
//! the way are folded into the neighbouring joint origins; any other joint type, a
//! revolute joint without limits, a missing link or a branched tree without a named
//! flange is an error that names the file and the joint or link.
//!
//! Joint axes other than `z` are handled by turning each joint frame so that the axis
//! becomes its local `z` (see [`Chain`]); collision origins are carried along.

use super::chain::{Chain, JOINT_COUNT};
use super::model::{LinkCollider, Primitive, RobotModel};
use super::pose::Pose;
use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3};
use nalgebra::Rotation3;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Which links bound the chain. `None` means "find it": the base is the root of the link
/// tree and the flange its only leaf.
#[derive(Debug, Clone, Default)]
pub struct ChainEnds {
    /// The base link's name (default: the root of the tree).
    pub base_link: Option<String>,
    /// The flange link's name (default: the only leaf of an unbranched tree).
    pub flange_link: Option<String>,
}

/// Reads a URDF file and loads its arm.
///
/// # Errors
/// [`Error::Io`] when the file cannot be read; [`Error::Config`] naming the file and the
/// joint or link for invalid XML or a chain that is not six revolute joints with limits.
pub fn load_urdf_file(path: &Path, ends: &ChainEnds) -> Result<RobotModel> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        action: "cannot read the URDF file",
        source,
    })?;
    load_urdf_str(&text, path, ends)
}

/// Loads an arm from URDF text; `file` is only used in error messages.
///
/// # Errors
/// As [`load_urdf_file`], without the I/O error.
pub fn load_urdf_str(text: &str, file: &Path, ends: &ChainEnds) -> Result<RobotModel> {
    // urdf-rs parses with several XML back ends; never let a parser panic escape.
    let parsed = std::panic::catch_unwind(|| urdf_rs::read_from_string(text));
    let robot = match parsed {
        Ok(Ok(robot)) => robot,
        Ok(Err(e)) => {
            return Err(Error::Config {
                file: file.to_path_buf(),
                key: None,
                message: format!("not a valid URDF document: {e}"),
            });
        }
        Err(_) => {
            return Err(Error::Config {
                file: file.to_path_buf(),
                key: None,
                message: "not a valid URDF document (the XML parser failed)".into(),
            });
        }
    };
    Loader {
        file: file.to_path_buf(),
        robot: &robot,
    }
    .load(ends)
}

struct Loader<'a> {
    file: PathBuf,
    robot: &'a urdf_rs::Robot,
}

/// A link name and the transform from its frame to the frame of the body carrying it.
struct Attached {
    link: String,
    body: usize,
    link_in_body: Pose,
}

impl Loader<'_> {
    fn error(&self, key: impl Into<String>, message: impl Into<String>) -> Error {
        Error::Config {
            file: self.file.clone(),
            key: Some(key.into()),
            message: message.into(),
        }
    }

    fn load(&self, ends: &ChainEnds) -> Result<RobotModel> {
        let robot = self.robot;
        if robot.links.is_empty() {
            return Err(self.error("robot", "declares no <link>"));
        }
        let mut link_index: HashMap<String, usize> = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(l.name.clone(), i).is_some() {
                return Err(self.error(format!("link `{}`", l.name), "is declared twice"));
            }
        }
        // Child link name -> index of the joint that carries it.
        let mut parent_joint: HashMap<String, usize> = HashMap::new();
        let mut child_joints: HashMap<String, Vec<usize>> = HashMap::new();
        for (j, joint) in robot.joints.iter().enumerate() {
            for (role, name) in [("parent", &joint.parent.link), ("child", &joint.child.link)] {
                if !link_index.contains_key(name) {
                    return Err(self.error(
                        format!("joint `{}`", joint.name),
                        format!("its {role} link `{name}` is not declared as a <link>"),
                    ));
                }
            }
            if parent_joint.insert(joint.child.link.clone(), j).is_some() {
                return Err(self.error(
                    format!("link `{}`", joint.child.link),
                    "is the child of two joints: the links do not form a tree",
                ));
            }
            child_joints
                .entry(joint.parent.link.clone())
                .or_default()
                .push(j);
        }
        let base = match &ends.base_link {
            Some(name) => {
                if !link_index.contains_key(name) {
                    return Err(self.error(
                        format!("link `{name}`"),
                        "the base link named for the chain is not in the file",
                    ));
                }
                name.clone()
            }
            None => {
                let roots: Vec<&str> = robot
                    .links
                    .iter()
                    .map(|l| l.name.as_str())
                    .filter(|n| !parent_joint.contains_key(*n))
                    .collect();
                match roots.as_slice() {
                    [one] => (*one).to_string(),
                    [] => return Err(self.error("robot", "every link has a parent: a loop")),
                    many => {
                        return Err(self.error(
                            "robot",
                            format!(
                                "{} links have no parent ({}); name the base link",
                                many.len(),
                                many.join(", ")
                            ),
                        ));
                    }
                }
            }
        };
        let flange = match &ends.flange_link {
            Some(name) => {
                if !link_index.contains_key(name) {
                    return Err(self.error(
                        format!("link `{name}`"),
                        "the flange link named for the chain is not in the file",
                    ));
                }
                name.clone()
            }
            None => {
                // Walk down from the base; every link must have at most one child.
                let mut link = base.clone();
                let mut steps = 0;
                loop {
                    match child_joints.get(&link).map(Vec::as_slice) {
                        None | Some([]) => break link,
                        Some([j]) => link = robot.joints[*j].child.link.clone(),
                        Some(many) => {
                            let names: Vec<&str> = many
                                .iter()
                                .map(|j| robot.joints[*j].name.as_str())
                                .collect();
                            return Err(self.error(
                                format!("link `{link}`"),
                                format!(
                                    "the chain branches here (joints {}); not a serial chain \
                                     unless the flange link is named",
                                    names.join(", ")
                                ),
                            ));
                        }
                    }
                    steps += 1;
                    if steps > robot.joints.len() {
                        return Err(self.error("robot", "the joints form a loop"));
                    }
                }
            }
        };
        // The joints from the flange back up to the base.
        let mut path: Vec<usize> = Vec::new();
        let mut link = flange.clone();
        while link != base {
            let Some(&j) = parent_joint.get(&link) else {
                return Err(self.error(
                    format!("link `{flange}`"),
                    format!("is not below the base link `{base}`"),
                ));
            };
            path.push(j);
            link = robot.joints[j].parent.link.clone();
            if path.len() > robot.joints.len() {
                return Err(self.error("robot", "the joints form a loop"));
            }
        }
        path.reverse();
        self.build(base, flange, &path)
    }

    fn build(&self, base: String, flange: String, path: &[usize]) -> Result<RobotModel> {
        let robot = self.robot;
        let identity = Pose::identity();
        let mut origins = [identity; JOINT_COUNT];
        let mut lower = [0.0; JOINT_COUNT];
        let mut upper = [0.0; JOINT_COUNT];
        let mut joint_names: [String; JOINT_COUNT] = Default::default();
        // Alignment of the previous moving frame: URDF link frame = stored frame · alignᵀ.
        let mut align_prev = Mat3::identity();
        let mut fixed = identity; // link frame -> since the last moving joint's child link
        let mut moving = 0usize;
        let mut attached = vec![Attached {
            link: base.clone(),
            body: 0,
            link_in_body: identity,
        }];
        for &j in path {
            let joint = &robot.joints[j];
            let key = format!("joint `{}`", joint.name);
            let origin = Pose::from_xyz_rpy(joint.origin.xyz.0, joint.origin.rpy.0);
            if !within_extent(&joint.origin.xyz.0)
                || !joint.origin.rpy.0.iter().all(|v| v.is_finite())
            {
                return Err(self.error(
                    key,
                    format!("its <origin> must be finite and within ±{MAX_EXTENT_M} m"),
                ));
            }
            match joint.joint_type {
                urdf_rs::JointType::Fixed => {
                    fixed = fixed * origin;
                    attached.push(Attached {
                        link: joint.child.link.clone(),
                        body: moving,
                        link_in_body: Pose::from_rotation(align_prev.transpose()) * fixed,
                    });
                }
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    if moving == JOINT_COUNT {
                        return Err(self.error(
                            key,
                            format!(
                                "more than {JOINT_COUNT} revolute joints between `{base}` and \
                                 `{flange}`"
                            ),
                        ));
                    }
                    let axis = Vec3::from(joint.axis.xyz.0);
                    let norm = axis.norm();
                    if !norm.is_finite() || norm < 1e-9 {
                        return Err(self.error(key, "its <axis xyz> is zero or not finite"));
                    }
                    let align = alignment_to_z(&(axis / norm));
                    let (lo, hi) = if joint.joint_type == urdf_rs::JointType::Continuous {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    } else {
                        let l = &joint.limit;
                        if l.lower == 0.0 && l.upper == 0.0 {
                            return Err(self.error(
                                format!("{key}/limit"),
                                "a revolute joint needs <limit lower=… upper=…> (radians); \
                                 none given",
                            ));
                        }
                        if !l.lower.is_finite() || !l.upper.is_finite() {
                            return Err(self.error(
                                format!("{key}/limit"),
                                "a revolute joint needs finite lower and upper limits",
                            ));
                        }
                        if l.lower >= l.upper {
                            return Err(self.error(
                                format!("{key}/limit"),
                                format!("lower {} is not below upper {}", l.lower, l.upper),
                            ));
                        }
                        (l.lower, l.upper)
                    };
                    let stored = Pose::from_rotation(align_prev.transpose())
                        * fixed
                        * origin
                        * Pose::from_rotation(align);
                    origins[moving] = stored;
                    lower[moving] = lo;
                    upper[moving] = hi;
                    joint_names[moving] = joint.name.clone();
                    moving += 1;
                    align_prev = align;
                    fixed = identity;
                    attached.push(Attached {
                        link: joint.child.link.clone(),
                        body: moving,
                        link_in_body: Pose::from_rotation(align.transpose()),
                    });
                }
                ref other => {
                    return Err(self.error(
                        key,
                        format!(
                            "joint type {other:?} is not supported (only revolute, continuous \
                             and fixed)"
                        ),
                    ));
                }
            }
        }
        if moving != JOINT_COUNT {
            return Err(self.error(
                format!("link `{flange}`"),
                format!(
                    "the chain from `{base}` to `{flange}` has {moving} revolute joints; \
                     {JOINT_COUNT} are needed"
                ),
            ));
        }
        let chain = Chain {
            origins,
            flange: Pose::from_rotation(align_prev.transpose()) * fixed,
            zero_offsets_rad: [0.0; JOINT_COUNT],
            lower_rad: lower,
            upper_rad: upper,
        };
        let mut colliders = Vec::new();
        let mut ignored = Vec::new();
        let on_chain: HashMap<&str, &Attached> =
            attached.iter().map(|a| (a.link.as_str(), a)).collect();
        for link in &robot.links {
            let Some(a) = on_chain.get(link.name.as_str()) else {
                if !link.collision.is_empty() {
                    ignored.push(format!("link `{}`: not on the chain", link.name));
                }
                continue;
            };
            for (k, c) in link.collision.iter().enumerate() {
                let key = format!("link `{}`/collision[{k}]", link.name);
                let primitive = match &c.geometry {
                    urdf_rs::Geometry::Box { size } => Primitive::Cuboid {
                        half_extents: Vec3::from(size.0) * 0.5,
                    },
                    urdf_rs::Geometry::Cylinder { radius, length } => Primitive::Cylinder {
                        radius: *radius,
                        half_length: length * 0.5,
                    },
                    urdf_rs::Geometry::Capsule { radius, length } => Primitive::Capsule {
                        radius: *radius,
                        half_length: length * 0.5,
                    },
                    urdf_rs::Geometry::Sphere { radius } => Primitive::Sphere { radius: *radius },
                    urdf_rs::Geometry::Mesh { filename, .. } => {
                        ignored.push(format!("{key}: mesh `{filename}` is not used"));
                        continue;
                    }
                };
                if !primitive_is_valid(&primitive) {
                    return Err(self.error(
                        key,
                        format!("sizes must be finite, positive and at most {MAX_EXTENT_M} m"),
                    ));
                }
                if !c
                    .origin
                    .xyz
                    .0
                    .iter()
                    .chain(c.origin.rpy.0.iter())
                    .all(|v| v.is_finite())
                {
                    return Err(self.error(key, "its <origin> is not finite"));
                }
                colliders.push(LinkCollider {
                    body: a.body,
                    link_name: link.name.clone(),
                    pose_in_body: a.link_in_body
                        * Pose::from_xyz_rpy(c.origin.xyz.0, c.origin.rpy.0),
                    primitive,
                });
            }
        }
        Ok(RobotModel {
            name: robot.name.clone(),
            chain,
            joint_names,
            base_link: base,
            flange_link: flange,
            colliders,
            ignored_geometry: ignored,
        })
    }
}

/// The largest coordinate or size a robot file may use, metres: beyond it, a typo.
pub const MAX_EXTENT_M: f64 = 100.0;

fn within_extent(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite() && x.abs() <= MAX_EXTENT_M)
}

fn primitive_is_valid(p: &Primitive) -> bool {
    let ok = |v: f64| v.is_finite() && v > 0.0 && v <= MAX_EXTENT_M;
    match p {
        Primitive::Cuboid { half_extents } => half_extents.iter().all(|v| ok(*v)),
        Primitive::Cylinder {
            radius,
            half_length,
        } => ok(*radius) && ok(*half_length),
        Primitive::Capsule {
            radius,
            half_length,
        } => ok(*radius) && half_length.is_finite() && (0.0..=MAX_EXTENT_M).contains(half_length),
        Primitive::Sphere { radius } => ok(*radius),
    }
}

/// A rotation `S` with `S·ẑ = axis` (identity when the axis is already `z`).
fn alignment_to_z(axis: &Vec3) -> Mat3 {
    let z = Vec3::z();
    if (axis - z).norm() < 1e-15 {
        return Mat3::identity();
    }
    if (axis + z).norm() < 1e-12 {
        return *Rotation3::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI).matrix();
    }
    let rotation = Rotation3::rotation_between(&z, axis).unwrap_or_else(Rotation3::identity);
    *rotation.matrix()
}

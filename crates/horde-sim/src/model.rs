//! The Critterbot's body, wheels and sensor mounts, read from its URDF (`urdf/critterbot.urdf`).
//!
//! The file is parsed with the `urdf-rs` that `rapier3d-urdf` re-exports, checked (every joint
//! names known links; three continuous wheel joints on the root link at the robot seam's
//! [`CRITTERBOT_WHEEL_ANGLES_DEG`], their axes pointing at the centre so that a positive
//! rotation drives the rim along `(−sin φ, cos φ)`; every sensor frame present), and then
//! handed to `rapier3d-urdf`, whose rigid body and colliders for the root link become the
//! simulated chassis. The wheels' own links are not simulated as bodies: the omni drive
//! ([`super::drive`]) applies their traction to the chassis. Sensor frames are the fixed child
//! links `ir_distance_0..9`, `light_0..3`, `ir_light_0..7`, `thermal_0..7`, `imu`,
//! `magnetometer` and `charge_contacts`; a sensor looks along its frame's +x.

use std::path::Path;

use rapier3d::prelude::{Collider, ColliderBuilder, RigidBody, RigidBodyBuilder};
use rapier3d_urdf::urdf_rs;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfRobot};

use super::error::{SimError, read_text};
use horde_robot::CRITTERBOT_WHEEL_ANGLES_DEG;

pub use horde_robot::CRITTERBOT_URDF;

/// A 3-vector, f64.
pub(crate) type V3 = [f64; 3];

/// A rotation matrix, rows.
pub(super) type M3 = [[f64; 3]; 3];

pub(super) fn mat_vec(m: &M3, v: V3) -> V3 {
    [0, 1, 2].map(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

fn mat_mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            *cell = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// URDF's fixed-axis roll-pitch-yaw: `Rz(yaw)·Ry(pitch)·Rx(roll)`.
fn rpy_matrix(rpy: V3) -> M3 {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// A rigid transform, f64.
#[derive(Clone, Copy, Debug)]
pub(super) struct Frame {
    pub rotation: M3,
    pub translation: V3,
}

impl Frame {
    const IDENTITY: Frame = Frame {
        rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        translation: [0.0; 3],
    };

    pub fn from_urdf(pose: &urdf_rs::Pose) -> Self {
        Frame {
            rotation: rpy_matrix(pose.rpy.0),
            translation: pose.xyz.0,
        }
    }

    /// `self ∘ child`.
    pub fn then(&self, child: &Frame) -> Frame {
        let t = mat_vec(&self.rotation, child.translation);
        Frame {
            rotation: mat_mul(&self.rotation, &child.rotation),
            translation: [0, 1, 2].map(|i| self.translation[i] + t[i]),
        }
    }
}

/// A parsed URDF with its single root link: the pieces both robots' models share.
pub(super) struct UrdfTree {
    pub robot: urdf_rs::Robot,
    pub root: usize,
    source_name: String,
}

impl UrdfTree {
    /// Parses `text` and checks that every joint names known links and that exactly one link
    /// is nobody's child (the root).
    pub fn parse(text: &str, source_name: &str) -> Result<Self, SimError> {
        let err = |m: String| SimError::urdf(source_name, m);
        let robot = urdf_rs::read_from_string(text).map_err(|e| err(e.to_string()))?;
        let link_index = |name: &str| robot.links.iter().position(|l| l.name == name);
        for joint in &robot.joints {
            for end in [&joint.parent.link, &joint.child.link] {
                if link_index(end).is_none() {
                    return Err(err(format!(
                        "joint `{}` names link `{end}`, which is not defined",
                        joint.name
                    )));
                }
            }
        }
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&i| {
                !robot
                    .joints
                    .iter()
                    .any(|j| j.child.link == robot.links[i].name)
            })
            .collect();
        let [root] = roots[..] else {
            return Err(err(format!(
                "a robot needs exactly one root link, but it has {}",
                roots.len()
            )));
        };
        Ok(Self {
            robot,
            root,
            source_name: source_name.to_owned(),
        })
    }

    /// An error about this file.
    pub fn error(&self, message: impl Into<String>) -> SimError {
        SimError::urdf(&self.source_name, message)
    }

    pub fn root_name(&self) -> &str {
        &self.robot.links[self.root].name
    }

    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.robot.links.iter().position(|l| l.name == name)
    }

    /// The pose of a link in the root frame, through its chain of joints.
    pub fn frame_of(&self, name: &str) -> Result<Frame, SimError> {
        let mut frame = Frame::IDENTITY;
        let mut current = name.to_owned();
        for _ in 0..=self.robot.joints.len() {
            if current == self.root_name() {
                return Ok(frame);
            }
            let joint = self
                .robot
                .joints
                .iter()
                .find(|j| j.child.link == current)
                .ok_or_else(|| {
                    self.error(format!("link `{current}` is not attached to the robot"))
                })?;
            frame = Frame::from_urdf(&joint.origin).then(&frame);
            current = joint.parent.link.clone();
        }
        Err(self.error(format!("the joints above link `{name}` form a loop")))
    }

    /// The sensor frame `name`: where it sits and where its +x looks, in the root frame.
    pub fn mount(&self, name: &str) -> Result<Mount, SimError> {
        if self.link_index(name).is_none() {
            return Err(self.error(format!("it has no sensor frame `{name}`")));
        }
        let f = self.frame_of(name)?;
        Ok(Mount {
            position: f.translation,
            direction: [f.rotation[0][0], f.rotation[1][0], f.rotation[2][0]],
        })
    }

    /// The root link's mass (kg), yaw inertia about the centre of mass (kg·m²) and centre of
    /// mass (root frame, m). Errors: a mass or yaw inertia that is not positive.
    pub fn root_inertial(&self) -> Result<(f64, f64, V3), SimError> {
        let inertial = &self.robot.links[self.root].inertial;
        let mass = inertial.mass.value;
        if !(mass.is_finite() && mass > 0.0) {
            return Err(self.error(format!("the root link's mass is {mass}: it must be > 0")));
        }
        let com_frame = Frame::from_urdf(&inertial.origin);
        let t = &inertial.inertia;
        let i = [
            [t.ixx, t.ixy, t.ixz],
            [t.ixy, t.iyy, t.iyz],
            [t.ixz, t.iyz, t.izz],
        ];
        // The yaw inertia: ẑᵀ R I Rᵀ ẑ with R the inertial frame's rotation.
        let rz = [
            com_frame.rotation[2][0],
            com_frame.rotation[2][1],
            com_frame.rotation[2][2],
        ];
        let irz = mat_vec(&i, rz);
        let yaw_inertia = rz[0] * irz[0] + rz[1] * irz[1] + rz[2] * irz[2];
        if !(yaw_inertia.is_finite() && yaw_inertia > 0.0) {
            return Err(self.error(format!(
                "the root link's yaw inertia is {yaw_inertia}: it must be > 0"
            )));
        }
        Ok((mass, yaw_inertia, com_frame.translation))
    }

    /// The chassis: rapier-urdf's body and colliders for the root link with its mass
    /// properties ([`root_inertial`](Self::root_inertial)), and the farthest point of its
    /// colliders from the root origin, horizontally (m). It stays upright and on the floor
    /// (only x, y and yaw move), and never sleeps.
    pub fn chassis(&self) -> Result<ChassisModel, SimError> {
        let (mass, yaw_inertia, center_of_mass) = self.root_inertial()?;
        let options = UrdfLoaderOptions {
            rigid_body_blueprint: RigidBodyBuilder::dynamic()
                .can_sleep(false)
                .enabled_translations(true, true, false)
                .enabled_rotations(false, false, true),
            collider_blueprint: ColliderBuilder::default()
                .density(0.0)
                .friction(0.3)
                .restitution(0.0),
            ..UrdfLoaderOptions::default()
        };
        let loaded = UrdfRobot::from_robot(&self.robot, options, Path::new("."));
        let base = loaded
            .links
            .into_iter()
            .find(|l| l.urdf_link_index == self.root)
            .ok_or_else(|| self.error("rapier-urdf dropped the root link"))?;
        if base.colliders.is_empty() {
            return Err(self.error(format!(
                "the root link `{}` needs collision shapes (the body's)",
                self.root_name()
            )));
        }
        let colliders: Vec<Collider> = base.colliders.into_iter().map(|c| c.collider).collect();
        let mut reach: f64 = 0.0;
        for c in &colliders {
            let aabb = c.compute_aabb();
            for x in [aabb.mins.x, aabb.maxs.x] {
                for y in [aabb.mins.y, aabb.maxs.y] {
                    reach = reach.max((f64::from(x).powi(2) + f64::from(y).powi(2)).sqrt());
                }
            }
        }
        Ok(ChassisModel {
            name: self.robot.name.clone(),
            body: base.body,
            colliders,
            mass,
            yaw_inertia,
            center_of_mass,
            reach,
        })
    }
}

/// The radius of a wheel link's cylinder collision shape (a finite number > 0). Errors: a
/// message saying it has none.
fn cylinder_radius(link: &urdf_rs::Link) -> Result<f64, String> {
    link.collision
        .iter()
        .find_map(|c| match c.geometry {
            urdf_rs::Geometry::Cylinder { radius, .. } => Some(radius),
            _ => None,
        })
        .filter(|r| r.is_finite() && *r > 0.0)
        .ok_or_else(|| {
            format!(
                "wheel link `{}` needs a cylinder collision shape (its radius is the wheel's)",
                link.name
            )
        })
}

/// A wheel's moment of inertia about its axle, `aᵀ I a` with `a` the unit axis in the wheel
/// link's frame, and its joint's `<dynamics>` friction and damping. Errors: a message saying
/// that one of them is < 0.
fn axle_dynamics(
    joint: &urdf_rs::Joint,
    joint_name: &str,
    link: &urdf_rs::Link,
    a: V3,
) -> Result<(f64, f64, f64), String> {
    let t = &link.inertial.inertia;
    let m = [
        [t.ixx, t.ixy, t.ixz],
        [t.ixy, t.iyy, t.iyz],
        [t.ixz, t.iyz, t.izz],
    ];
    let ia = mat_vec(&m, a);
    let inertia = a[0] * ia[0] + a[1] * ia[1] + a[2] * ia[2];
    let (friction, damping) = joint
        .dynamics
        .as_ref()
        .map_or((0.0, 0.0), |d| (d.friction, d.damping));
    if !(friction >= 0.0 && damping >= 0.0 && inertia >= 0.0) {
        return Err(format!(
            "joint `{joint_name}`: friction, damping and the wheel's inertia must be ≥ 0"
        ));
    }
    Ok((inertia, friction, damping))
}

/// A continuous wheel joint on the root link, read from its URDF.
#[derive(Clone, Copy, Debug)]
pub(super) struct WheelJoint {
    /// The joint's frame in the root frame.
    pub frame: Frame,
    /// The unit rotation axis, root frame.
    pub axis: V3,
    /// The radius of the child link's cylinder collision shape, m.
    pub radius: f64,
    /// The child link's moment of inertia about the axle, kg·m².
    pub inertia: f64,
    /// `<dynamics friction>` (N·m) and `damping` (N·m·s/rad).
    pub friction: f64,
    pub damping: f64,
}

impl UrdfTree {
    /// The continuous joint `joint_name`, hanging from the root, with a cylinder wheel.
    pub fn wheel(&self, joint_name: &str) -> Result<WheelJoint, SimError> {
        let joint = self
            .robot
            .joints
            .iter()
            .find(|j| j.name == joint_name)
            .ok_or_else(|| self.error(format!("it has no joint `{joint_name}`")))?;
        if !matches!(joint.joint_type, urdf_rs::JointType::Continuous) {
            return Err(self.error(format!("joint `{joint_name}` must be continuous")));
        }
        if joint.parent.link != self.root_name() {
            return Err(self.error(format!(
                "joint `{joint_name}` must hang from the root link `{}`",
                self.root_name()
            )));
        }
        let frame = Frame::from_urdf(&joint.origin);
        let axis = mat_vec(&frame.rotation, joint.axis.xyz.0);
        let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        if norm == 0.0 || !norm.is_finite() {
            return Err(self.error(format!("joint `{joint_name}` has a zero axis")));
        }
        let axis = axis.map(|a| a / norm);
        let link = &self.robot.links[self
            .link_index(&joint.child.link)
            .expect("checked at parse")];
        let radius = cylinder_radius(link).map_err(|m| self.error(m))?;
        let a = joint.axis.xyz.0.map(|v| v / norm);
        let (inertia, friction, damping) =
            axle_dynamics(joint, joint_name, link, a).map_err(|m| self.error(m))?;
        Ok(WheelJoint {
            frame,
            axis,
            radius,
            inertia,
            friction,
            damping,
        })
    }
}

/// Where a sensor sits on the body and where it looks, in the base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mount {
    /// m, base frame (x forward, y left, z up from the floor).
    pub position: V3,
    /// The unit direction it looks along (its frame's +x).
    pub direction: V3,
}

/// What a robot model reads off its URDF's root link: the robot's name, the chassis body with
/// its colliders as rapier-urdf builds them, its mass properties, and its reach.
#[derive(Clone, Debug)]
pub struct ChassisModel {
    name: String,
    body: RigidBody,
    colliders: Vec<Collider>,
    /// kg (the Create's without cargo).
    pub mass: f64,
    /// kg·m² about the vertical axis through the centre of mass.
    pub yaw_inertia: f64,
    /// The centre of mass, base frame, m.
    pub center_of_mass: V3,
    /// The farthest point of the body from the base origin, horizontally, m.
    pub reach: f64,
}

impl ChassisModel {
    /// The robot's name in its URDF.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The chassis body as rapier-urdf built it (mass properties from the URDF, x, y and yaw
    /// free), at the origin.
    pub fn body(&self) -> &RigidBody {
        &self.body
    }

    /// The chassis colliders, relative to the body.
    pub fn colliders(&self) -> &[Collider] {
        &self.colliders
    }
}

/// A robot model read from a URDF ([`CritterbotModel`], [`CreateModel`](super::CreateModel)).
pub trait RobotModel: Sized {
    /// Builds the model from URDF text; `source_name` starts every error message.
    fn from_urdf_str(text: &str, source_name: &str) -> Result<Self, SimError>;

    /// Reads a URDF file of this robot.
    fn from_file(path: impl AsRef<Path>) -> Result<Self, SimError> {
        let (text, name) = read_text(path.as_ref())?;
        Self::from_urdf_str(&text, &name)
    }
}

/// One omni wheel, in the base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wheel {
    /// Its angle around the body centre, rad CCW from forward.
    pub angle: f64,
    /// Where it touches the floor, m (z = 0).
    pub contact: V3,
    /// The unit direction a positive rotation drives the robot: `(−sin φ, cos φ, 0)`.
    pub drive: V3,
    /// The unit direction across the rim, along which its rollers roll freely.
    pub lateral: V3,
    /// m.
    pub radius: f64,
    /// Its own moment of inertia about the axle, kg·m².
    pub inertia: f64,
    /// The gearbox's Coulomb friction at the wheel, N·m (URDF `<dynamics friction>`).
    pub friction: f64,
    /// The gearbox's viscous damping at the wheel, N·m·s/rad (URDF `<dynamics damping>`).
    pub damping: f64,
}

/// The Critterbot as the simulator builds it: a chassis body with its colliders, three omni
/// wheels, and the sensor mounts.
#[derive(Clone, Debug)]
pub struct CritterbotModel {
    pub chassis: ChassisModel,
    pub wheels: [Wheel; 3],
    pub ir_distance: [Mount; 10],
    pub light: [Mount; 4],
    pub ir_light: [Mount; 8],
    pub thermal: [Mount; 8],
    pub imu: Mount,
    pub magnetometer: Mount,
    pub charge_contacts: Mount,
}

impl CritterbotModel {
    /// The bundled Critterbot, `urdf/critterbot.urdf`.
    pub fn critterbot() -> Self {
        Self::from_urdf_str(CRITTERBOT_URDF, "urdf/critterbot.urdf")
            .expect("the bundled URDF is valid (checked by its tests)")
    }
}

impl RobotModel for CritterbotModel {
    fn from_urdf_str(text: &str, source_name: &str) -> Result<Self, SimError> {
        let err = |m: String| SimError::urdf(source_name, m);
        let tree = UrdfTree::parse(text, source_name)?;
        let robot = &tree.robot;
        let root_name = tree.root_name().to_owned();
        let link_index = |name: &str| tree.link_index(name);
        let mount = |name: &str| tree.mount(name);
        let mounts = |prefix: &str, count: usize| -> Result<Vec<Mount>, SimError> {
            (0..count)
                .map(|i| mount(&format!("{prefix}_{i}")))
                .collect()
        };

        let mut wheels = Vec::with_capacity(3);
        for (i, &expected_deg) in CRITTERBOT_WHEEL_ANGLES_DEG.iter().enumerate() {
            let joint_name = format!("wheel_{i}_joint");
            let joint = robot
                .joints
                .iter()
                .find(|j| j.name == joint_name)
                .ok_or_else(|| err(format!("it has no joint `{joint_name}`")))?;
            if !matches!(joint.joint_type, urdf_rs::JointType::Continuous) {
                return Err(err(format!("joint `{joint_name}` must be continuous")));
            }
            if joint.parent.link != root_name {
                return Err(err(format!(
                    "joint `{joint_name}` must hang from the root link `{root_name}`"
                )));
            }
            let frame = Frame::from_urdf(&joint.origin);
            let [x, y, _] = frame.translation;
            let angle = y.atan2(x);
            let off = (angle.to_degrees() - expected_deg + 540.0).rem_euclid(360.0) - 180.0;
            if off.abs() > 0.5 {
                return Err(err(format!(
                    "wheel {i} sits at {:.1}° but the robot seam puts it at {expected_deg}°",
                    angle.to_degrees()
                )));
            }
            let axis = mat_vec(&frame.rotation, joint.axis.xyz.0);
            let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
            if norm == 0.0 {
                return Err(err(format!("joint `{joint_name}` has a zero axis")));
            }
            let axis = axis.map(|a| a / norm);
            // A positive rotation about `axis` moves the floor contact by −r·(axis × ẑ), so the
            // robot goes along axis × ẑ = (a_y, −a_x, 0).
            let drive = [axis[1], -axis[0], 0.0];
            let expected = [-angle.sin(), angle.cos(), 0.0];
            let dot = drive[0] * expected[0] + drive[1] * expected[1];
            if dot < 0.99 {
                return Err(err(format!(
                    "joint `{joint_name}`'s axis must point at the body centre (horizontal), so that a positive rotation drives along (−sin φ, cos φ)"
                )));
            }
            let link = &robot.links[link_index(&joint.child.link).expect("checked above")];
            let radius = cylinder_radius(link).map_err(err)?;
            let a = joint.axis.xyz.0;
            let an = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            let (inertia, friction, damping) =
                axle_dynamics(joint, &joint_name, link, a.map(|v| v / an)).map_err(err)?;
            wheels.push(Wheel {
                angle,
                contact: [x, y, 0.0],
                drive,
                lateral: [angle.cos(), angle.sin(), 0.0],
                radius,
                inertia,
                friction,
                damping,
            });
        }

        Ok(CritterbotModel {
            chassis: tree.chassis()?,
            wheels: wheels.try_into().expect("three wheels"),
            ir_distance: mounts("ir_distance", 10)?.try_into().expect("ten mounts"),
            light: mounts("light", 4)?.try_into().expect("four mounts"),
            ir_light: mounts("ir_light", 8)?.try_into().expect("eight mounts"),
            thermal: mounts("thermal", 8)?.try_into().expect("eight mounts"),
            imu: mount("imu")?,
            magnetometer: mount("magnetometer")?,
            charge_contacts: mount("charge_contacts")?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundled_urdf_matches_the_robot_seam() {
        let m = CritterbotModel::critterbot();
        assert_eq!(m.chassis.name(), "critterbot");
        assert_eq!(m.chassis.colliders().len(), 2, "a cylinder and the tail");
        for (w, deg) in m.wheels.iter().zip(CRITTERBOT_WHEEL_ANGLES_DEG) {
            let phi = deg.to_radians();
            assert!((w.drive[0] + phi.sin()).abs() < 1e-9, "{w:?}");
            assert!((w.drive[1] - phi.cos()).abs() < 1e-9, "{w:?}");
            assert_eq!(w.radius, 0.035);
            assert!(w.friction > 0.0 && w.inertia > 0.0);
        }
        // Sensor frames: front IR looks forward, IRDistance7 straight right, the tail IR back.
        assert!((m.ir_distance[0].direction[0] - 1.0).abs() < 1e-9);
        assert!((m.ir_distance[7].direction[1] + 1.0).abs() < 1e-9);
        assert!(m.ir_distance[5].direction[0] < -0.8 && m.ir_distance[5].position[0] < -0.2);
        assert!(
            (m.light[3].direction[1] + 1.0).abs() < 1e-9,
            "Light3 faces right"
        );
        assert!(m.chassis.reach > 0.25 && m.chassis.reach < 0.32);
        assert_eq!(m.chassis.mass, 6.0);
    }

    #[test]
    fn a_wheel_off_its_angle_or_backwards_is_an_error() {
        let moved = CRITTERBOT_URDF.replace("0.100000 0.000000 0.035", "0.090000 0.020000 0.035");
        let err = CritterbotModel::from_urdf_str(&moved, "moved").unwrap_err();
        assert!(err.to_string().contains("wheel 0 sits at 12.5°"), "{err}");
        let reversed =
            CRITTERBOT_URDF.replacen("<axis xyz=\"-1 0 0\"/>", "<axis xyz=\"1 0 0\"/>", 1);
        let err = CritterbotModel::from_urdf_str(&reversed, "reversed").unwrap_err();
        assert!(err.to_string().contains("wheel_0_joint"), "{err}");
        let missing = CRITTERBOT_URDF.replace("\"light_2\"", "\"lamp_2\"");
        let err = CritterbotModel::from_urdf_str(&missing, "missing").unwrap_err();
        assert!(err.to_string().contains("light_2"), "{err}");
    }
}

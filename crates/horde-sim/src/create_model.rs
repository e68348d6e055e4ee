//! The iRobot Create's body, wheels and sensor mounts, read from its URDF (`urdf/create.urdf`),
//! as [`CritterbotModel`](super::CritterbotModel) reads the Critterbot's.
//!
//! The file is parsed with the `urdf-rs` that `rapier3d-urdf` re-exports and checked: two
//! continuous joints `wheel_left_joint` and `wheel_right_joint` on the root link, on one axle
//! across the body (the left one at +y), their axes along +y so that a positive rotation drives
//! the robot forward; the links `caster` and `cargo_bay`; the sensor frames `cliff_left`,
//! `cliff_front_left`, `cliff_front_right`, `cliff_right`, `wall_sensor`, `ir_receiver`,
//! `charge_contacts` and `camera`. `rapier3d-urdf` builds the root link's rigid body and
//! colliders: the simulated chassis, whose contacts are the bumper's. As for the Critterbot,
//! the wheels are not bodies of their own: the differential drive applies their traction to
//! the chassis.

use super::error::SimError;
use super::model::{ChassisModel, Mount, RobotModel, UrdfTree, V3};

pub use horde_robot::CREATE_URDF;

/// One drive wheel of the Create, in the base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveWheel {
    /// Where it touches the floor, m (z = 0).
    pub contact: V3,
    /// m.
    pub radius: f64,
    /// Its own moment of inertia about the axle, kg·m².
    pub inertia: f64,
    /// The gearbox's Coulomb friction at the wheel, N·m (URDF `<dynamics friction>`).
    pub friction: f64,
    /// The gearbox's viscous damping at the wheel, N·m·s/rad (URDF `<dynamics damping>`).
    pub damping: f64,
}

/// The camera's mount: where it sits and how it is turned, in the base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraMount {
    /// m.
    pub position: V3,
    /// The unit direction it looks along (its frame's +x).
    pub forward: V3,
    /// The unit direction of the image's up (its frame's +z).
    pub up: V3,
}

/// The Create as the simulator builds it: a chassis body with its colliders, two drive wheels
/// and a caster, the cargo bay, and the sensor mounts.
#[derive(Clone, Debug)]
pub struct CreateModel {
    pub chassis: ChassisModel,
    /// Left, then right.
    pub wheels: [DriveWheel; 2],
    /// The distance between the wheels' contacts, m.
    pub track: f64,
    /// Where the caster touches the floor, m (z = 0).
    pub caster: V3,
    /// Where a load in the cargo bay sits, m.
    pub cargo_bay: V3,
    /// Left, front left, front right, right: each looks down at the floor.
    pub cliff: [Mount; 4],
    /// The side wall sensor, looking right.
    pub wall: Mount,
    /// The omnidirectional IR receiver on top.
    pub ir_receiver: Mount,
    pub charge_contacts: Mount,
    pub camera: CameraMount,
}

impl CreateModel {
    /// The bundled Create, `urdf/create.urdf`.
    pub fn create() -> Self {
        Self::from_urdf_str(CREATE_URDF, "urdf/create.urdf")
            .expect("the bundled URDF is valid (checked by its tests)")
    }
}

impl RobotModel for CreateModel {
    fn from_urdf_str(text: &str, source_name: &str) -> Result<Self, SimError> {
        let tree = UrdfTree::parse(text, source_name)?;
        let mut wheels = Vec::with_capacity(2);
        for (joint_name, side) in [("wheel_left_joint", 1.0), ("wheel_right_joint", -1.0)] {
            let w = tree.wheel(joint_name)?;
            let [x, y, _] = w.frame.translation;
            if y * side <= 0.0 {
                return Err(tree.error(format!(
                    "joint `{joint_name}` sits at y = {y}: the left wheel needs y > 0, the right y < 0"
                )));
            }
            // A positive rotation about `axis` moves the floor contact by −r·(axis × ẑ), so
            // the robot goes along axis × ẑ = (a_y, −a_x, 0): forward needs the axis along +y.
            if w.axis[1] < 0.99 {
                return Err(tree.error(format!(
                    "joint `{joint_name}`'s axis must point along +y (left), so that a positive rotation drives forward"
                )));
            }
            wheels.push(DriveWheel {
                contact: [x, y, 0.0],
                radius: w.radius,
                inertia: w.inertia,
                friction: w.friction,
                damping: w.damping,
            });
        }
        let wheels: [DriveWheel; 2] = wheels.try_into().expect("two wheels");
        if (wheels[0].contact[0] - wheels[1].contact[0]).abs() > 1e-6 {
            return Err(tree.error("the two wheels must sit on one axle (the same x)".to_owned()));
        }
        let track = wheels[0].contact[1] - wheels[1].contact[1];
        let on_floor = |m: Mount| [m.position[0], m.position[1], 0.0];
        let caster = on_floor(tree.mount("caster")?);
        let cargo_bay = tree.mount("cargo_bay")?.position;
        let cliff = [
            "cliff_left",
            "cliff_front_left",
            "cliff_front_right",
            "cliff_right",
        ]
        .map(|name| tree.mount(name));
        let cliff = {
            let mut out = Vec::with_capacity(4);
            for m in cliff {
                let m = m?;
                if m.direction[2] > -0.9 {
                    return Err(tree.error(
                        "the cliff sensors' frames must look down (their +x along −z)".to_owned(),
                    ));
                }
                out.push(m);
            }
            out.try_into().expect("four cliff sensors")
        };
        let camera = {
            let f = tree.frame_of("camera")?;
            CameraMount {
                position: f.translation,
                forward: [f.rotation[0][0], f.rotation[1][0], f.rotation[2][0]],
                up: [f.rotation[0][2], f.rotation[1][2], f.rotation[2][2]],
            }
        };
        Ok(CreateModel {
            chassis: tree.chassis()?,
            wheels,
            track,
            caster,
            cargo_bay,
            cliff,
            wall: tree.mount("wall_sensor")?,
            ir_receiver: tree.mount("ir_receiver")?,
            charge_contacts: tree.mount("charge_contacts")?,
            camera,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundled_urdf_is_the_create() {
        let m = CreateModel::create();
        assert_eq!(m.chassis.name(), "create");
        assert_eq!(m.chassis.colliders().len(), 1, "the round body");
        assert!((m.track - 0.258).abs() < 1e-9, "{}", m.track);
        assert!(
            m.wheels
                .iter()
                .all(|w| w.radius == 0.036 && w.friction > 0.0)
        );
        // The bounding box's corner: at least the radius, at most its √2 multiple.
        let reach = m.chassis.reach;
        assert!((0.165..0.24).contains(&reach), "{reach}");
        assert!(m.caster[0] > 0.1, "the caster is at the front");
        // The wall sensor looks right; the cliff sensors look down, two on each side.
        assert!((m.wall.direction[1] + 1.0).abs() < 1e-9, "{:?}", m.wall);
        assert!(m.cliff[0].position[1] > 0.1 && m.cliff[3].position[1] < -0.1);
        assert!(m.cliff.iter().all(|c| c.direction[2] < -0.99));
        // The camera looks forward and a little down, its up mostly up.
        assert!(
            m.camera.forward[0] > 0.9 && m.camera.forward[2] < -0.2,
            "{:?}",
            m.camera
        );
        assert!(
            m.camera.up[2] > 0.9 && m.camera.up[0] > 0.2,
            "{:?}",
            m.camera
        );
        assert_eq!(m.chassis.mass, 3.6);
    }

    #[test]
    fn a_wheel_backwards_or_a_missing_sensor_is_an_error() {
        let reversed = CREATE_URDF.replacen("<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 -1 0\"/>", 1);
        let err = CreateModel::from_urdf_str(&reversed, "reversed").unwrap_err();
        assert!(err.to_string().contains("wheel_left_joint"), "{err}");
        let missing = CREATE_URDF.replace("\"wall_sensor\"", "\"side_sensor\"");
        let err = CreateModel::from_urdf_str(&missing, "missing").unwrap_err();
        assert!(err.to_string().contains("wall_sensor"), "{err}");
        let err = CreateModel::from_urdf_str("<robot", "broken").unwrap_err();
        assert!(
            err.to_string().starts_with("robot description broken"),
            "{err}"
        );
    }
}

//! A picture's content as plain data: what a simulated world looks like now — its floor and the
//! patches of other surfaces on it, tape, walls, lamps lit or dark, the dock, obstacles — and
//! which robots stand where. The simulator fills a [`SceneDescription`] in; a renderer draws it
//! without knowing the simulator. Frame: x east, y north, z up, metres, origin at the
//! south-west inner corner; angles as each field says.

use super::world::Pose2;

/// How a floor surface looks: its name (a renderer colours the usual ones, `wood`, `carpet`,
/// by name), its reflectance, and whether the wheels are off the ground on it.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceLook {
    pub name: String,
    /// 0 black … 1 white.
    pub reflectance: f64,
    pub lifted: bool,
}

/// A rectangle of the floor with its own surface (not clamped to the floor).
#[derive(Clone, Debug, PartialEq)]
pub struct FloorPatch {
    pub surface: SurfaceLook,
    pub min: [f64; 2],
    pub max: [f64; 2],
}

/// A strip of tape on the floor.
#[derive(Clone, Debug, PartialEq)]
pub struct TapeStrip {
    pub from: [f64; 2],
    pub to: [f64; 2],
    /// m.
    pub width: f64,
    /// 0 black … 1 white.
    pub reflectance: f64,
}

/// The walls around the floor, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Walls {
    pub height: f64,
    /// Outside the floor.
    pub thickness: f64,
}

/// A lamp on its stand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LampLook {
    /// The bulb, m.
    pub position: [f64; 3],
    pub lit: bool,
}

/// The charging dock: a box with its face at `position`, and the IR emitter on the face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DockLook {
    /// The centre of the contact plate on the floor plan, m.
    pub position: [f64; 2],
    /// The direction the face points, degrees counter-clockwise from east.
    pub facing_deg: f64,
    pub width: f64,
    pub depth: f64,
    pub height: f64,
    pub emitter_height: f64,
}

/// A fixed box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObstacleLook {
    /// The centre of its footprint, m.
    pub center: [f64; 2],
    /// Length, width and height, m.
    pub size: [f64; 3],
    /// Degrees counter-clockwise from east.
    pub yaw_deg: f64,
}

/// Which robot's body stands in a scene (its looks are its URDF's visuals).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RobotBody {
    Critterbot,
    Create,
}

/// A robot in a scene, at its pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacedRobot {
    pub body: RobotBody,
    pub pose: Pose2,
}

/// Everything a picture of a simulated world shows.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneDescription {
    /// The inner floor, m: x then y.
    pub size: [f64; 2],
    /// The surface everywhere but on the patches.
    pub floor: SurfaceLook,
    /// Drawn in order, each over the ones before.
    pub patches: Vec<FloorPatch>,
    pub tape: Vec<TapeStrip>,
    pub walls: Walls,
    pub lamps: Vec<LampLook>,
    pub dock: Option<DockLook>,
    pub obstacles: Vec<ObstacleLook>,
    pub robots: Vec<PlacedRobot>,
}

impl SceneDescription {
    /// The same scene with `body` standing at `pose`.
    pub fn with_robot(mut self, body: RobotBody, pose: Pose2) -> Self {
        self.robots.push(PlacedRobot { body, pose });
        self
    }
}

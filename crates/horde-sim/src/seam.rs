//! The twin's side of what crosses the robot seam into a scenario: both simulated robots
//! implement [`SimulatedRobot`] (the scripted [`WorldEvent`]s, the pose, the [`Landmark`]s),
//! and [`Pen::scene`] and [`World::scene`] fill in the plain [`SceneDescription`] (floor,
//! regions, tape, walls, lamps lit or dark, the dock, obstacles) that a renderer draws, so
//! that neither a scenario nor a renderer needs the simulator's own types.

use super::create::SimCreate;
use super::critterbot::SimCritterbot;
use super::error::SimError;
use super::pen::Pen;
use super::world::World;
use horde_robot::{
    CameraPose, DockLook, FloorPatch, LampLook, Landmark, ObstacleLook, Pose2, RobotBody,
    RobotError, SceneDescription, SimulatedRobot, SurfaceLook, TapeStrip, Walls, WorldEvent,
};

impl Pen {
    /// The pen as it is at time 0 (every lamp as its data says), with no robot in it.
    pub fn scene(&self) -> SceneDescription {
        let lamps: Vec<bool> = self.data().lamp.iter().map(|l| l.on).collect();
        self.scene_with_lamps(&lamps)
    }

    /// The pen with lamp `i` lit when `lamps[i]` (a missing entry: dark), with no robot in it.
    pub fn scene_with_lamps(&self, lamps: &[bool]) -> SceneDescription {
        let data = self.data();
        let look = |name: &str| {
            let index = self
                .surface_index(name)
                .expect("a checked pen names known surfaces");
            let surface = self.surface(index);
            SurfaceLook {
                name: name.to_owned(),
                reflectance: surface.reflectance,
                lifted: surface.lifted,
            }
        };
        SceneDescription {
            size: data.size,
            floor: look(&data.floor.surface),
            patches: data
                .floor
                .region
                .iter()
                .map(|r| FloorPatch {
                    surface: look(&r.surface),
                    min: r.min,
                    max: r.max,
                })
                .collect(),
            tape: data
                .tape
                .iter()
                .map(|t| TapeStrip {
                    from: t.from,
                    to: t.to,
                    width: t.width,
                    reflectance: t.reflectance,
                })
                .collect(),
            walls: Walls {
                height: data.wall.height,
                thickness: data.wall.thickness,
            },
            lamps: data
                .lamp
                .iter()
                .enumerate()
                .map(|(i, l)| LampLook {
                    position: l.position,
                    lit: lamps.get(i).copied().unwrap_or(false),
                })
                .collect(),
            dock: data.dock.as_ref().map(|d| DockLook {
                position: d.position,
                facing_deg: d.facing,
                width: d.width,
                depth: d.depth,
                height: d.height,
                emitter_height: d.emitter_height,
            }),
            obstacles: data
                .obstacle
                .iter()
                .map(|o| ObstacleLook {
                    center: o.center,
                    size: o.size,
                    yaw_deg: o.yaw,
                })
                .collect(),
            robots: Vec::new(),
        }
    }
}

impl World {
    /// The pen of this running world, its lamps as they are now, with no robot in it (a
    /// simulated robot adds itself: [`SimulatedRobot::scene`](horde_robot::SimulatedRobot)).
    pub fn scene(&self) -> SceneDescription {
        let lamps: Vec<bool> = (0..self.pen().data().lamp.len())
            .map(|i| self.lamp_on(i))
            .collect();
        self.pen().scene_with_lamps(&lamps)
    }
}

impl World {
    /// Where `landmark` is on the floor plan: the first lamp, the dock's contact plate, the
    /// centre of the pen.
    pub fn landmark(&self, landmark: Landmark) -> Option<[f64; 2]> {
        let pen = self.pen();
        match landmark {
            Landmark::Lamp => pen
                .data()
                .lamp
                .first()
                .map(|l| [l.position[0], l.position[1]]),
            Landmark::Dock => pen.data().dock.as_ref().map(|d| d.position),
            Landmark::Centre => {
                let [w, h] = pen.size();
                Some([w / 2.0, h / 2.0])
            }
        }
    }

    /// Carries out `event` where it changes the world itself (the lamp, the floor); the
    /// events that change the robot in it (its battery, its load) change nothing here.
    pub fn apply(&mut self, event: &WorldEvent) -> Result<(), SimError> {
        match event {
            WorldEvent::LampOff => self.set_lamp(0, false),
            WorldEvent::LampOn => self.set_lamp(0, true),
            WorldEvent::ChangeFloor(name) => self.set_floor(Some(name)),
            WorldEvent::AddLoad | WorldEvent::RemoveLoad | WorldEvent::ReplaceBattery => Ok(()),
        }
    }
}

/// A simulator error as a robot error of `robot`.
fn device(robot: &str) -> impl Fn(SimError) -> RobotError + '_ {
    move |e| RobotError::Device {
        robot: robot.to_owned(),
        message: e.to_string(),
    }
}

/// The Critterbot carries out the lamp, floor and battery events; it has no cargo bay.
impl SimulatedRobot for SimCritterbot {
    fn apply(&mut self, event: &WorldEvent) -> Result<(), RobotError> {
        match event {
            WorldEvent::LampOff | WorldEvent::LampOn | WorldEvent::ChangeFloor(_) => {
                self.world_mut().apply(event).map_err(device("critterbot"))
            }
            WorldEvent::ReplaceBattery => {
                self.replace_battery();
                Ok(())
            }
            WorldEvent::AddLoad | WorldEvent::RemoveLoad => Err(RobotError::Device {
                robot: "critterbot".into(),
                message: format!(
                    "{event:?} changes the Create's cargo, and this is the Critterbot"
                ),
            }),
        }
    }

    fn pose(&self) -> Pose2 {
        SimCritterbot::pose(self)
    }

    fn place(&mut self, pose: Pose2) -> Result<(), RobotError> {
        self.set_pose(pose).map_err(device("critterbot"))
    }

    fn landmark(&self, landmark: Landmark) -> Option<[f64; 2]> {
        self.world().landmark(landmark)
    }

    fn floor_size(&self) -> [f64; 2] {
        self.world().pen().size()
    }

    fn scene(&self) -> SceneDescription {
        self.world()
            .scene()
            .with_robot(RobotBody::Critterbot, SimCritterbot::pose(self))
    }
}

/// The Create carries out every event: the lamp, the floor, the battery, and the thesis's
/// load in its cargo bay (§9: 5 lb, `create.load_mass` of its configuration).
impl SimulatedRobot for SimCreate {
    fn apply(&mut self, event: &WorldEvent) -> Result<(), RobotError> {
        let result = match event {
            WorldEvent::LampOff | WorldEvent::LampOn | WorldEvent::ChangeFloor(_) => {
                self.world_mut().apply(event)
            }
            WorldEvent::AddLoad => {
                let load = self.config().create.load_mass;
                self.set_cargo_mass(load)
            }
            WorldEvent::RemoveLoad => self.set_cargo_mass(0.0),
            WorldEvent::ReplaceBattery => {
                self.replace_battery();
                Ok(())
            }
        };
        result.map_err(device("create"))
    }

    fn pose(&self) -> Pose2 {
        SimCreate::pose(self)
    }

    fn place(&mut self, pose: Pose2) -> Result<(), RobotError> {
        self.set_pose(pose).map_err(device("create"))
    }

    fn landmark(&self, landmark: Landmark) -> Option<[f64; 2]> {
        self.world().landmark(landmark)
    }

    fn floor_size(&self) -> [f64; 2] {
        self.world().pen().size()
    }

    fn camera(&self) -> Option<CameraPose> {
        Some(self.camera_pose())
    }

    fn scene(&self) -> SceneDescription {
        self.world()
            .scene()
            .with_robot(RobotBody::Create, SimCreate::pose(self))
    }
}

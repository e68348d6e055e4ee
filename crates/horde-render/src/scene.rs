//! The scene as triangles: the pen (floor regions coloured by surface, tape, walls, the lamp lit
//! or dark, the dock, obstacles) from a [`SceneDescription`], and robots from the `<visual>`
//! elements of their URDF at their poses. Everything is built on the CPU in the pen frame (x
//! east, y north, z up, metres) and handed to the [`Renderer`](super::Renderer) as one vertex
//! list.
//!
//! Colours are this crate's choice: each wall has its own tint (painted boards differ, and the
//! camera can tell them apart), the floor's colour follows its surface's name (wood, carpet) or
//! else its reflectance, tape is as dark as its reflectance.

use std::path::Path;
use std::sync::OnceLock;

use nalgebra::{Matrix3, Rotation3, Vector3};
use rapier3d_urdf::urdf_rs;

use super::error::RenderError;
use horde_robot::{
    CREATE_URDF, CRITTERBOT_URDF, DockLook, LampLook, Pose2, RobotBody, SceneDescription,
    SurfaceLook,
};

/// One vertex: position (pen frame), normal, colour, and whether it glows (drawn without
/// shading, like a lit lamp).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    /// Linear RGB in [0, 1], then 1.0 for an emissive surface, 0.0 for a shaded one.
    pub color: [f32; 4],
}

/// An RGB colour in [0, 1].
pub type Rgb = [f32; 3];

/// The colours the scene is drawn in.
pub mod palette {
    use super::Rgb;
    pub const WOOD: Rgb = [0.78, 0.62, 0.42];
    pub const CARPET: Rgb = [0.42, 0.36, 0.52];
    pub const LIFTED: Rgb = [0.25, 0.25, 0.25];
    /// South, north, west, east walls.
    pub const WALLS: [Rgb; 4] = [
        [0.86, 0.86, 0.80],
        [0.70, 0.80, 0.88],
        [0.88, 0.78, 0.70],
        [0.76, 0.88, 0.74],
    ];
    pub const LAMP_LIT: Rgb = [1.0, 0.95, 0.45];
    pub const LAMP_DARK: Rgb = [0.30, 0.28, 0.22];
    pub const DOCK: Rgb = [0.18, 0.26, 0.55];
    pub const EMITTER: Rgb = [0.85, 0.10, 0.10];
    pub const OBSTACLE: Rgb = [0.50, 0.36, 0.22];
    /// The room beyond the walls (the clear colour).
    pub const BACKGROUND: Rgb = [0.55, 0.60, 0.68];
    /// A robot link without a material colour.
    pub const ROBOT: Rgb = [0.75, 0.75, 0.78];
}

/// A part of the pen, to leave out of a picture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    Floor,
    /// A `[[floor.region]]`, by index.
    Region(usize),
    Tape(usize),
    /// 0 south, 1 north, 2 west, 3 east.
    Wall(usize),
    Lamp(usize),
    Dock,
    Obstacle(usize),
}

/// The segments of a cylinder's rim and a sphere's rings.
const SEGMENTS: usize = 32;

/// Triangles in the pen frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    vertices: Vec<Vertex>,
}

/// A rigid placement: rotation then translation.
#[derive(Clone, Copy, Debug)]
struct Placement {
    rotation: Matrix3<f32>,
    translation: Vector3<f32>,
}

impl Placement {
    fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    fn yaw(x: f64, y: f64, z: f64, yaw: f64) -> Self {
        Self {
            rotation: *Rotation3::from_axis_angle(&Vector3::z_axis(), yaw as f32).matrix(),
            translation: Vector3::new(x as f32, y as f32, z as f32),
        }
    }

    fn from_urdf(pose: &urdf_rs::Pose) -> Self {
        let [r, p, y] = pose.rpy.0;
        // URDF's fixed-axis roll-pitch-yaw: Rz(yaw)·Ry(pitch)·Rx(roll).
        let rotation = Rotation3::from_euler_angles(r as f32, p as f32, y as f32);
        let [tx, ty, tz] = pose.xyz.0;
        Self {
            rotation: *rotation.matrix(),
            translation: Vector3::new(tx as f32, ty as f32, tz as f32),
        }
    }

    /// `self ∘ child`.
    fn then(&self, child: &Placement) -> Placement {
        Placement {
            rotation: self.rotation * child.rotation,
            translation: self.translation + self.rotation * child.translation,
        }
    }

    fn point(&self, p: [f32; 3]) -> [f32; 3] {
        let v = self.rotation * Vector3::from(p) + self.translation;
        [v.x, v.y, v.z]
    }

    fn normal(&self, n: [f32; 3]) -> [f32; 3] {
        let v = self.rotation * Vector3::from(n);
        [v.x, v.y, v.z]
    }
}

/// A primitive shape, centred at its frame's origin (cylinders and capsules along z, as URDF).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Shape {
    Box([f64; 3]),
    Cylinder { radius: f64, length: f64 },
    Sphere(f64),
}

impl Scene {
    /// An empty scene.
    pub fn new() -> Self {
        Self::default()
    }

    /// Everything `description` shows: the pen, and its robots from their bundled URDFs.
    pub fn from_description(description: &SceneDescription) -> Self {
        let mut scene = Self::pen_parts(description, |_| true);
        for robot in &description.robots {
            scene.add_robot(RobotVisual::bundled(robot.body), robot.pose);
        }
        scene
    }

    /// The pen of `description`, without its robots.
    pub fn pen(description: &SceneDescription) -> Self {
        Self::pen_parts(description, |_| true)
    }

    /// The parts of the pen of `description` that `keep` keeps (its robots are left out).
    pub fn pen_parts(description: &SceneDescription, keep: impl Fn(Part) -> bool) -> Self {
        let mut scene = Self::new();
        let [sx, sy] = description.size;
        let floor_color = |s: &SurfaceLook| surface_color(&s.name, s.reflectance, s.lifted);
        if keep(Part::Floor) {
            scene.floor_rect([0.0, 0.0], [sx, sy], 0.0, floor_color(&description.floor));
        }
        for (i, r) in description.patches.iter().enumerate() {
            if !keep(Part::Region(i)) {
                continue;
            }
            let (min, max) = (
                clamp_to(r.min, description.size),
                clamp_to(r.max, description.size),
            );
            if min[0] < max[0] && min[1] < max[1] {
                scene.floor_rect(min, max, 0.001 * (i + 1) as f64, floor_color(&r.surface));
            }
        }
        let tape_z = 0.001 * (description.patches.len() + 2) as f64;
        for (i, tape) in description.tape.iter().enumerate() {
            if !keep(Part::Tape(i)) {
                continue;
            }
            let (a, b) = (tape.from, tape.to);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let length = (dx * dx + dy * dy).sqrt();
            let grey = tape.reflectance as f32;
            let center = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            scene.shape(
                &Placement::yaw(center[0], center[1], tape_z / 2.0, dy.atan2(dx)),
                Shape::Box([length + tape.width, tape.width, tape_z]),
                [grey, grey, grey],
                false,
            );
        }
        let (t, h) = (description.walls.thickness, description.walls.height);
        let walls = [
            ([sx / 2.0, -t / 2.0], [sx + 2.0 * t, t]),
            ([sx / 2.0, sy + t / 2.0], [sx + 2.0 * t, t]),
            ([-t / 2.0, sy / 2.0], [t, sy]),
            ([sx + t / 2.0, sy / 2.0], [t, sy]),
        ];
        for (i, ((center, size), color)) in walls.into_iter().zip(palette::WALLS).enumerate() {
            if !keep(Part::Wall(i)) {
                continue;
            }
            scene.shape(
                &Placement::yaw(center[0], center[1], h / 2.0, 0.0),
                Shape::Box([size[0], size[1], h]),
                color,
                false,
            );
        }
        for (i, lamp) in description.lamps.iter().enumerate() {
            if keep(Part::Lamp(i)) {
                scene.lamp(lamp);
            }
        }
        if let Some(dock) = description.dock.as_ref().filter(|_| keep(Part::Dock)) {
            scene.dock(dock);
        }
        for (i, o) in description.obstacles.iter().enumerate() {
            if !keep(Part::Obstacle(i)) {
                continue;
            }
            scene.shape(
                &Placement::yaw(
                    o.center[0],
                    o.center[1],
                    o.size[2] / 2.0,
                    o.yaw_deg.to_radians(),
                ),
                Shape::Box(o.size),
                palette::OBSTACLE,
                false,
            );
        }
        scene
    }

    /// A lamp, lit or dark, on its stand.
    fn lamp(&mut self, lamp: &LampLook) {
        let [x, y, z] = lamp.position;
        self.shape(
            &Placement::yaw(x, y, z, 0.0),
            Shape::Sphere(0.035),
            if lamp.lit {
                palette::LAMP_LIT
            } else {
                palette::LAMP_DARK
            },
            lamp.lit,
        );
        // Its stand, down to the floor.
        self.shape(
            &Placement::yaw(x, y, z / 2.0, 0.0),
            Shape::Cylinder {
                radius: 0.008,
                length: z,
            },
            palette::LAMP_DARK,
            false,
        );
    }

    /// The dock, and the emitter's red lens on its face.
    fn dock(&mut self, dock: &DockLook) {
        let f = dock.facing_deg.to_radians();
        let (c, s) = (f.cos(), f.sin());
        let center = [
            dock.position[0] - c * dock.depth / 2.0,
            dock.position[1] - s * dock.depth / 2.0,
        ];
        self.shape(
            &Placement::yaw(center[0], center[1], dock.height / 2.0, f),
            Shape::Box([dock.depth, dock.width, dock.height]),
            palette::DOCK,
            false,
        );
        self.shape(
            &Placement::yaw(
                dock.position[0] + c * 0.004,
                dock.position[1] + s * 0.004,
                dock.emitter_height,
                f,
            ),
            Shape::Box([0.008, 0.04, 0.03]),
            palette::EMITTER,
            true,
        );
    }

    /// Adds a robot's visuals at `pose` (on the floor, turned by `pose.theta` about z).
    pub fn add_robot(&mut self, robot: &RobotVisual, pose: Pose2) {
        let placement = Placement::yaw(pose.x, pose.y, 0.0, pose.theta);
        for v in &robot.vertices {
            self.vertices.push(Vertex {
                position: placement.point(v.position),
                normal: placement.normal(v.normal),
                color: v.color,
            });
        }
    }

    /// The scene with a robot added.
    pub fn with_robot(mut self, robot: &RobotVisual, pose: Pose2) -> Self {
        self.add_robot(robot, pose);
        self
    }

    /// Every vertex, three per triangle.
    pub fn vertices(&self) -> &[Vertex] {
        &self.vertices
    }

    /// The number of triangles.
    pub fn triangles(&self) -> usize {
        self.vertices.len() / 3
    }

    fn floor_rect(&mut self, min: [f64; 2], max: [f64; 2], z: f64, color: Rgb) {
        let z = z as f32;
        let [x0, y0] = min.map(|v| v as f32);
        let [x1, y1] = max.map(|v| v as f32);
        let up = [0.0, 0.0, 1.0];
        let corners = [[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]];
        self.quad(corners, up, color, false);
    }

    fn triangle(&mut self, p: [[f32; 3]; 3], normal: [f32; 3], color: Rgb, glow: bool) {
        let color = [color[0], color[1], color[2], if glow { 1.0 } else { 0.0 }];
        for position in p {
            self.vertices.push(Vertex {
                position,
                normal,
                color,
            });
        }
    }

    /// A quad with corners counter-clockwise seen from the side its normal points to.
    fn quad(&mut self, c: [[f32; 3]; 4], normal: [f32; 3], color: Rgb, glow: bool) {
        self.triangle([c[0], c[1], c[2]], normal, color, glow);
        self.triangle([c[0], c[2], c[3]], normal, color, glow);
    }

    fn shape(&mut self, at: &Placement, shape: Shape, color: Rgb, glow: bool) {
        let mut local = Scene::new();
        match shape {
            Shape::Box(size) => {
                let [hx, hy, hz] = size.map(|s| (s / 2.0) as f32);
                // Each face: its normal and two axes spanning it (u × v = normal).
                let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
                    ([1.0, 0.0, 0.0], [0.0, hy, 0.0], [0.0, 0.0, hz]),
                    ([-1.0, 0.0, 0.0], [0.0, 0.0, hz], [0.0, hy, 0.0]),
                    ([0.0, 1.0, 0.0], [0.0, 0.0, hz], [hx, 0.0, 0.0]),
                    ([0.0, -1.0, 0.0], [hx, 0.0, 0.0], [0.0, 0.0, hz]),
                    ([0.0, 0.0, 1.0], [hx, 0.0, 0.0], [0.0, hy, 0.0]),
                    ([0.0, 0.0, -1.0], [0.0, hy, 0.0], [hx, 0.0, 0.0]),
                ];
                for (n, u, v) in faces {
                    let c = [n[0] * hx, n[1] * hy, n[2] * hz];
                    let corner = |a: f32, b: f32| [0, 1, 2].map(|k| c[k] + a * u[k] + b * v[k]);
                    local.quad(
                        [
                            corner(-1.0, -1.0),
                            corner(1.0, -1.0),
                            corner(1.0, 1.0),
                            corner(-1.0, 1.0),
                        ],
                        n,
                        color,
                        glow,
                    );
                }
            }
            Shape::Cylinder { radius, length } => {
                let (r, hz) = (radius as f32, (length / 2.0) as f32);
                for i in 0..SEGMENTS {
                    let a0 = i as f32 / SEGMENTS as f32 * std::f32::consts::TAU;
                    let a1 = (i + 1) as f32 / SEGMENTS as f32 * std::f32::consts::TAU;
                    let (p0, p1) = ([a0.cos(), a0.sin()], [a1.cos(), a1.sin()]);
                    let mid = (a0 + a1) / 2.0;
                    local.quad(
                        [
                            [r * p0[0], r * p0[1], -hz],
                            [r * p1[0], r * p1[1], -hz],
                            [r * p1[0], r * p1[1], hz],
                            [r * p0[0], r * p0[1], hz],
                        ],
                        [mid.cos(), mid.sin(), 0.0],
                        color,
                        glow,
                    );
                    local.triangle(
                        [
                            [0.0, 0.0, hz],
                            [r * p0[0], r * p0[1], hz],
                            [r * p1[0], r * p1[1], hz],
                        ],
                        [0.0, 0.0, 1.0],
                        color,
                        glow,
                    );
                    local.triangle(
                        [
                            [0.0, 0.0, -hz],
                            [r * p1[0], r * p1[1], -hz],
                            [r * p0[0], r * p0[1], -hz],
                        ],
                        [0.0, 0.0, -1.0],
                        color,
                        glow,
                    );
                }
            }
            Shape::Sphere(radius) => {
                let r = radius as f32;
                let rings = SEGMENTS / 2;
                let point = |ring: usize, seg: usize| {
                    let theta = ring as f32 / rings as f32 * std::f32::consts::PI;
                    let phi = seg as f32 / SEGMENTS as f32 * std::f32::consts::TAU;
                    [
                        theta.sin() * phi.cos(),
                        theta.sin() * phi.sin(),
                        theta.cos(),
                    ]
                };
                for ring in 0..rings {
                    for seg in 0..SEGMENTS {
                        let c = [
                            point(ring, seg),
                            point(ring + 1, seg),
                            point(ring + 1, seg + 1),
                            point(ring, seg + 1),
                        ];
                        let mid = {
                            let s = [0, 1, 2].map(|k| c.iter().map(|p| p[k]).sum::<f32>());
                            let len = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
                            if len > 0.0 {
                                s.map(|v| v / len)
                            } else {
                                [0.0, 0.0, 1.0]
                            }
                        };
                        local.quad(c.map(|p| p.map(|v| v * r)), mid, color, glow);
                    }
                }
            }
        }
        for v in local.vertices {
            self.vertices.push(Vertex {
                position: at.point(v.position),
                normal: at.normal(v.normal),
                color: v.color,
            });
        }
    }
}

/// The colour of a floor surface: by its usual name, else a grey as bright as its reflectance.
fn surface_color(name: &str, reflectance: f64, lifted: bool) -> Rgb {
    match name {
        _ if lifted => palette::LIFTED,
        "wood" => palette::WOOD,
        "carpet" => palette::CARPET,
        _ => {
            let g = (0.15 + 0.8 * reflectance) as f32;
            [g, g, g]
        }
    }
}

fn clamp_to(p: [f64; 2], size: [f64; 2]) -> [f64; 2] {
    [p[0].clamp(0.0, size[0]), p[1].clamp(0.0, size[1])]
}

/// A robot's looks: the triangles of every `<visual>` of its URDF, in its base frame (the root
/// link's, z up from the floor), with each link placed by its joints at position zero.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotVisual {
    name: String,
    vertices: Vec<Vertex>,
}

impl RobotVisual {
    /// The bundled Critterbot, `urdf/critterbot.urdf`.
    pub fn critterbot() -> Self {
        Self::from_urdf_str(CRITTERBOT_URDF, "urdf/critterbot.urdf")
            .expect("the bundled URDF is drawable (checked by its tests)")
    }

    /// The bundled iRobot Create, `urdf/create.urdf`.
    pub fn create() -> Self {
        Self::from_urdf_str(CREATE_URDF, "urdf/create.urdf")
            .expect("the bundled URDF is drawable (checked by its tests)")
    }

    /// The bundled looks of `body`, read once.
    pub fn bundled(body: RobotBody) -> &'static Self {
        static CRITTERBOT: OnceLock<RobotVisual> = OnceLock::new();
        static CREATE: OnceLock<RobotVisual> = OnceLock::new();
        match body {
            RobotBody::Critterbot => CRITTERBOT.get_or_init(Self::critterbot),
            RobotBody::Create => CREATE.get_or_init(Self::create),
        }
    }

    /// Reads a URDF file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, RenderError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| RenderError::Urdf {
            source_name: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_urdf_str(&text, &path.display().to_string())
    }

    /// Builds the visual from URDF text; `source_name` starts every error message. Boxes,
    /// cylinders, capsules (drawn as cylinders) and spheres are drawn; a mesh is an error.
    pub fn from_urdf_str(text: &str, source_name: &str) -> Result<Self, RenderError> {
        let err = |message: String| RenderError::Urdf {
            source_name: source_name.to_owned(),
            message,
        };
        let robot = urdf_rs::read_from_string(text).map_err(|e| err(e.to_string()))?;
        let child_of = |link: &str| robot.joints.iter().find(|j| j.child.link == link);
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|l| child_of(l).is_none())
            .collect();
        if roots.len() != 1 {
            return Err(err(format!(
                "a robot needs exactly one root link, but it has {}",
                roots.len()
            )));
        }
        let frame_of = |name: &str| -> Result<Placement, RenderError> {
            let mut frame = Placement::identity();
            let mut current = name.to_owned();
            for _ in 0..=robot.joints.len() {
                let Some(joint) = child_of(&current) else {
                    return Ok(frame);
                };
                frame = Placement::from_urdf(&joint.origin).then(&frame);
                current = joint.parent.link.clone();
            }
            Err(err(format!("the joints above link `{name}` form a loop")))
        };
        let named_color = |name: &str| {
            robot
                .materials
                .iter()
                .find(|m| m.name == name)
                .and_then(|m| m.color.as_ref())
                .map(|c| c.rgba.0)
        };
        let mut scene = Scene::new();
        for link in &robot.links {
            let frame = frame_of(&link.name)?;
            for visual in &link.visual {
                let at = frame.then(&Placement::from_urdf(&visual.origin));
                let shape = match &visual.geometry {
                    urdf_rs::Geometry::Box { size } => Shape::Box(size.0),
                    urdf_rs::Geometry::Cylinder { radius, length }
                    | urdf_rs::Geometry::Capsule { radius, length } => Shape::Cylinder {
                        radius: *radius,
                        length: *length,
                    },
                    urdf_rs::Geometry::Sphere { radius } => Shape::Sphere(*radius),
                    urdf_rs::Geometry::Mesh { filename, .. } => {
                        return Err(err(format!(
                            "link `{}` has a mesh visual (`{filename}`): only boxes, cylinders, \
                             capsules and spheres are drawn",
                            link.name
                        )));
                    }
                };
                let sizes: Vec<f64> = match shape {
                    Shape::Box(s) => s.to_vec(),
                    Shape::Cylinder { radius, length } => vec![radius, length],
                    Shape::Sphere(r) => vec![r],
                };
                if sizes.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
                    return Err(err(format!(
                        "link `{}` has a visual with a size that is not a finite number > 0",
                        link.name
                    )));
                }
                let rgba = visual
                    .material
                    .as_ref()
                    .and_then(|m| {
                        m.color
                            .as_ref()
                            .map(|c| c.rgba.0)
                            .or_else(|| named_color(&m.name))
                    })
                    .unwrap_or([
                        f64::from(palette::ROBOT[0]),
                        f64::from(palette::ROBOT[1]),
                        f64::from(palette::ROBOT[2]),
                        1.0,
                    ]);
                let color = [0, 1, 2].map(|k| rgba[k].clamp(0.0, 1.0) as f32);
                scene.shape(&at, shape, color, false);
            }
        }
        if scene.vertices.is_empty() {
            return Err(err("it has no visual to draw".to_owned()));
        }
        Ok(Self {
            name: robot.name.clone(),
            vertices: scene.vertices,
        })
    }

    /// The robot's name in its URDF.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The number of triangles.
    pub fn triangles(&self) -> usize {
        self.vertices.len() / 3
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2 × 2 m pen with a strip of tape, a lit lamp and the dock.
    fn a_pen() -> SceneDescription {
        let wood = SurfaceLook {
            name: "wood".into(),
            reflectance: 0.6,
            lifted: false,
        };
        SceneDescription {
            size: [2.0, 2.0],
            floor: wood,
            patches: Vec::new(),
            tape: vec![horde_robot::TapeStrip {
                from: [0.5, 0.5],
                to: [1.5, 0.5],
                width: 0.05,
                reflectance: 0.05,
            }],
            walls: horde_robot::Walls {
                height: 0.3,
                thickness: 0.02,
            },
            lamps: vec![LampLook {
                position: [1.0, 1.9, 0.4],
                lit: true,
            }],
            dock: Some(DockLook {
                position: [0.0, 1.0],
                facing_deg: 0.0,
                width: 0.3,
                depth: 0.1,
                height: 0.1,
                emitter_height: 0.05,
            }),
            obstacles: Vec::new(),
            robots: Vec::new(),
        }
    }

    #[test]
    fn the_pen_and_the_critterbot_make_triangles() {
        let scene = Scene::from_description(&a_pen());
        // Floor 2, tape 12, walls 48, lamp and stand, dock and emitter 24.
        assert!(scene.triangles() > 100, "{}", scene.triangles());
        let robot = RobotVisual::critterbot();
        assert_eq!(robot.name(), "critterbot");
        assert!(RobotVisual::create().triangles() > 100);
        let with = scene.clone().with_robot(&robot, Pose2::new(1.0, 1.0, 0.0));
        assert_eq!(with.triangles(), scene.triangles() + robot.triangles());
        let described = Scene::from_description(
            &a_pen().with_robot(RobotBody::Critterbot, Pose2::new(1.0, 1.0, 0.0)),
        );
        assert_eq!(described, with);
        // The robot sits where it was put: its vertices surround (1, 1).
        let added = &with.vertices()[scene.vertices().len()..];
        let mean_x = added.iter().map(|v| v.position[0]).sum::<f32>() / added.len() as f32;
        assert!((mean_x - 1.0).abs() < 0.1, "{mean_x}");
    }

    #[test]
    fn a_mesh_visual_is_an_error_that_names_its_link() {
        let urdf = r#"<robot name="r"><link name="base"><visual><geometry>
            <mesh filename="body.stl"/></geometry></visual></link></robot>"#;
        let err = RobotVisual::from_urdf_str(urdf, "r.urdf").unwrap_err();
        assert!(err.to_string().contains("r.urdf: link `base`"), "{err}");
        let empty = r#"<robot name="r"><link name="base"/></robot>"#;
        let err = RobotVisual::from_urdf_str(empty, "r.urdf").unwrap_err();
        assert!(err.to_string().contains("no visual"), "{err}");
    }
}

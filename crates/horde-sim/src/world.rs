//! The physical pen: a rapier world (Z up, gravity −Z, 5 ms steps) holding the floor, the four
//! walls, the dock and any obstacles as fixed colliders, plus the pen's changing state — lamps
//! on or off (and their shades' temperatures), the room light, a floor surface swapped in at run
//! time — and the ray casts the sensors use.

use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::prelude::{
    ColliderBuilder, PhysicsWorld, QueryFilter, Ray, RigidBodyBuilder, RigidBodyHandle,
};

use super::error::SimError;
use super::model::V3;
use super::pen::{Pen, SurfaceData};

/// The physics step, s: it divides the Critterbot's 10 ms and the Create's 15 ms cycles.
pub const PHYSICS_STEP: f64 = 0.005;

/// The time constant of a lamp shade warming up or cooling down, s.
const SHADE_TIME_CONSTANT: f64 = 60.0;

fn v(p: V3) -> Vector {
    Vector::new(p[0] as f32, p[1] as f32, p[2] as f32)
}

#[derive(Clone, Debug)]
struct LampState {
    on: bool,
    shade: f64,
    next_switch: usize,
}

/// The pen in rapier, with its lamps and room light.
pub struct World {
    pen: Pen,
    physics: PhysicsWorld,
    lamps: Vec<LampState>,
    room_light: f64,
    next_room_switch: usize,
    floor_override: Option<usize>,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("pen", &self.pen.data().name)
            .field("bodies", &self.physics.bodies.len())
            .field("colliders", &self.physics.colliders.len())
            .finish_non_exhaustive()
    }
}

impl World {
    /// Builds the pen's fixed geometry.
    pub fn new(pen: Pen) -> Self {
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::new(0.0, 0.0, -9.81);
        physics.integration_parameters.dt = PHYSICS_STEP as f32;
        let data = pen.data().clone();
        let (statics, _) = physics.insert(
            RigidBodyBuilder::fixed(),
            ColliderBuilder::cuboid(
                (data.size[0] / 2.0 + data.wall.thickness) as f32,
                (data.size[1] / 2.0 + data.wall.thickness) as f32,
                0.025,
            )
            .translation(v([data.size[0] / 2.0, data.size[1] / 2.0, -0.025])),
        );
        let (sx, sy) = (data.size[0], data.size[1]);
        let (t, h) = (data.wall.thickness, data.wall.height);
        let walls = [
            // south, north: full length plus the corners; west, east: between them.
            ([sx / 2.0, -t / 2.0], [sx / 2.0 + t, t / 2.0]),
            ([sx / 2.0, sy + t / 2.0], [sx / 2.0 + t, t / 2.0]),
            ([-t / 2.0, sy / 2.0], [t / 2.0, sy / 2.0]),
            ([sx + t / 2.0, sy / 2.0], [t / 2.0, sy / 2.0]),
        ];
        for (center, half) in walls {
            physics.insert_collider(
                ColliderBuilder::cuboid(half[0] as f32, half[1] as f32, (h / 2.0) as f32)
                    .translation(v([center[0], center[1], h / 2.0]))
                    .friction(data.wall.friction as f32)
                    .restitution(0.0),
                Some(statics),
            );
        }
        let boxed = |center: [f64; 2], size: [f64; 3], yaw: f64| {
            ColliderBuilder::cuboid(
                (size[0] / 2.0) as f32,
                (size[1] / 2.0) as f32,
                (size[2] / 2.0) as f32,
            )
            .position(Pose::from_parts(
                v([center[0], center[1], size[2] / 2.0]),
                Rotation::from_rotation_z(yaw as f32),
            ))
            .friction(data.wall.friction as f32)
            .restitution(0.0)
        };
        if let Some(dock) = &data.dock {
            let f = dock.facing.to_radians();
            let center = [
                dock.position[0] - f.cos() * dock.depth / 2.0,
                dock.position[1] - f.sin() * dock.depth / 2.0,
            ];
            physics.insert_collider(
                boxed(center, [dock.depth, dock.width, dock.height], f),
                Some(statics),
            );
        }
        for o in &data.obstacle {
            physics.insert_collider(boxed(o.center, o.size, o.yaw.to_radians()), Some(statics));
        }
        // Put the fixed colliders into the broad phase, so that ray casts see them before the
        // first step.
        physics.detect_collisions(&(), &());
        let lamps = data
            .lamp
            .iter()
            .map(|l| LampState {
                on: l.on,
                shade: if l.on {
                    l.temperature
                } else {
                    data.room.temperature
                },
                next_switch: 0,
            })
            .collect();
        Self {
            room_light: data.room.light,
            pen,
            physics,
            lamps,
            next_room_switch: 0,
            floor_override: None,
        }
    }

    /// The pen it was built from.
    pub fn pen(&self) -> &Pen {
        &self.pen
    }

    /// The rapier world, read-only (for a renderer, or a test that looks at the contacts).
    pub fn physics(&self) -> &PhysicsWorld {
        &self.physics
    }

    pub(crate) fn physics_mut(&mut self) -> &mut PhysicsWorld {
        &mut self.physics
    }

    /// Whether lamp `index` is lit (false for a lamp that does not exist).
    pub fn lamp_on(&self, index: usize) -> bool {
        self.lamps.get(index).is_some_and(|l| l.on)
    }

    /// Lamp `index`'s shade temperature, °C.
    pub fn lamp_shade_temperature(&self, index: usize) -> Option<f64> {
        self.lamps.get(index).map(|l| l.shade)
    }

    /// Switches lamp `index` on or off now (until its next scripted switch). Errors: no such lamp.
    pub fn set_lamp(&mut self, index: usize, on: bool) -> Result<(), SimError> {
        let count = self.lamps.len();
        let lamp = self.lamps.get_mut(index).ok_or_else(|| {
            SimError::config("lamp", index, &format!("the pen has {count} lamps"))
        })?;
        lamp.on = on;
        Ok(())
    }

    /// The room light now, Light counts.
    pub fn room_light(&self) -> f64 {
        self.room_light
    }

    /// Sets the room light now (until its next scripted switch), Light counts.
    pub fn set_room_light(&mut self, light: f64) -> Result<(), SimError> {
        if !(light.is_finite() && light >= 0.0) {
            return Err(SimError::config(
                "room light",
                light,
                "it must be finite and ≥ 0",
            ));
        }
        self.room_light = light;
        Ok(())
    }

    /// Covers the whole floor with surface `name` (the stopping-time experiment swaps carpet,
    /// air and wood), or restores the pen's floor with `None`. Errors: an unknown surface.
    pub fn set_floor(&mut self, name: Option<&str>) -> Result<(), SimError> {
        self.floor_override = match name {
            None => None,
            Some(n) => Some(self.pen.surface_index(n).ok_or_else(|| {
                SimError::config(
                    "floor",
                    format!("`{n}`"),
                    &format!("known surfaces: {}", self.pen.surface_names().join(", ")),
                )
            })?),
        };
        Ok(())
    }

    /// The surface under floor point `(x, y)`.
    pub fn surface_at(&self, x: f64, y: f64) -> &SurfaceData {
        let index = self
            .floor_override
            .unwrap_or_else(|| self.pen.surface_index_at(x, y));
        self.pen.surface(index)
    }

    /// The reflectance of the floor at `(x, y)` as a downward IR sensor sees it: the pen's
    /// (a tape's where one covers it, else the surface's), or the swapped-in surface's where
    /// [`set_floor`](Self::set_floor) covered the whole floor.
    pub fn floor_reflectance(&self, x: f64, y: f64) -> f64 {
        match self.floor_override {
            None => self.pen.floor_reflectance(x, y),
            Some(index) => self.pen.surface(index).reflectance,
        }
    }

    /// Applies the scripted switches due by `time` and moves the shades' temperatures on by `dt`.
    pub(crate) fn advance_environment(&mut self, time: f64, dt: f64) {
        let data = self.pen.data();
        while let Some(s) = data.room.switch.get(self.next_room_switch) {
            if s.at > time {
                break;
            }
            self.room_light = s.light;
            self.next_room_switch += 1;
        }
        let room = data.room.temperature;
        let decay = (-dt / SHADE_TIME_CONSTANT).exp();
        for (lamp, state) in data.lamp.iter().zip(&mut self.lamps) {
            while let Some(s) = lamp.switch.get(state.next_switch) {
                if s.at > time {
                    break;
                }
                state.on = s.on;
                state.next_switch += 1;
            }
            let target = if state.on { lamp.temperature } else { room };
            state.shade = target + (state.shade - target) * decay;
        }
    }

    /// The first fixed surface along the ray from `origin` in unit direction `dir`, within
    /// `max` m, ignoring `exclude`'s colliders: its distance and the cosine of the incidence.
    pub fn cast_ray(
        &self,
        origin: V3,
        dir: V3,
        max: f64,
        exclude: Option<RigidBodyHandle>,
    ) -> Option<(f64, f64)> {
        let mut filter = QueryFilter::default();
        if let Some(body) = exclude {
            filter = filter.exclude_rigid_body(body);
        }
        let query = self.physics.query_pipeline_with_filter(filter);
        let ray = Ray::new(v(origin), v(dir));
        query
            .cast_ray_and_get_normal(&ray, max as f32, true)
            .map(|(_, hit)| {
                let n = hit.normal;
                let cos =
                    -(f64::from(n.x) * dir[0] + f64::from(n.y) * dir[1] + f64::from(n.z) * dir[2]);
                (f64::from(hit.time_of_impact), cos.clamp(0.0, 1.0))
            })
    }

    /// Whether nothing but `exclude` stands between `from` and `to`.
    pub fn line_of_sight(&self, from: V3, to: V3, exclude: Option<RigidBodyHandle>) -> bool {
        let d = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if len < 1e-9 {
            return true;
        }
        let mut filter = QueryFilter::default();
        if let Some(body) = exclude {
            filter = filter.exclude_rigid_body(body);
        }
        let query = self.physics.query_pipeline_with_filter(filter);
        let ray = Ray::new(v(from), v(d.map(|x| x / len)));
        query.cast_ray(&ray, (len - 0.002) as f32, true).is_none()
    }

    /// One physics step.
    pub(crate) fn step(&mut self) {
        self.physics.step();
    }
}

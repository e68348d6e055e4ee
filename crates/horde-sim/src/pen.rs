//! The pen as data (thesis §3.3): its size and walls, the room's light and temperature,
//! lamps, the charging dock, magnetic anomalies, tape on the floor, floor surfaces and regions,
//! obstacles. [`PenData`] is the serde form (TOML, `deny_unknown_fields`; the bundled pen is
//! `assets/pen.toml`); [`PenData::check`] validates it once into a [`Pen`], whose errors name the
//! offending field (`lamp[0].intensity`), and whose lookups the simulator's hot loop uses
//! without re-checking.
//!
//! Frame: x east, y north, z up, metres, origin at the south-west inner corner; angles in
//! degrees counter-clockwise from east.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::error::{SimError, read_text};

/// The bundled pen, `assets/pen.toml`.
pub const RLAI_PEN_TOML: &str = include_str!("../../../assets/pen.toml");

/// The walls around the pen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallData {
    /// m.
    pub height: f64,
    /// m, outside the floor.
    pub thickness: f64,
    /// Coulomb friction of the robot sliding along a wall.
    pub friction: f64,
}

/// A scripted change of the room light.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoomSwitch {
    /// s of simulated time.
    pub at: f64,
    /// The new room light, Light counts.
    pub light: f64,
}

/// The room around the pen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoomData {
    /// Air temperature, °C.
    pub temperature: f64,
    /// Ambient light that every light sensor adds, Light counts.
    pub light: f64,
    /// Ambient infrared that every IR-light sensor adds, IRLight counts.
    #[serde(default)]
    pub infrared: f64,
    /// Scripted changes of the room light, in time order.
    #[serde(default)]
    pub switch: Vec<RoomSwitch>,
}

/// A scripted switch of a lamp.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LampSwitch {
    /// s of simulated time.
    pub at: f64,
    pub on: bool,
}

/// A lamp: a point source of light, infrared and heat.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LampData {
    pub name: String,
    /// m, inside the pen.
    pub position: [f64; 3],
    /// Light counts a sensor facing it head-on reads at 1 m.
    pub intensity: f64,
    /// IRLight counts a sensor facing it head-on reads at 1 m.
    #[serde(default)]
    pub infrared: f64,
    /// The shade's temperature when lit, °C.
    pub temperature: f64,
    /// Effective radiating area for the thermal sensors, m².
    pub radiating_area: f64,
    /// Whether it is lit at time 0.
    pub on: bool,
    /// Scripted switches, in time order.
    #[serde(default)]
    pub switch: Vec<LampSwitch>,
}

/// The charging dock: a box against which the robot docks, with an IR emitter on its face.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DockData {
    /// The centre of the contact plate on the floor plan, m.
    pub position: [f64; 2],
    /// The direction the face points, degrees.
    pub facing: f64,
    pub width: f64,
    pub depth: f64,
    pub height: f64,
    /// The emitter's height, m.
    pub emitter_height: f64,
    /// The IR pulse rate, Hz (50 on the Critterbot's charger).
    pub pulse_hz: f64,
    /// IRLight counts at 1 m on the beam axis while the pulse is on.
    pub intensity: f64,
    /// Degrees off the axis at which the beam goes dark.
    pub beam_half_angle: f64,
}

/// The Earth's magnetic field in the pen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EarthFieldData {
    /// µT, towards magnetic north.
    pub horizontal: f64,
    /// µT, downwards (positive in the northern hemisphere).
    pub down: f64,
    /// The direction of magnetic north, degrees.
    pub north: f64,
}

/// A magnetic dipole (a cable or magnet in or under the floor).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MagnetData {
    /// m (z < 0 is under the floor).
    pub position: [f64; 3],
    /// A·m², pen frame.
    pub moment: [f64; 3],
}

/// A strip of tape on the floor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TapeData {
    pub from: [f64; 2],
    pub to: [f64; 2],
    /// m.
    pub width: f64,
    /// 0 black … 1 white.
    pub reflectance: f64,
}

/// A rectangle of the floor with its own surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionData {
    pub surface: String,
    pub min: [f64; 2],
    pub max: [f64; 2],
}

/// The floor: one surface everywhere, except in its regions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloorData {
    pub surface: String,
    #[serde(default)]
    pub region: Vec<RegionData>,
}

/// What a floor surface does to the wheels and to a downward IR sensor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceData {
    /// Coulomb friction coefficient of a wheel on it (traction).
    pub friction: f64,
    /// Rolling resistance along the rim, N per N of wheel load.
    pub rolling_resistance: f64,
    /// Resistance of the rollers across the rim, N per N of wheel load.
    pub lateral_resistance: f64,
    /// 0 black … 1 white.
    pub reflectance: f64,
    /// The wheels are off the ground (the robot is held up): no traction, and the body stays put.
    #[serde(default)]
    pub lifted: bool,
}

/// A fixed box in the pen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleData {
    /// The centre of its footprint, m.
    pub center: [f64; 2],
    /// Length, width and height, m.
    pub size: [f64; 3],
    /// Degrees.
    #[serde(default)]
    pub yaw: f64,
}

fn default_name() -> String {
    "pen".to_owned()
}

/// The pen as written in its TOML file. Validate with [`check`](Self::check).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PenData {
    #[serde(default = "default_name")]
    pub name: String,
    /// The inner floor, m: x then y.
    pub size: [f64; 2],
    pub wall: WallData,
    pub room: RoomData,
    #[serde(default)]
    pub lamp: Vec<LampData>,
    #[serde(default)]
    pub dock: Option<DockData>,
    pub earth_field: EarthFieldData,
    #[serde(default)]
    pub magnet: Vec<MagnetData>,
    #[serde(default)]
    pub tape: Vec<TapeData>,
    pub floor: FloorData,
    pub surface: BTreeMap<String, SurfaceData>,
    #[serde(default)]
    pub obstacle: Vec<ObstacleData>,
}

/// A floor region with its surface resolved.
#[derive(Clone, Debug, PartialEq)]
struct Region {
    surface: usize,
    min: [f64; 2],
    max: [f64; 2],
}

/// A validated pen: every number finite and in range, every surface name defined, lamps and the
/// dock inside the walls.
#[derive(Clone, Debug, PartialEq)]
pub struct Pen {
    data: PenData,
    surface_names: Vec<String>,
    surfaces: Vec<SurfaceData>,
    floor: usize,
    regions: Vec<Region>,
}

/// Field checks that name the field.
fn finite(field: &str, v: f64) -> Result<f64, SimError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(SimError::pen(field, v, "it must be a finite number"))
    }
}

fn positive(field: &str, v: f64) -> Result<f64, SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(SimError::pen(field, v, "it must be a finite number > 0"))
    }
}

fn non_negative(field: &str, v: f64) -> Result<f64, SimError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(SimError::pen(field, v, "it must be a finite number ≥ 0"))
    }
}

fn unit(field: &str, v: f64) -> Result<f64, SimError> {
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(SimError::pen(field, v, "it must lie in [0, 1]"))
    }
}

fn times_in_order<'a>(field: &str, times: impl Iterator<Item = &'a f64>) -> Result<(), SimError> {
    let mut last = 0.0;
    for (i, &t) in times.enumerate() {
        let name = format!("{field}[{i}].at");
        non_negative(&name, t)?;
        if t < last {
            return Err(SimError::pen(
                name,
                t,
                "switches must be listed in time order",
            ));
        }
        last = t;
    }
    Ok(())
}

impl PenData {
    /// Parses TOML; `source_name` (a path, or "pen") starts every error message.
    pub fn parse(text: &str, source_name: &str) -> Result<Self, SimError> {
        toml::from_str(text).map_err(|e| SimError::PenSyntax {
            source_name: source_name.to_owned(),
            message: e.to_string().trim_end().to_owned(),
        })
    }

    /// Validates the data into a [`Pen`]. The error names the first bad field.
    pub fn check(self) -> Result<Pen, SimError> {
        let [sx, sy] = self.size;
        positive("size[0]", sx)?;
        positive("size[1]", sy)?;
        let inside_floor = |field: &str, p: [f64; 2]| -> Result<(), SimError> {
            for (k, (&v, &s)) in p.iter().zip(&self.size).enumerate() {
                if !(v.is_finite() && (0.0..=s).contains(&v)) {
                    return Err(SimError::pen(
                        format!("{field}[{k}]"),
                        v,
                        &format!("it must lie on the floor, in [0, {s}]"),
                    ));
                }
            }
            Ok(())
        };
        positive("wall.height", self.wall.height)?;
        positive("wall.thickness", self.wall.thickness)?;
        non_negative("wall.friction", self.wall.friction)?;

        let t = finite("room.temperature", self.room.temperature)?;
        if !(-40.0..=60.0).contains(&t) {
            return Err(SimError::pen(
                "room.temperature",
                t,
                "a room is between -40 and 60 °C",
            ));
        }
        non_negative("room.light", self.room.light)?;
        non_negative("room.infrared", self.room.infrared)?;
        times_in_order("room.switch", self.room.switch.iter().map(|s| &s.at))?;
        for (i, s) in self.room.switch.iter().enumerate() {
            non_negative(&format!("room.switch[{i}].light"), s.light)?;
        }

        let mut names = Vec::new();
        for (i, lamp) in self.lamp.iter().enumerate() {
            let f = |name: &str| format!("lamp[{i}].{name}");
            if lamp.name.trim().is_empty() || names.contains(&lamp.name) {
                return Err(SimError::pen(
                    f("name"),
                    format!("`{}`", lamp.name),
                    "each lamp needs a unique, non-empty name",
                ));
            }
            names.push(lamp.name.clone());
            inside_floor(&f("position"), [lamp.position[0], lamp.position[1]])?;
            let z = lamp.position[2];
            if !(z.is_finite() && z > 0.0) {
                return Err(SimError::pen(
                    f("position[2]"),
                    z,
                    "a lamp must be above the floor",
                ));
            }
            non_negative(&f("intensity"), lamp.intensity)?;
            non_negative(&f("infrared"), lamp.infrared)?;
            finite(&f("temperature"), lamp.temperature)?;
            positive(&f("radiating_area"), lamp.radiating_area)?;
            times_in_order(&f("switch"), lamp.switch.iter().map(|s| &s.at))?;
        }

        if let Some(dock) = &self.dock {
            inside_floor("dock.position", dock.position)?;
            finite("dock.facing", dock.facing)?;
            positive("dock.width", dock.width)?;
            positive("dock.depth", dock.depth)?;
            positive("dock.height", dock.height)?;
            let h = positive("dock.emitter_height", dock.emitter_height)?;
            if h > dock.height {
                return Err(SimError::pen(
                    "dock.emitter_height",
                    h,
                    &format!(
                        "the emitter sits on the dock's face, at most dock.height = {}",
                        dock.height
                    ),
                ));
            }
            positive("dock.pulse_hz", dock.pulse_hz)?;
            non_negative("dock.intensity", dock.intensity)?;
            let a = positive("dock.beam_half_angle", dock.beam_half_angle)?;
            if a > 180.0 {
                return Err(SimError::pen(
                    "dock.beam_half_angle",
                    a,
                    "it must lie in (0, 180] degrees",
                ));
            }
        }

        non_negative("earth_field.horizontal", self.earth_field.horizontal)?;
        finite("earth_field.down", self.earth_field.down)?;
        finite("earth_field.north", self.earth_field.north)?;
        for (i, m) in self.magnet.iter().enumerate() {
            for k in 0..3 {
                finite(&format!("magnet[{i}].position[{k}]"), m.position[k])?;
                finite(&format!("magnet[{i}].moment[{k}]"), m.moment[k])?;
            }
        }
        for (i, tape) in self.tape.iter().enumerate() {
            inside_floor(&format!("tape[{i}].from"), tape.from)?;
            inside_floor(&format!("tape[{i}].to"), tape.to)?;
            positive(&format!("tape[{i}].width"), tape.width)?;
            unit(&format!("tape[{i}].reflectance"), tape.reflectance)?;
        }

        let surface_names: Vec<String> = self.surface.keys().cloned().collect();
        let mut surfaces = Vec::with_capacity(surface_names.len());
        for (name, s) in &self.surface {
            let f = |field: &str| format!("surface.{name}.{field}");
            non_negative(&f("friction"), s.friction)?;
            non_negative(&f("rolling_resistance"), s.rolling_resistance)?;
            non_negative(&f("lateral_resistance"), s.lateral_resistance)?;
            unit(&f("reflectance"), s.reflectance)?;
            surfaces.push(s.clone());
        }
        let known = surface_names.join(", ");
        let resolve = |field: &str, name: &str| -> Result<usize, SimError> {
            surface_names.iter().position(|n| n == name).ok_or_else(|| {
                SimError::pen(
                    field,
                    format!("`{name}`"),
                    &format!("it must name a [surface.NAME] table (defined: {known})"),
                )
            })
        };
        let floor = resolve("floor.surface", &self.floor.surface)?;
        let mut regions = Vec::with_capacity(self.floor.region.len());
        for (i, r) in self.floor.region.iter().enumerate() {
            let f = |field: &str| format!("floor.region[{i}].{field}");
            let surface = resolve(&f("surface"), &r.surface)?;
            for k in 0..2 {
                finite(&format!("{}[{k}]", f("min")), r.min[k])?;
                finite(&format!("{}[{k}]", f("max")), r.max[k])?;
                if r.min[k] >= r.max[k] {
                    return Err(SimError::pen(
                        format!("{}[{k}]", f("max")),
                        r.max[k],
                        &format!("it must exceed min[{k}] = {}", r.min[k]),
                    ));
                }
            }
            regions.push(Region {
                surface,
                min: r.min,
                max: r.max,
            });
        }
        for (i, o) in self.obstacle.iter().enumerate() {
            inside_floor(&format!("obstacle[{i}].center"), o.center)?;
            for k in 0..3 {
                positive(&format!("obstacle[{i}].size[{k}]"), o.size[k])?;
            }
            finite(&format!("obstacle[{i}].yaw"), o.yaw)?;
        }
        Ok(Pen {
            data: self,
            surface_names,
            surfaces,
            floor,
            regions,
        })
    }
}

impl Pen {
    /// Parses and validates TOML; `source_name` starts every error message.
    pub fn parse(text: &str, source_name: &str) -> Result<Self, SimError> {
        PenData::parse(text, source_name)?.check()
    }

    /// Reads, parses and validates a pen file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, SimError> {
        let (text, name) = read_text(path.as_ref())?;
        Self::parse(&text, &name)
    }

    /// The bundled pen of the thesis, `assets/pen.toml`.
    pub fn rlai() -> Self {
        Self::parse(RLAI_PEN_TOML, "assets/pen.toml")
            .expect("the bundled pen is valid (checked by its tests)")
    }

    /// The data it was built from.
    pub fn data(&self) -> &PenData {
        &self.data
    }

    /// The inner floor, m.
    pub fn size(&self) -> [f64; 2] {
        self.data.size
    }

    /// The surfaces' names, in the order of [`surface`](Self::surface)'s indices.
    pub fn surface_names(&self) -> &[String] {
        &self.surface_names
    }

    /// The index of the surface called `name`.
    pub fn surface_index(&self, name: &str) -> Option<usize> {
        self.surface_names.iter().position(|n| n == name)
    }

    /// Surface `index`. Panics when out of range (indices come from this pen).
    pub fn surface(&self, index: usize) -> &SurfaceData {
        &self.surfaces[index]
    }

    /// The index of the surface at floor point `(x, y)`: the last region that holds it, else
    /// the floor's.
    pub fn surface_index_at(&self, x: f64, y: f64) -> usize {
        self.regions
            .iter()
            .rev()
            .find(|r| r.min[0] <= x && x <= r.max[0] && r.min[1] <= y && y <= r.max[1])
            .map_or(self.floor, |r| r.surface)
    }

    /// The reflectance of the floor at `(x, y)`: a tape's where one covers it, else the surface's.
    pub fn floor_reflectance(&self, x: f64, y: f64) -> f64 {
        for tape in self.data.tape.iter().rev() {
            let (a, b) = (tape.from, tape.to);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            let s = if len2 > 0.0 {
                (((x - a[0]) * dx + (y - a[1]) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (px, py) = (a[0] + s * dx - x, a[1] + s * dy - y);
            if px * px + py * py <= 0.25 * tape.width * tape.width {
                return tape.reflectance;
            }
        }
        self.surfaces[self.surface_index_at(x, y)].reflectance
    }

    /// The magnetic field at `p` (pen frame, m), µT: the Earth's plus every dipole's,
    /// `B = μ₀/4π · (3(m·r̂)r̂ − m)/r³`.
    pub fn magnetic_field(&self, p: [f64; 3]) -> [f64; 3] {
        let e = &self.data.earth_field;
        let north = e.north.to_radians();
        let mut b = [
            e.horizontal * north.cos(),
            e.horizontal * north.sin(),
            -e.down,
        ];
        for m in &self.data.magnet {
            let r = [
                p[0] - m.position[0],
                p[1] - m.position[1],
                p[2] - m.position[2],
            ];
            let r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
            // Inside a centimetre the point-dipole model means nothing; hold the field there.
            let r2 = r2.max(1e-4);
            let rn = r2.sqrt();
            let m_dot_r = (m.moment[0] * r[0] + m.moment[1] * r[1] + m.moment[2] * r[2]) / rn;
            // μ₀/4π = 1e-7 T·m/A; ×1e6 for µT.
            let k = 1e-7 * 1e6 / (r2 * rn);
            for j in 0..3 {
                b[j] += k * (3.0 * m_dot_r * r[j] / rn - m.moment[j]);
            }
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundled_pen_is_valid() {
        let pen = Pen::rlai();
        assert_eq!(pen.size(), [2.0, 2.0]);
        assert_eq!(pen.data().lamp.len(), 1);
        assert!(pen.data().dock.is_some());
        let wood = pen.surface_index("wood").unwrap();
        assert_eq!(pen.surface_index_at(1.0, 1.0), wood);
        assert!(pen.floor_reflectance(1.0, 1.9) < 0.1, "the tape");
        assert!(pen.floor_reflectance(1.0, 1.0) > 0.4);
    }

    #[test]
    fn the_dipole_dominates_near_its_corner() {
        let pen = Pen::rlai();
        let far = pen.magnetic_field([0.3, 1.7, 0.3]);
        let near = pen.magnetic_field([1.85, 0.15, 0.3]);
        // Far away: close to the Earth's field.
        assert!(
            (far[1] - 13.0).abs() < 1.0 && (far[2] + 56.0).abs() < 1.0,
            "{far:?}"
        );
        // Above the dipole: its field (up, m along +z) cancels part of the Earth's downward one.
        assert!(near[2] - far[2] > 20.0, "{near:?} vs {far:?}");
    }
}

//! `[world]`: the pen a simulated robot runs in, and this scenario's changes to it (its floor,
//! its room light, its lamps).

use std::sync::Arc;

use serde::Deserialize;
use toml::Spanned;

use super::super::error::Problem;
use super::super::robots::RobotSpec;
use super::{Result2, Validator};

impl Validator<'_> {
    /// `[world]`: the pen a simulated robot runs in, and this scenario's changes to it.
    pub(super) fn world(&self, raw: &Spanned<RawWorld>, robot: &mut RobotSpec) -> Result2<()> {
        let w = raw.get_ref();
        let RobotSpec::Simulated { pen, .. } = robot else {
            return Err(self.err(
                raw.span(),
                "`[world]` applies only to a simulated robot (`kind = \"critterbot\"` or \
                 `\"create\"`): a log or a real robot brings its own world",
            ));
        };
        let mut data = match &w.pen {
            None => horde_sim::Pen::rlai().data().clone(),
            Some(file) => {
                let path = self.base_dir.join(file.get_ref());
                let text = std::fs::read_to_string(&path).map_err(|e| {
                    self.err(
                        file.span(),
                        format!("cannot read the pen file `{}`: {e}", path.display()),
                    )
                })?;
                horde_sim::PenData::parse(&text, &path.display().to_string())
                    .map_err(|e| self.err(file.span(), format!("a bad pen file: {e}")))?
            }
        };
        if let Some(floor) = &w.floor {
            if !data.surface.contains_key(floor.get_ref()) {
                let known: Vec<&str> = data.surface.keys().map(String::as_str).collect();
                return Err(self.err(
                    floor.span(),
                    format!(
                        "`floor` = \"{}\" is not a surface of the pen: allowed: {}",
                        floor.get_ref(),
                        known.join(", ")
                    ),
                ));
            }
            data.floor.surface = floor.get_ref().clone();
            data.floor.region.clear();
        }
        if let Some(light) = &w.room_light {
            let v = *light.get_ref();
            if !(v.is_finite() && v >= 0.0) {
                return Err(self.err(
                    light.span(),
                    Problem::not_allowed("room_light", v, "Light counts, ≥ 0"),
                ));
            }
            data.room.light = v;
        }
        for raw_lamp in &w.lamp {
            let l = raw_lamp.get_ref();
            let names: Vec<String> = data.lamp.iter().map(|d| d.name.clone()).collect();
            let Some(lamp) = data.lamp.iter_mut().find(|d| &d.name == l.name.get_ref()) else {
                return Err(self.err(
                    l.name.span(),
                    format!(
                        "`name` = \"{}\" names no lamp of the pen: its lamps are {}",
                        l.name.get_ref(),
                        if names.is_empty() {
                            "none".to_owned()
                        } else {
                            names.join(", ")
                        }
                    ),
                ));
            };
            if let Some(i) = &l.intensity {
                let v = *i.get_ref();
                if !(v.is_finite() && v >= 0.0) {
                    return Err(self.err(
                        i.span(),
                        Problem::not_allowed("intensity", v, "Light counts head-on at 1 m, ≥ 0"),
                    ));
                }
                lamp.intensity = v;
            }
            if let Some(p) = &l.position {
                let [x, y] = *p.get_ref();
                let size = data.size;
                if !(x > 0.0 && x < size[0] && y > 0.0 && y < size[1]) {
                    return Err(self.err(
                        p.span(),
                        format!(
                            "`position` = [{x}, {y}] is outside the pen: allowed 0 < x < {}, \
                             0 < y < {} (m)",
                            size[0], size[1]
                        ),
                    ));
                }
                lamp.position[0] = x;
                lamp.position[1] = y;
            }
            if let Some(on) = l.on {
                lamp.on = on;
            }
        }
        let checked = data
            .check()
            .map_err(|e| self.err(raw.span(), format!("the pen this `[world]` makes: {e}")))?;
        *pen = Some(Arc::new(checked));
        Ok(())
    }
}

/// `[world]`: the simulated pen, and changes to it for this scenario.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWorld {
    /// A pen file (the format of the bundled `assets/pen.toml`), relative to the scenario.
    pub pen: Option<Spanned<String>>,
    /// The surface of the whole floor at the start (a surface the pen defines).
    pub floor: Option<Spanned<String>>,
    /// The ambient light every light sensor adds, Light counts.
    pub room_light: Option<Spanned<f64>>,
    /// Changes to the pen's lamps, by name.
    #[serde(default)]
    pub lamp: Vec<Spanned<RawLamp>>,
}

/// One `[[world.lamp]]` entry: the named lamp with these values replaced.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLamp {
    /// The lamp's name in the pen (the bundled pen has one, `lamp`).
    pub name: Spanned<String>,
    /// Light counts a sensor facing it head-on reads at 1 m.
    pub intensity: Option<Spanned<f64>>,
    /// Where it stands, m: x, y (the height is kept).
    pub position: Option<Spanned<[f64; 2]>>,
    /// Whether it is lit at the start.
    pub on: Option<bool>,
}

//! `[render]`: pictures of a simulated run (snapshots, a video, camera frames).

use serde::Deserialize;
use toml::Spanned;

use super::super::error::Problem;
use super::super::robots::RobotSpec;
use super::DemonSpec;
use super::{Result2, Validator};

impl Validator<'_> {
    pub(super) fn render(
        &self,
        raw: &Spanned<RawRender>,
        robot: &RobotSpec,
        ticks: u64,
        demons: &[DemonSpec],
    ) -> Result2<super::pictures::RenderSpec> {
        use super::pictures::{RenderSpec, ViewKind};
        if !matches!(robot, RobotSpec::Simulated { .. }) {
            return Err(self.err(
                raw.span(),
                "`[render]` draws a simulated robot's world, and a replayed log has none: \
                 render the run that recorded it (`horde render RUN_DIR`)",
            ));
        }
        let r = raw.get_ref();
        let count = |key: &str, v: &Option<Spanned<i64>>, min: i64, max: i64| -> Result2<u64> {
            match v {
                None => Ok(0),
                Some(v) => {
                    let n = *v.get_ref();
                    if (min..=max).contains(&n) {
                        Ok(n as u64)
                    } else {
                        Err(self.err(
                            v.span(),
                            Problem::not_allowed(key, n, format!("it must lie in {min}..={max}")),
                        ))
                    }
                }
            }
        };
        let view = match &r.view {
            None => ViewKind::Top,
            Some(v) => ViewKind::parse(v.get_ref()).ok_or_else(|| {
                self.err(
                    v.span(),
                    format!(
                        "unknown view `{}`: allowed: {}",
                        v.get_ref(),
                        horde_render::VIEW_NAMES.join(", ")
                    ),
                )
            })?,
        };
        let (width, height) = self.image_size(r.size.as_ref())?;
        let every = count("every", &r.every, 1, i64::MAX)?;
        let camera_every = count("camera_every", &r.camera_every, 1, i64::MAX)?;
        let delay_ms = match &r.delay_ms {
            None => 100,
            d => count("delay_ms", d, 10, 60_000)? as u32,
        };
        let mut at = Vec::new();
        for t in r.at.iter().flatten() {
            let n = *t.get_ref();
            if !(0..=ticks as i64).contains(&n) {
                return Err(self.err(
                    t.span(),
                    format!("tick {n} is not allowed: the run has ticks 0..={ticks}"),
                ));
            }
            at.push(n as u64);
        }
        let demon = |name: &Spanned<String>| self.demon_named(name, demons);
        let trail_demon = r.trail_demon.as_ref().map(demon).transpose()?;
        let bars = r
            .bars
            .iter()
            .flatten()
            .map(demon)
            .collect::<Result2<Vec<_>>>()?;
        if every == 0 && at.is_empty() && camera_every == 0 {
            return Err(self.err(
                raw.span(),
                "`[render]` draws nothing: give `every = N` (a video frame every N ticks), \
                 `at = [ticks]` (pictures) or `camera_every = N` (camera frames)",
            ));
        }
        Ok(RenderSpec {
            view,
            width,
            height,
            every,
            gif: r.gif.unwrap_or(true),
            frames: r.frames.unwrap_or(false),
            delay_ms,
            at,
            camera_every,
            trail: r.trail.unwrap_or(true),
            trail_demon,
            bars,
        })
    }

    /// `size = [width, height]`, each side in 16..=MAX_SIDE pixels (default 480 × 480).
    fn image_size(&self, size: Option<&Spanned<Vec<Spanned<i64>>>>) -> Result2<(u32, u32)> {
        let max_side = i64::from(horde_render::MAX_SIDE);
        Ok(match size {
            None => (480, 480),
            Some(size) => match size.get_ref().as_slice() {
                [w, h] => {
                    let side = |v: &Spanned<i64>| -> Result2<u32> {
                        let n = *v.get_ref();
                        if (16..=max_side).contains(&n) {
                            Ok(n as u32)
                        } else {
                            Err(self.err(
                                v.span(),
                                format!(
                                    "an image side of {n} pixels is not allowed: it must lie in \
                                     16..={max_side}"
                                ),
                            ))
                        }
                    };
                    (side(w)?, side(h)?)
                }
                _ => {
                    return Err(self.err(
                        size.span(),
                        "`size` is `[width, height]` in pixels, e.g. `[640, 480]`",
                    ));
                }
            },
        })
    }
}

/// `[render]`: pictures of a simulated run (snapshots, a video, camera frames).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRender {
    /// `top` (default), `chase` or `camera`.
    pub view: Option<Spanned<String>>,
    /// `[width, height]` in pixels (default `[480, 480]`).
    pub size: Option<Spanned<Vec<Spanned<i64>>>>,
    /// A video frame every this many ticks (default: none).
    pub every: Option<Spanned<i64>>,
    /// Write the video as `run.gif` (default true when `every` is given).
    pub gif: Option<bool>,
    /// Write each video frame as `frames/frame-TICK.png` (default false).
    pub frames: Option<bool>,
    /// How long each GIF frame shows, ms (default 100).
    pub delay_ms: Option<Spanned<i64>>,
    /// Single pictures at these ticks, `snapshot-VIEW-TICK.png`.
    pub at: Option<Vec<Spanned<i64>>>,
    /// Write the robot's camera frame every this many ticks, `camera/camera-TICK.png`.
    pub camera_every: Option<Spanned<i64>>,
    /// Draw the robot's path (default true).
    pub trail: Option<bool>,
    /// Colour the trail by this demon's prediction.
    pub trail_demon: Option<Spanned<String>>,
    /// Draw these demons' predictions as bars.
    pub bars: Option<Vec<Spanned<String>>>,
}

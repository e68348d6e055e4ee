//! `[robot]`: which robot runs (a simulated Critterbot or Create, the Create's serial driver, or
//! a replayed log), its action set, its camera and its control period.

use serde::Deserialize;
use toml::Spanned;

use super::super::error::Problem;
use super::super::robots::{CameraSpec, RobotSpec, SerialSpec, SerialTarget, SimulatedKind};
use super::kinds::{Kind, Kinds};
use super::replay::RawChannel;
use super::{Result2, Validator};
use horde_render::PixelSampler;
use horde_robot::{
    ActionSet, Legend, create_actions, create_legend, critterbot_actions, critterbot_legend,
};

/// The kinds of `[robot]` and the keys each takes.
pub(super) const ROBOT_KINDS: Kinds = Kinds {
    table: "robot",
    what: "robot kind",
    tag: "kind",
    kinds: &[
        Kind {
            name: "critterbot",
            about: "",
            keys: &["action_set", "camera"],
        },
        Kind {
            name: "create",
            about: "simulated",
            keys: &["camera"],
        },
        Kind {
            name: "create-serial",
            about: "the Create's serial driver",
            keys: &["port", "baud", "tcp", "mode"],
        },
        Kind {
            name: "replay",
            about: "a recorded log",
            keys: &[
                "log",
                "time_column",
                "action_column",
                "mu_column",
                "legend",
                "channels",
                "actions",
            ],
        },
    ],
};

/// A resolved `[robot]`: its spec, its legend, its actions and its control period, s.
pub(super) type ResolvedRobot = (RobotSpec, Legend, ActionSet, f64);

impl Validator<'_> {
    /// `[robot]`, or the replay of the log given on the command line in its place.
    pub(super) fn robot(
        &self,
        raw: &Spanned<RawRobot>,
        control_period: Option<&Spanned<f64>>,
        seed: u64,
    ) -> Result2<ResolvedRobot> {
        let r = raw.get_ref();
        let kind = ROBOT_KINDS
            .get(r.kind.get_ref())
            .map_err(|p| self.err(r.kind.span(), p))?;
        let simulated = match kind.name {
            "critterbot" => Some(SimulatedKind::Critterbot),
            "create" | "create-serial" => Some(SimulatedKind::Create),
            _ => None,
        };
        if let Some(log) = &self.overrides.replay_log {
            return self.replay(raw, log.clone(), None, control_period, simulated);
        }
        self.check_kind_keys(&ROBOT_KINDS, kind, ("robot", None))?;
        if let Some(sim) = simulated {
            return self.simulated(raw, sim, control_period, seed);
        }
        let Some(log) = &r.log else {
            return Err(self.err(
                raw.span(),
                "a replay robot needs `log = \"PATH\"`, a CSV relative to the scenario's folder",
            ));
        };
        let path = self.base_dir.join(log.get_ref());
        self.replay(raw, path, Some(log.span()), control_period, None)
    }

    /// A simulated robot (or the Create's serial driver, which shares its legend and actions).
    fn simulated(
        &self,
        raw: &Spanned<RawRobot>,
        sim: SimulatedKind,
        control_period: Option<&Spanned<f64>>,
        seed: u64,
    ) -> Result2<ResolvedRobot> {
        let r = raw.get_ref();
        let serial = r.kind.get_ref() == "create-serial";
        let (legend, actions, default_period) = match sim {
            SimulatedKind::Critterbot => (critterbot_legend(), critterbot_actions(), 0.1),
            SimulatedKind::Create => (create_legend(), create_actions(), 0.03),
        };
        // Only the Critterbot takes `action_set` (`ROBOT_KINDS`).
        let actions = match &r.action_set {
            None => actions,
            Some(set) => match set.get_ref().as_str() {
                "nexting" => critterbot_actions(),
                "light-seeking" => horde_robot::critterbot_light_seeking_actions(),
                "xytheta" => horde_robot::critterbot_xytheta_actions(),
                other => {
                    return Err(self.err(
                        set.span(),
                        Problem::UnknownName {
                            what: "`action_set`",
                            name: other.to_owned(),
                            allowed: "the Critterbot's are `nexting` (7 voltage actions, the \
                                      default), `light-seeking` (27 wheel-velocity actions) and \
                                      `xytheta`"
                                .to_owned(),
                        },
                    ));
                }
            },
        };
        let period = match control_period {
            // A real robot's learning step: 30 ms by default, as in thesis §9.
            None if serial => 0.03,
            Some(p) => self.simulated_period(p, sim, &legend)?,
            None => default_period,
        };
        if serial {
            let spec = self.serial(raw, period)?;
            return Ok((RobotSpec::Serial(spec), legend, actions, period));
        }
        let camera = match &r.camera {
            None => None,
            Some(c) => Some(self.camera(c.get_ref(), seed)?),
        };
        let legend = match &camera {
            None => legend,
            Some(c) => super::camera::with_camera_channels(&legend, &c.sampler),
        };
        let robot = RobotSpec::Simulated {
            kind: sim,
            control_period: period,
            actions: actions.clone(),
            camera,
            pen: None,
        };
        Ok((robot, legend, actions, period))
    }

    /// `control_period` of a simulated robot: whole sensor cycles.
    fn simulated_period(
        &self,
        p: &Spanned<f64>,
        sim: SimulatedKind,
        legend: &Legend,
    ) -> Result2<f64> {
        let v = *p.get_ref();
        let cycle = legend.cycle_seconds();
        let not_allowed = |allowed: String| {
            self.err(
                p.span(),
                Problem::NotAllowed {
                    key: "control_period".to_owned(),
                    value: format!("{v} s"),
                    allowed,
                },
            )
        };
        if !(v.is_finite() && v >= cycle) {
            return Err(not_allowed(format!(
                "it must be at least the robot's sensor cycle, {cycle} s"
            )));
        }
        // The simulator steps whole sensor cycles.
        let cycles = v / cycle;
        if (cycles - cycles.round()).abs() > 1e-6 {
            return Err(not_allowed(format!(
                "the simulated {} steps whole sensor cycles of {cycle} s, so it must be a \
                 multiple of that",
                sim.name()
            )));
        }
        Ok(v)
    }

    /// `[robot.camera]`: `pixels` random pixels of the front camera.
    fn camera(&self, c: &RawCamera, seed: u64) -> Result2<CameraSpec> {
        let n = *c.pixels.get_ref();
        let seed = c.seed.map_or(seed, |s| s as u64);
        let sampler = usize::try_from(n)
            .ok()
            .and_then(|n| PixelSampler::new(n, 160, 120, seed).ok())
            .ok_or_else(|| {
                self.err(
                    c.pixels.span(),
                    Problem::NotAllowed {
                        key: "pixels".to_owned(),
                        value: n.to_string(),
                        allowed: "the camera has 160 × 120 pixels, so pick 1..=19200".to_owned(),
                    },
                )
            })?;
        Ok(CameraSpec { sampler })
    }

    /// `kind = "create-serial"`: `port` (with `baud`) or `tcp`, and `mode`.
    pub(super) fn serial(
        &self,
        raw: &Spanned<RawRobot>,
        control_period: f64,
    ) -> Result2<SerialSpec> {
        let r = raw.get_ref();
        let target = match (&r.port, &r.tcp) {
            (Some(port), None) => {
                let baud = match &r.baud {
                    None => 57_600,
                    Some(b) => {
                        let v = *b.get_ref();
                        let allowed = horde_drivers::oi::BaudRate::ALL.map(|b| b.bits_per_second());
                        match u32::try_from(v) {
                            Ok(v) if allowed.contains(&v) => v,
                            _ => {
                                return Err(self.err(
                                    b.span(),
                                    format!(
                                        "`baud` = {v} is not a rate of the Open Interface: \
                                         allowed {}",
                                        allowed.map(|a| a.to_string()).join(", ")
                                    ),
                                ));
                            }
                        }
                    }
                };
                if port.get_ref().trim().is_empty() {
                    return Err(self.err(port.span(), "`port` is empty: name a serial port"));
                }
                SerialTarget::Port {
                    path: port.get_ref().clone(),
                    baud,
                }
            }
            (None, Some(tcp)) => {
                if let Some(b) = &r.baud {
                    return Err(self.err(
                        b.span(),
                        "`baud` applies to a serial `port`, not to a `tcp` address",
                    ));
                }
                let addr = tcp.get_ref();
                let valid = addr
                    .rsplit_once(':')
                    .is_some_and(|(host, port)| !host.is_empty() && port.parse::<u16>().is_ok());
                if !valid {
                    return Err(self.err(
                        tcp.span(),
                        format!("`tcp` = \"{addr}\" is not an address: write HOST:PORT, e.g. \"127.0.0.1:5000\""),
                    ));
                }
                SerialTarget::Tcp(addr.clone())
            }
            (Some(_), Some(tcp)) => {
                return Err(self.err(
                    tcp.span(),
                    "`port` and `tcp` both given: a `create-serial` robot is on one of them",
                ));
            }
            (None, None) => {
                return Err(self.err(
                    raw.span(),
                    "a `create-serial` robot needs `port = \"/dev/ttyUSB0\"` (and optionally \
                     `baud`) or `tcp = \"HOST:PORT\"`",
                ));
            }
        };
        let mode = match r.mode.as_ref().map(|m| (m, m.get_ref().as_str())) {
            None | Some((_, "safe")) => horde_drivers::DriveMode::Safe,
            Some((_, "full")) => horde_drivers::DriveMode::Full,
            Some((m, other)) => {
                return Err(self.err(
                    m.span(),
                    format!("unknown OI mode `{other}`: allowed `safe`, `full`"),
                ));
            }
        };
        Ok(SerialSpec {
            target,
            mode,
            control_period,
        })
    }
}

/// `[robot]`: `kind` picks the robot; the other keys belong to one kind or another.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRobot {
    pub kind: Spanned<String>,
    /// Replay: the CSV log, relative to the scenario file.
    pub log: Option<Spanned<String>>,
    /// Replay: the name of the time column (default `time`).
    pub time_column: Option<Spanned<String>>,
    /// Replay: the action column (default `action`, when the log has one).
    pub action_column: Option<Spanned<String>>,
    /// Replay: the behaviour-probability column (default `mu`, when the log has one).
    pub mu_column: Option<Spanned<String>>,
    /// Replay: a JSON legend (a `robot.json` written by `horde run`, or a bare legend).
    pub legend: Option<Spanned<String>>,
    /// Replay: the channels, inline (a legend given in the scenario).
    pub channels: Option<Vec<Spanned<RawChannel>>>,
    /// Replay: the names of the discrete actions, in index order.
    pub actions: Option<Vec<Spanned<String>>>,
    /// Simulated Critterbot: which built-in action set (`nexting`, `light-seeking`,
    /// `xytheta`; default `nexting`).
    pub action_set: Option<Spanned<String>>,
    /// `create-serial`: the serial port (`/dev/ttyUSB0`, or the twin's pseudo-terminal).
    pub port: Option<Spanned<String>>,
    /// `create-serial`: the port's baud rate (default 57600).
    pub baud: Option<Spanned<i64>>,
    /// `create-serial`: a TCP address instead of a port (`127.0.0.1:5000`).
    pub tcp: Option<Spanned<String>>,
    /// `create-serial`: the OI mode, `safe` (default) or `full`.
    pub mode: Option<Spanned<String>>,
    /// Simulated: the front camera's pixels as observation channels.
    pub camera: Option<Spanned<RawCamera>>,
}

/// `[robot.camera]`: `pixels` random pixels of the front camera (drawn with `seed`, default the
/// scenario's) join the observation as channels `Camera.rRRRcCCC.R`/`.G`/`.B`, 0–255.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCamera {
    pub pixels: Spanned<i64>,
    pub seed: Option<i64>,
}

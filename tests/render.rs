//! The renderer on whatever adapter the machine has (Mesa's llvmpipe through EGL/GL where there
//! is no GPU): a fixed scene matches its stored golden image, and stops matching when a robot
//! moves or a wall goes; the camera's frames change as the robot turns; a demon learns from
//! camera pixels.
//!
//! The golden images live in `tests/golden/`. Rasterisers differ in the last bit of a colour
//! and along triangle edges, so an image matches when at most [`MAX_DIFFERING`] of its pixels
//! differ by more than [`TOLERANCE`] in some channel. After an intended change of the picture,
//! rewrite them with `HORDE_BLESS=1 cargo test --test render` and look at the new files.

mod common;

use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard, OnceLock};

use image::RgbImage;

use horde_twin::horde::SparseVec;
use horde_twin::horde::features::{ChannelRange, FeatureSpec, TilingGroup};
use horde_twin::horde::learners::{Learner, LearnerParams, StepSize, Td, Transition};
use horde_twin::render::{CameraPose, Part, PixelSampler, Renderer, RobotVisual, Scene, View};
use horde_twin::robot::{Command, Robot};
use horde_twin::sim::{Pen, Pose2, SimConfig, SimCritterbot};

use common::{horde_in, pen_file_scenario, root, stderr};

/// A channel difference a pixel may have and still match, out of 255.
const TOLERANCE: u8 = 24;
/// The fraction of pixels that may differ by more than [`TOLERANCE`].
const MAX_DIFFERING: f64 = 0.005;

/// One renderer for the whole file: starting a driver is slow.
fn renderer() -> MutexGuard<'static, Renderer> {
    static RENDERER: OnceLock<Mutex<Renderer>> = OnceLock::new();
    RENDERER
        .get_or_init(|| {
            Mutex::new(Renderer::new().expect("a graphics adapter (Mesa's llvmpipe will do)"))
        })
        .lock()
        .unwrap_or_else(|e| e.into_inner())
}

/// The fraction of pixels whose channels differ by more than [`TOLERANCE`].
fn differing(a: &RgbImage, b: &RgbImage) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let bad = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0.iter().zip(q.0).any(|(&x, y)| x.abs_diff(y) > TOLERANCE))
        .count();
    bad as f64 / (a.width() * a.height()) as f64
}

fn golden(name: &str) -> PathBuf {
    root().join("tests/golden").join(name)
}

/// Writes `image` as the golden file `name` with `HORDE_BLESS=1`, then compares them.
fn matches_golden(image: &RgbImage, name: &str) -> f64 {
    if std::env::var_os("HORDE_BLESS").is_some() {
        let path = golden(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        image.save(&path).unwrap();
    }
    differs_from_golden(image, name)
}

/// The fraction of pixels of `image` that differ from the golden file `name`.
fn differs_from_golden(image: &RgbImage, name: &str) -> f64 {
    let path = golden(name);
    let reference = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (write it with HORDE_BLESS=1)", path.display()))
        .into_rgb8();
    differing(image, &reference)
}

const SIDE: u32 = 160;

fn top() -> View {
    View::TopDown {
        size: [2.0, 2.0],
        margin: 0.08,
    }
}

fn pen_with_robot(pose: Pose2, keep_wall: bool) -> Scene {
    let pen = Pen::rlai();
    let scene = Scene::pen_parts(&pen.scene_with_lamps(&[true]), |part| {
        keep_wall || part != Part::Wall(3)
    });
    scene.with_robot(&RobotVisual::critterbot(), pose)
}

#[test]
fn the_top_view_matches_its_golden_image_and_notices_a_moved_robot_or_a_missing_wall() {
    let mut r = renderer();
    let pose = Pose2::new(0.6, 0.8, 0.5);
    let image = r
        .render(&pen_with_robot(pose, true), &top(), SIDE, SIDE)
        .unwrap();
    // The same scene twice gives the same pixels.
    let again = r
        .render(&pen_with_robot(pose, true), &top(), SIDE, SIDE)
        .unwrap();
    assert_eq!(image, again, "rendering is repeatable");
    let off = matches_golden(&image, "top-critterbot.png");
    assert!(
        off <= MAX_DIFFERING,
        "{:.2} % of the pixels differ from tests/golden/top-critterbot.png (adapter {})",
        100.0 * off,
        r.adapter()
    );
    let moved = r
        .render(
            &pen_with_robot(Pose2::new(1.2, 0.8, 0.5), true),
            &top(),
            SIDE,
            SIDE,
        )
        .unwrap();
    let off = differs_from_golden(&moved, "top-critterbot.png");
    assert!(off > MAX_DIFFERING, "a moved robot must not match ({off})");
    let no_wall = r
        .render(&pen_with_robot(pose, false), &top(), SIDE, SIDE)
        .unwrap();
    let off = differs_from_golden(&no_wall, "top-critterbot.png");
    assert!(off > MAX_DIFFERING, "a missing wall must not match ({off})");
}

#[test]
fn the_chase_view_matches_its_golden_image() {
    let mut r = renderer();
    let pose = Pose2::new(1.0, 0.6, 2.0);
    let image = r
        .render(&pen_with_robot(pose, true), &View::Chase { pose }, 160, 120)
        .unwrap();
    let off = matches_golden(&image, "chase-critterbot.png");
    assert!(off <= MAX_DIFFERING, "{:.2} % differ", 100.0 * off);
}

/// The simulated Critterbot's camera image (the stand-in for the Create's front camera).
fn camera_frame(r: &mut Renderer, robot: &SimCritterbot, visual: &RobotVisual) -> RgbImage {
    let camera = CameraPose::critterbot_front(robot.pose());
    let scene = Scene::pen(&robot.world().scene()).with_robot(visual, robot.pose());
    r.render(&scene, &View::Camera(camera), camera.width, camera.height)
        .unwrap()
}

#[test]
fn camera_frames_change_as_the_robot_turns() {
    let mut r = renderer();
    let visual = RobotVisual::critterbot();
    let mut robot = SimCritterbot::in_rlai_pen(SimConfig::ideal(3)).unwrap();
    let turn = robot.actions().index_of("turn_left").unwrap();
    let first = camera_frame(&mut r, &robot, &visual);
    assert_eq!(first.dimensions(), (160, 120));
    let theta0 = robot.pose().theta;
    let mut last = first.clone();
    for _ in 0..4 {
        for _ in 0..3 {
            robot.step(&Command::Discrete(turn)).unwrap();
        }
        let frame = camera_frame(&mut r, &robot, &visual);
        let changed = differing(&frame, &last);
        assert!(
            changed > 0.05,
            "after turning to θ = {:.2} rad only {:.1} % of the pixels changed",
            robot.pose().theta,
            100.0 * changed
        );
        last = frame;
    }
    assert!(
        (robot.pose().theta - theta0).abs() > 0.3,
        "the robot turned"
    );
    // The same pose gives the same frame.
    assert_eq!(last, camera_frame(&mut r, &robot, &visual));
}

#[test]
fn a_demon_with_pixel_features_learns_from_the_camera() {
    let mut r = renderer();
    let visual = RobotVisual::critterbot();
    let mut robot = SimCritterbot::in_rlai_pen(SimConfig::ideal(5)).unwrap();
    let turn = robot.actions().index_of("turn_left").unwrap();
    // 100 random pixels × R, G, B, each binned into 16 one-hot tiles (thesis §9.2), plus bias.
    let sampler = PixelSampler::new(100, 160, 120, 11).unwrap();
    let names = sampler.channel_names();
    let spec = FeatureSpec {
        groups: names
            .iter()
            .map(|n| TilingGroup::new([n.clone()], 16, 1))
            .collect(),
        pass_through: Vec::new(),
        bias: true,
    };
    let ranges: Vec<ChannelRange> = names
        .iter()
        .map(|n| ChannelRange::new(n.clone(), 0.0, 255.0))
        .collect();
    let features = spec.build(&ranges, &[]).unwrap();
    assert_eq!(features.active_count(), Some(301));
    // The question: the forward light sensor's next reading (γ = 0), which the camera predicts
    // from what lies ahead (the lamp, or a wall) as the robot turns on the spot.
    let front = robot.legend().index_of("Light0").unwrap();
    let params = LearnerParams::new(StepSize::PerActiveFeature(0.3), 0.0)
        .check()
        .unwrap();
    let mut demon = Td::new(features.n(), &params);
    let encode = |image: &RgbImage, x: &mut SparseVec| {
        let mut values = Vec::new();
        sampler.read(image, &mut values).unwrap();
        features.encode(&values, &[], x).unwrap();
    };
    let mut x_t = SparseVec::zeros(features.n());
    let mut x_tp1 = SparseVec::zeros(features.n());
    encode(&camera_frame(&mut r, &robot, &visual), &mut x_t);
    let ticks = 400;
    let mut errors = Vec::with_capacity(ticks);
    for _ in 0..ticks {
        let obs = robot.step(&Command::Discrete(turn)).unwrap();
        encode(&camera_frame(&mut r, &robot, &visual), &mut x_tp1);
        let z_tp1 = obs.values[front];
        // The prediction made at t, against what came.
        errors.push((demon.predict(&x_t) - z_tp1).powi(2));
        demon.update(&Transition {
            x_t: &x_t,
            x_tp1: &x_tp1,
            rho_t: 1.0,
            z_tp1,
            gamma_t: 0.0,
            gamma_tp1: 0.0,
        });
        std::mem::swap(&mut x_t, &mut x_tp1);
    }
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    let early = mean(&errors[..50]);
    let late = mean(&errors[ticks - 100..]);
    assert!(
        late < 0.25 * early,
        "the squared error fell from {early:.1} (first 50 ticks) to only {late:.1} (last 100)"
    );
}

/// A short simulated scenario with the camera's pixels as channels, binned into 16 tiles, and
/// every kind of picture.
const CAMERA_SCENARIO: &str = r#"
name = "camera-demo"
seed = 4
length = { ticks = 30 }

[robot]
kind = "critterbot"
[robot.camera]
pixels = 20

[behaviour]
kind = "constant"
action = "turn_left"

[features]
groups = [{ inputs = ["Light0"], intervals = 4, tilings = 1 }]
camera_bins = 16

[[demons]]
name = "front"
cumulant = { channel = "IRDistance0" }
gamma = 0.5

[record]
plots = false

[render]
size = [64, 48]
every = 10
at = [5]
camera_every = 15
bars = ["front"]
trail_demon = "front"
"#;

#[test]
fn a_scenario_logs_camera_pixels_and_draws_its_video_snapshots_and_camera_frames() {
    let _guard = renderer(); // one driver at a time
    let dir = tempfile::tempdir().unwrap();
    let s = horde_twin::scenario::parse_str(
        CAMERA_SCENARIO,
        "camera.toml",
        dir.path(),
        &horde_twin::scenario::Overrides::default(),
    )
    .unwrap();
    // 20 pixels × R, G, B, each 16 one-hot tiles, beside Light0's tiling and the bias.
    let n_pixels = s
        .legend
        .names()
        .filter(|n| n.starts_with("Camera.r"))
        .count();
    assert_eq!(n_pixels, 60);
    assert_eq!(s.feature_function().active_count(), Some(60 + 1 + 1));
    let run = |name: &str| {
        let out = dir.path().join(name);
        let options = horde_twin::scenario::RunOptions {
            out: out.clone(),
            realtime: false,
        };
        horde_twin::scenario::run(&s, &options, &mut horde_twin::scenario::NoProgress).unwrap();
        out
    };
    let a = run("a");
    for file in [
        "run.gif",
        "snapshot-top-000005.png",
        "camera/camera-000000.png",
        "camera/camera-000015.png",
    ] {
        assert!(a.join(file).is_file(), "{file} was not written");
    }
    let gif = std::fs::read(a.join("run.gif")).unwrap();
    assert!(gif.starts_with(b"GIF89a"));
    let log = std::fs::read_to_string(a.join("log.csv")).unwrap();
    let header = log.lines().next().unwrap();
    assert_eq!(header.matches("Camera.r").count(), 60, "{header}");
    // The pixels change as the robot turns: some camera column takes several values.
    let first_camera = header
        .split(',')
        .position(|c| c.starts_with("Camera.r"))
        .unwrap();
    let differing_columns = (first_camera..first_camera + 60)
        .filter(|&c| {
            let v: std::collections::BTreeSet<&str> = log
                .lines()
                .skip(1)
                .filter_map(|l| l.split(',').nth(c))
                .collect();
            v.len() > 1
        })
        .count();
    assert!(
        differing_columns > 10,
        "only {differing_columns} pixel channels changed"
    );
    // Same seed, same log, byte for byte, camera channels included.
    let b = run("b");
    assert_eq!(log, std::fs::read_to_string(b.join("log.csv")).unwrap());
    assert_eq!(
        std::fs::read(a.join("snapshot-top-000005.png")).unwrap(),
        std::fs::read(b.join("snapshot-top-000005.png")).unwrap()
    );

    // `horde render` of the run directory re-simulates the logged actions; of the scenario
    // file, its behaviour: both draw the same picture as the run did.
    let options = |out: &std::path::Path| horde_twin::scenario::SnapshotOptions {
        at: vec![5],
        views: vec![horde_twin::scenario::ViewKind::Top],
        width: 64,
        height: 48,
        trail: true,
        demon: None,
        out: Some(out.to_owned()),
    };
    let from_run =
        horde_twin::scenario::snapshot(&a, &options(&dir.path().join("from-run.png"))).unwrap();
    let file = dir.path().join("camera.toml");
    std::fs::write(&file, CAMERA_SCENARIO).unwrap();
    let from_file =
        horde_twin::scenario::snapshot(&file, &options(&dir.path().join("from-file.png"))).unwrap();
    let picture = |p: &std::path::Path| image::open(p).unwrap().into_rgb8();
    let recorded = picture(&a.join("snapshot-top-000005.png"));
    // The run's snapshot has bars and a trail coloured by the prediction; compare the floor
    // away from the top-left panel.
    let (x, y) = (40, 30);
    assert_eq!(
        picture(&from_run[0]).get_pixel(x, y),
        recorded.get_pixel(x, y)
    );
    assert_eq!(picture(&from_run[0]), picture(&from_file[0]));
}

#[test]
fn render_options_are_validated_with_their_position() {
    let dir = tempfile::tempdir().unwrap();
    let bad = |from: &str, to: &str| {
        let text = CAMERA_SCENARIO.replace(from, to);
        horde_twin::scenario::parse_str(
            &text,
            "camera.toml",
            dir.path(),
            &horde_twin::scenario::Overrides::default(),
        )
        .unwrap_err()
        .to_string()
    };
    let e = bad("every = 10", "every = 10\nview = \"side\"");
    assert!(
        e.starts_with("camera.toml:30:8: unknown view `side`"),
        "{e}"
    );
    let e = bad("size = [64, 48]", "size = [64]");
    assert!(e.contains("`size` is `[width, height]`"), "{e}");
    let e = bad("at = [5]", "at = [31]");
    assert!(e.contains("tick 31 is not allowed"), "{e}");
    let e = bad("bars = [\"front\"]", "bars = [\"back\"]");
    assert!(e.contains("`back` names no demon"), "{e}");
    let e = bad("pixels = 20", "pixels = 0");
    assert!(e.contains("pick 1..=19200"), "{e}");
    let e = bad("[robot.camera]\npixels = 20\n", "");
    assert!(
        e.contains("`camera_bins`") && e.contains("[robot.camera]"),
        "{e}"
    );
    let e = bad("every = 10\n", "colour = 1\n");
    assert!(e.contains("unknown field `colour`"), "{e}");
}

#[test]
fn horde_render_prints_the_path_of_each_png_it_writes() {
    let _guard = renderer(); // one driver at a time
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("camera.toml");
    std::fs::write(&file, CAMERA_SCENARIO).unwrap();
    let horde = |args: &[&str]| {
        let mut all = vec!["render", file.to_str().unwrap()];
        all.extend_from_slice(args);
        common::horde(&all)
    };
    let out = dir.path().join("pictures");
    let done = horde(&[
        "--at",
        "0,12",
        "--view",
        "top,camera",
        "--width",
        "80",
        "--height",
        "60",
        "--trail",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(done.status.success(), "{}", stderr(&done));
    let stdout = String::from_utf8(done.stdout).unwrap();
    let paths: Vec<&str> = stdout.lines().collect();
    assert_eq!(paths.len(), 4, "{stdout}");
    assert!(
        paths[1].ends_with("camera-demo-camera-000000.png"),
        "{stdout}"
    );
    for (path, size) in paths
        .iter()
        .zip([(80, 60), (160, 120), (80, 60), (160, 120)])
    {
        assert_eq!(image::open(path).unwrap().into_rgb8().dimensions(), size);
    }
    let bad = horde(&["--at", "3", "--view", "side"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("unknown view `side`"));
    let late = horde(&["--at", "31"]);
    assert_eq!(late.status.code(), Some(2));
    assert!(stderr(&late).contains("past the end"));
}

#[test]
fn the_creates_camera_sees_the_pen_turn_past() {
    use horde_twin::sim::SimCreate;
    let mut r = renderer();
    let visual = RobotVisual::create();
    let mut robot = SimCreate::in_rlai_pen(SimConfig::create_ideal(2)).unwrap();
    let rotate = robot.actions().index_of("rotate_left").unwrap();
    let frame = |r: &mut Renderer, robot: &SimCreate| {
        let camera = robot.camera_pose();
        let scene = Scene::pen(&robot.world().scene()).with_robot(&visual, robot.pose());
        r.render(&scene, &View::Camera(camera), camera.width, camera.height)
            .unwrap()
    };
    let first = frame(&mut r, &robot);
    assert_eq!(
        first.dimensions(),
        (160, 120),
        "the Create's camera is 160 × 120"
    );
    // About a radian at the Create's 30 ms cycle.
    for _ in 0..100 {
        robot.step(&Command::Discrete(rotate)).unwrap();
    }
    assert!(robot.pose().theta > 0.7, "{:?}", robot.pose());
    let turned = frame(&mut r, &robot);
    let changed = differing(&first, &turned);
    assert!(changed > 0.05, "only {:.1} % changed", 100.0 * changed);
}

/// `horde render RUN_DIR` of a run whose scenario reads a pen file beside it: the run's
/// `scenario.toml` is a copy, and the pen is found from the scenario's own directory.
#[test]
fn a_run_directory_with_a_pen_file_renders() {
    let _guard = renderer(); // one driver at a time
    let dir = tempfile::tempdir().unwrap();
    let file = pen_file_scenario(dir.path(), 20, "", "");
    let run = dir.path().join("run");
    let done = horde_in(
        dir.path(),
        &[
            "run",
            file.to_str().unwrap(),
            "--out",
            run.to_str().unwrap(),
        ],
    );
    assert!(done.status.success(), "{}", stderr(&done));
    let out = dir.path().join("pictures");
    let done = horde_in(
        dir.path(),
        &[
            "render",
            run.to_str().unwrap(),
            "--at",
            "10",
            "--width",
            "40",
            "--height",
            "30",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(done.status.success(), "{}", stderr(&done));
    let stdout = String::from_utf8(done.stdout).unwrap();
    let path = stdout.lines().next().expect("a picture");
    assert_eq!(
        image::open(path).unwrap().into_rgb8().dimensions(),
        (40, 30)
    );
}

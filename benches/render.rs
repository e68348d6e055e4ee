//! Frames per second of the headless renderer on whatever adapter the machine has (Mesa's
//! llvmpipe through EGL/GL where there is no GPU): a 640 × 480 top-down snapshot of the pen
//! with the Critterbot, and the 160 × 120 front-camera frame, each including the scene's
//! triangles built on the CPU and the image read back.
//!
//! Run with `cargo bench --bench render`; criterion's throughput, in "elements" per second, is
//! frames per second.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use horde_twin::render::{CameraPose, Renderer, RobotVisual, Scene, View};
use horde_twin::sim::{Pen, Pose2};

fn bench(c: &mut Criterion) {
    let mut renderer = match Renderer::new() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("no renderer, nothing to measure: {e}");
            return;
        }
    };
    eprintln!("adapter: {}", renderer.adapter());
    let pen = Pen::rlai().scene();
    let robot = RobotVisual::critterbot();
    let mut group = c.benchmark_group(format!("frames on {}", renderer.adapter()));
    group.sample_size(20);
    group.throughput(Throughput::Elements(1));
    let mut theta = 0.0;
    let top = View::TopDown {
        size: pen.size,
        margin: 0.08,
    };
    group.bench_function("top-down 640x480", |b| {
        b.iter(|| {
            theta += 0.01;
            let scene = Scene::pen(&pen).with_robot(&robot, Pose2::new(1.0, 1.0, theta));
            black_box(renderer.render(&scene, &top, 640, 480).expect("renders"))
        })
    });
    group.bench_function("camera 160x120", |b| {
        b.iter(|| {
            theta += 0.01;
            let pose = Pose2::new(1.0, 1.0, theta);
            let camera = CameraPose::critterbot_front(pose);
            let scene = Scene::pen(&pen).with_robot(&robot, pose);
            black_box(
                renderer
                    .render(&scene, &View::Camera(camera), camera.width, camera.height)
                    .expect("renders"),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

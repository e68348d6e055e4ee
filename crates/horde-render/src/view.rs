//! Where the scene is seen from: an orthographic top-down view of the whole pen, a perspective
//! chase view behind a robot, or a camera at a given pose (the Create's front camera). Each
//! becomes one view-projection matrix in wgpu's clip space (depth in [0, 1]).

use nalgebra::{Matrix4, Orthographic3, Perspective3, Point3, Vector3};

use super::error::RenderError;
use horde_robot::{CameraPose, Pose2};

/// How to look at the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum View {
    /// Straight down on a floor of `size` metres (x east to the right, y north up), with a
    /// `margin` around it.
    TopDown { size: [f64; 2], margin: f64 },
    /// Behind and above a robot at `pose`, looking where it goes.
    Chase { pose: Pose2 },
    /// Through a camera.
    Camera(CameraPose),
}

/// The views by name, for the command line and scenario files.
pub const VIEW_NAMES: [&str; 3] = ["top", "chase", "camera"];

/// OpenGL's clip depth [−1, 1] to wgpu's [0, 1].
fn gl_to_wgpu() -> Matrix4<f32> {
    Matrix4::new(
        1.0, 0.0, 0.0, 0.0, //
        0.0, 1.0, 0.0, 0.0, //
        0.0, 0.0, 0.5, 0.5, //
        0.0, 0.0, 0.0, 1.0,
    )
}

fn point(p: [f64; 3]) -> Point3<f32> {
    Point3::new(p[0] as f32, p[1] as f32, p[2] as f32)
}

fn vector(p: [f64; 3]) -> Vector3<f32> {
    Vector3::new(p[0] as f32, p[1] as f32, p[2] as f32)
}

impl View {
    /// The view-projection matrix for an image of `width` × `height` pixels. Errors: a camera
    /// whose directions are zero or parallel, or whose field of view is not in (0, 180).
    pub fn matrix(&self, width: u32, height: u32) -> Result<Matrix4<f32>, RenderError> {
        let aspect = width as f32 / height.max(1) as f32;
        let m = match *self {
            View::TopDown { size, margin } => {
                let (cx, cy) = (size[0] / 2.0, size[1] / 2.0);
                // Fit the floor and its margin, keeping squares square.
                let (mut hw, mut hh) = (size[0] / 2.0 + margin, size[1] / 2.0 + margin);
                if (hw / hh) < f64::from(aspect) {
                    hw = hh * f64::from(aspect);
                } else {
                    hh = hw / f64::from(aspect);
                }
                let view = Matrix4::look_at_rh(
                    &point([cx, cy, 5.0]),
                    &point([cx, cy, 0.0]),
                    &Vector3::y(),
                );
                let projection =
                    Orthographic3::new(-hw as f32, hw as f32, -hh as f32, hh as f32, 0.5, 10.0);
                projection.to_homogeneous() * view
            }
            View::Chase { pose } => {
                let (s, c) = pose.theta.sin_cos();
                let eye = [pose.x - 0.9 * c, pose.y - 0.9 * s, 0.75];
                let target = [pose.x + 0.3 * c, pose.y + 0.3 * s, 0.05];
                let view = Matrix4::look_at_rh(&point(eye), &point(target), &Vector3::z());
                Perspective3::new(aspect, 55f32.to_radians(), 0.05, 20.0).to_homogeneous() * view
            }
            View::Camera(camera) => {
                let f = vector(camera.forward);
                let up = vector(camera.up);
                if f.norm() < 1e-9 || up.norm() < 1e-9 || f.cross(&up).norm() < 1e-6 * f.norm() {
                    return Err(RenderError::Invalid(format!(
                        "a camera needs a forward and an up direction that are non-zero and not \
                         parallel (forward {:?}, up {:?})",
                        camera.forward, camera.up
                    )));
                }
                let fov = camera.vertical_fov_deg;
                if !(fov > 0.0 && fov < 180.0) {
                    return Err(RenderError::Invalid(format!(
                        "a camera's vertical field of view must lie in (0, 180) degrees, not {fov}"
                    )));
                }
                let eye = point(camera.position);
                let view = Matrix4::look_at_rh(&eye, &(eye + f), &up);
                Perspective3::new(aspect, (fov as f32).to_radians(), 0.02, 20.0).to_homogeneous()
                    * view
            }
        };
        Ok(gl_to_wgpu() * m)
    }
}

/// Where pen point `p` lands in an image of `width` × `height` pixels seen through `matrix`
/// (column, row from the top-left corner), or `None` behind the camera.
pub fn project(matrix: &Matrix4<f32>, p: [f64; 3], width: u32, height: u32) -> Option<[f32; 2]> {
    let clip = matrix * nalgebra::Vector4::new(p[0] as f32, p[1] as f32, p[2] as f32, 1.0);
    if clip.w <= 1e-6 {
        return None;
    }
    let (x, y) = (clip.x / clip.w, clip.y / clip.w);
    Some([
        (x + 1.0) / 2.0 * width as f32,
        (1.0 - y) / 2.0 * height as f32,
    ])
}

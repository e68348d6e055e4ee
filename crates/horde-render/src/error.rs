//! The render room's errors.

use thiserror::Error;

/// What goes wrong while rendering. Every message says what to do about it.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RenderError {
    /// No graphics adapter at all, not even a software one.
    #[error(
        "no graphics adapter found (tried {tried}): install Mesa's software drivers, e.g. \
         `apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri` (llvmpipe through EGL/GL) or \
         `apt-get install mesa-vulkan-drivers libvulkan1` (lavapipe through Vulkan)"
    )]
    NoAdapter { tried: String },
    /// The adapter was found but refused a device or an operation.
    #[error("the graphics device `{adapter}` failed: {message}")]
    Device { adapter: String, message: String },
    /// A robot description the renderer cannot draw.
    #[error("{source_name}: {message}")]
    Urdf {
        source_name: String,
        message: String,
    },
    /// A bad request: an image size, a tick, a view.
    #[error("{0}")]
    Invalid(String),
    /// An image that cannot be written.
    #[error("cannot write `{path}`: {message}")]
    Write { path: String, message: String },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_adapter_says_what_to_install() {
        let e = RenderError::NoAdapter {
            tried: "Vulkan and GL (EGL)".into(),
        };
        let m = e.to_string();
        assert!(m.contains("mesa-vulkan-drivers libvulkan1"), "{m}");
        assert!(m.contains("libegl-mesa0"), "{m}");
    }
}

//! Whether this build has the OpenCL backend (the default cargo feature `opencl`) and whether
//! it finds a device; the one place that knows. Without the feature ppmlab links no libOpenCL,
//! runs `--backend cpu` and every command that needs no OpenCL, and answers any request for
//! OpenCL with [`NOT_BUILT`].

use crate::backend::Backend;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use std::sync::Arc;

/// True when the OpenCL backend is compiled in.
pub const BUILT: bool = cfg!(feature = "opencl");

/// The answer to a request for OpenCL in a build without it.
pub const NOT_BUILT: &str = "this ppmlab was built without OpenCL (the cargo feature `opencl`, \
on by default, was left out): rebuild with default features (`cargo build --release`), or use \
--backend cpu";

/// True when OpenCL is built and a platform with a device exists (probed once per process).
pub fn device_available() -> bool {
    #[cfg(feature = "opencl")]
    {
        crate::cl::device_available()
    }
    #[cfg(not(feature = "opencl"))]
    {
        false
    }
}

/// The OpenCL backend for these settings, or [`NOT_BUILT`].
pub fn backend(scene: Arc<Scene>, s: &RenderSettings) -> anyhow::Result<Box<dyn Backend>> {
    #[cfg(feature = "opencl")]
    {
        Ok(Box::new(crate::cl::OpenClBackend::new(scene, s)?))
    }
    #[cfg(not(feature = "opencl"))]
    {
        let _ = (scene, s);
        anyhow::bail!(NOT_BUILT)
    }
}

/// Ok when OpenCL is built; else the [`NOT_BUILT`] error naming `what` needs it.
pub fn require(what: &str) -> anyhow::Result<()> {
    if BUILT {
        Ok(())
    } else {
        anyhow::bail!("{what} needs OpenCL: {NOT_BUILT}")
    }
}

//! Obstacles: the geometry muscles wrap over, each fixed on a body.

use nalgebra::Vector3;

use crate::frame::Frame;
use crate::wrap::Quadrant;

/// An obstacle's geometry, with frames in the frame of the body each part is fixed on.
#[derive(Clone, Debug)]
pub enum ObstacleShape {
    /// Appendix C of Garner & Pandy.
    Sphere {
        /// Radius (> 0).
        radius: f64,
        /// Frame: origin at the centre.
        frame: Frame,
    },
    /// Appendix D.
    Cylinder {
        /// Signed radius.
        radius: f64,
        /// Frame: z along the axis.
        frame: Frame,
    },
    /// Appendix E: two cylinders, each on its own body.
    DoubleCylinder {
        /// Body of cylinder U.
        u_body: usize,
        /// Signed radius of U.
        u_radius: f64,
        /// Frame of U in its body.
        u_frame: Frame,
        /// Body of cylinder V.
        v_body: usize,
        /// Signed radius of V.
        v_radius: f64,
        /// Frame of V in its body.
        v_frame: Frame,
    },
    /// Appendix F.
    CappedCylinder {
        /// Signed radius of both sections.
        radius: f64,
        /// Frame: origin at the sphere's centre, +z towards the sphere.
        frame: Frame,
    },
    /// An ellipsoid with semi-axes along its frame's axes (wrapped by geodesic shooting).
    Ellipsoid {
        /// Semi-axes along x, y, z.
        radii: Vector3<f64>,
        /// Frame: origin at the centre.
        frame: Frame,
    },
    /// OpenSim's WrapSphere with a quadrant: OpenSim's rules of engagement and side, the exact
    /// path over that side ([`crate::wrap::opensim`]).
    WrapSphere {
        /// Radius (> 0).
        radius: f64,
        /// Frame: origin at the centre.
        frame: Frame,
        /// The side it wraps on.
        quadrant: Quadrant,
    },
    /// OpenSim's WrapCylinder: finite, with a quadrant ([`crate::wrap::opensim`]).
    WrapCylinder {
        /// Radius (> 0).
        radius: f64,
        /// Length along the axis, centred on the frame's origin.
        length: f64,
        /// Frame: z along the axis.
        frame: Frame,
        /// The side it wraps on.
        quadrant: Quadrant,
    },
}

/// An obstacle fixed on a body.
#[derive(Clone, Debug)]
pub struct Obstacle {
    /// Unique name.
    pub name: String,
    /// The body it is fixed on (for the double cylinder: the body of U).
    pub body: usize,
    /// Its geometry.
    pub shape: ObstacleShape,
}

impl Obstacle {
    /// The name used in files: `sphere`, `cylinder`, `double_cylinder`, `capped_cylinder`,
    /// `ellipsoid`, `wrap_sphere`, `wrap_cylinder`.
    pub fn kind(&self) -> &'static str {
        match self.shape {
            ObstacleShape::Sphere { .. } => "sphere",
            ObstacleShape::Cylinder { .. } => "cylinder",
            ObstacleShape::DoubleCylinder { .. } => "double_cylinder",
            ObstacleShape::CappedCylinder { .. } => "capped_cylinder",
            ObstacleShape::Ellipsoid { .. } => "ellipsoid",
            ObstacleShape::WrapSphere { .. } => "wrap_sphere",
            ObstacleShape::WrapCylinder { .. } => "wrap_cylinder",
        }
    }
}

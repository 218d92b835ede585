//! # musclewrap
//!
//! Muscle paths wrapping over bones, after the obstacle-set method of Garner & Pandy (2000):
//! single sphere, single cylinder, double cylinder and sphere-capped cylinder, with an f64
//! CPU reference that every faster path is checked against.
//!
//! ```
//! use musclewrap::{Frame, ObstacleSet, Sphere, Status};
//! use nalgebra::Vector3;
//!
//! // A sphere of radius 1 at the origin; the straight line from P to S would pass through it.
//! let sphere = ObstacleSet::Sphere(Sphere::new("sphere", 1.0, Frame::IDENTITY)?);
//! let path = sphere.wrap(&Vector3::new(-2.0, 0.1, 0.0), &Vector3::new(2.0, 0.1, 0.0))?;
//! assert_eq!(path.status, Status::Wrapped);
//! assert!(path.length > 4.0);
//! assert_eq!(path.points().len(), 4); // P, Q, T, S
//! # Ok::<(), musclewrap::Error>(())
//! ```

pub mod bench;
pub mod error;
pub mod eval;
pub mod fit;
pub mod frame;
pub mod gpu;
pub mod io;
pub mod kinematics;
pub mod lean;
pub mod model;
pub mod moment_arm;
pub mod numeric;
pub mod poses;
pub mod sweep;
pub mod wrap;

pub use error::{Error, Result};
pub use frame::Frame;
pub use model::Model;
pub use wrap::{CappedCylinder, Cylinder, DoubleCylinder, Ellipsoid, ObstacleSet, Solve, Sphere, Status, WrapResult};

//! # musclewrap
//!
//! Muscle paths wrapping over bones, after the obstacle-set method of Garner & Pandy (2000):
//! single sphere, single cylinder, double cylinder and sphere-capped cylinder, with an f64
//! CPU reference that every faster path is checked against.
//!
//! The modules are the stops on the data's way, each importing only from those before it
//! (`docs/architecture.md`): [`codes`] and [`frame`]; [`wrap`], the reference per obstacle set;
//! [`model`]; [`kinematics`]; [`poses`]; [`evaluate`]; [`output`]; the jobs [`sweep`],
//! [`merge`] and [`mod@bench`]; and [`commands`], the command line's thin runs over them.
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
pub mod codes;
pub mod commands;
pub mod compare;
pub mod error;
pub mod evaluate;
pub mod fit;
pub mod frame;
pub mod kinematics;
pub mod merge;
pub mod model;
pub mod numeric;
pub mod output;
pub mod poses;
pub mod sweep;
pub mod wrap;

pub use codes::Status;
pub use error::{Error, Result};
pub use frame::Frame;
pub use model::Model;
pub use wrap::{CappedCylinder, Cylinder, DoubleCylinder, Ellipsoid, ObstacleSet, Solve, Sphere, WrapResult};

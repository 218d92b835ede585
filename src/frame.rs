//! Rigid reference frames: an origin and three orthonormal axes expressed in a parent frame.

use nalgebra::{Matrix3, Vector3};

use crate::error::{Error, Result};

/// How far from orthonormal given axes may be and still be re-orthonormalised (DESIGN.md).
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-6;

/// A right-handed orthonormal frame: a point fixed in it at local `x` is at
/// `origin + axes * x` in the parent frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// The frame's origin in parent coordinates.
    pub origin: Vector3<f64>,
    /// Columns: the frame's x, y and z axes in parent coordinates.
    pub axes: Matrix3<f64>,
}

impl Default for Frame {
    fn default() -> Self {
        Frame::IDENTITY
    }
}

impl Frame {
    /// The parent frame itself.
    pub const IDENTITY: Frame =
        Frame { origin: Vector3::new(0.0, 0.0, 0.0), axes: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0) };

    /// A frame from its origin, x axis and z axis (y = z × x), all in parent coordinates.
    /// Axes within [`ORTHONORMAL_TOLERANCE`] of unit length and of perpendicular are
    /// re-orthonormalised (z kept, x made perpendicular to it); worse is an error naming `field`.
    pub fn from_x_z(field: &str, origin: Vector3<f64>, x: Vector3<f64>, z: Vector3<f64>) -> Result<Frame> {
        check_finite(&format!("{field}.origin"), &origin)?;
        check_finite(&format!("{field}.x"), &x)?;
        check_finite(&format!("{field}.z"), &z)?;
        check_unit(&format!("{field}.x"), &x)?;
        check_unit(&format!("{field}.z"), &z)?;
        let dot = x.dot(&z);
        if dot.abs() > ORTHONORMAL_TOLERANCE {
            return Err(Error::invalid(
                format!("{field}.x·{field}.z"),
                dot,
                format!("x and z axes must be perpendicular (within {ORTHONORMAL_TOLERANCE})"),
            ));
        }
        let z = z.normalize();
        let x = (x - z * x.dot(&z)).normalize();
        let y = z.cross(&x);
        Ok(Frame { origin, axes: Matrix3::from_columns(&[x, y, z]) })
    }

    /// A frame where only the z axis matters (a cylinder's axis): x is chosen perpendicular
    /// to z, along the parent axis least aligned with z.
    pub fn from_z(field: &str, origin: Vector3<f64>, z: Vector3<f64>) -> Result<Frame> {
        check_finite(&format!("{field}.z"), &z)?;
        check_unit(&format!("{field}.z"), &z)?;
        let zn = z.normalize();
        let pick = if zn.x.abs() <= zn.y.abs() && zn.x.abs() <= zn.z.abs() {
            Vector3::x()
        } else if zn.y.abs() <= zn.z.abs() {
            Vector3::y()
        } else {
            Vector3::z()
        };
        let x = (pick - zn * pick.dot(&zn)).normalize();
        Frame::from_x_z(field, origin, x, zn)
    }

    /// A point given in parent coordinates, expressed in this frame.
    #[inline]
    pub fn to_local(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.axes.tr_mul(&(p - self.origin))
    }

    /// A point given in this frame, expressed in parent coordinates.
    #[inline]
    pub fn to_parent(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.origin + self.axes * p
    }
}

/// Rejects a vector with a NaN or infinite component, naming the component.
pub fn check_finite(field: &str, v: &Vector3<f64>) -> Result<()> {
    for (i, c) in v.iter().enumerate() {
        if !c.is_finite() {
            return Err(Error::invalid(format!("{field}[{i}]"), c, "must be a finite number"));
        }
    }
    Ok(())
}

fn check_unit(field: &str, v: &Vector3<f64>) -> Result<()> {
    let n = v.norm();
    if (n - 1.0).abs() > ORTHONORMAL_TOLERANCE {
        return Err(Error::invalid(
            field,
            format!("[{}, {}, {}] (length {n})", v.x, v.y, v.z),
            format!("an axis must be a unit vector (within {ORTHONORMAL_TOLERANCE})"),
        ));
    }
    Ok(())
}

impl Frame {
    /// The frame `inner`, given in this frame, expressed in this frame's parent.
    #[inline]
    pub fn compose(&self, inner: &Frame) -> Frame {
        Frame { origin: self.to_parent(&inner.origin), axes: self.axes * inner.axes }
    }

    /// The parent frame expressed in this frame: `self.compose(&self.inverse())` is the identity.
    #[inline]
    pub fn inverse(&self) -> Frame {
        Frame { origin: -self.axes.tr_mul(&self.origin), axes: self.axes.transpose() }
    }

    /// The frame `other`, given in this frame's parent, expressed in this frame: the inverse of
    /// [`Frame::compose`] (`self.compose(&self.relative(other))` is `other`).
    #[inline]
    pub fn relative(&self, other: &Frame) -> Frame {
        Frame { origin: self.to_local(&other.origin), axes: self.axes.tr_mul(&other.axes) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `relative` undoes `compose`: a frame taken into another's coordinates and back is
    /// itself, to rounding, and a frame relative to itself is the identity.
    #[test]
    fn relative_is_the_inverse_of_compose() {
        let a = Frame::from_x_z("a", Vector3::new(0.3, -1.2, 2.0), Vector3::new(0.6, 0.8, 0.0), Vector3::z()).unwrap();
        let b = Frame::from_x_z("b", Vector3::new(-0.5, 0.4, 0.1), Vector3::new(0.0, 0.6, 0.8), Vector3::x()).unwrap();
        let back = a.compose(&a.relative(&b));
        assert!((back.origin - b.origin).norm() < 1e-15 && (back.axes - b.axes).norm() < 1e-15, "{back:?} vs {b:?}");
        let own = a.relative(&a);
        assert!(own.origin.norm() < 1e-15 && (own.axes - Frame::IDENTITY.axes).norm() < 1e-15, "{own:?}");
    }
}

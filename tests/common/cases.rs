//! The degenerate cases, once, as named data (DESIGN.md): every suite that evaluates obstacle
//! sets iterates over this list. Geometry in the obstacle's own frame, radius 1 unless stated.

use nalgebra::Vector3;

/// Which obstacle set a case is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Set {
    Sphere,
    Cylinder,
    CappedCylinder,
}

/// What the reference must answer for the case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Expect {
    /// Status `inside`, straight length, pierces.
    Inside,
    /// Straight, with the given `pierces`.
    Straight { pierces: bool },
    /// Wrapped with this length.
    Wrapped { length: f64 },
    /// This length, straight or wrapped: the onset itself, where rounding decides the status.
    Onset { length: f64 },
}

/// One named case.
#[derive(Clone, Copy, Debug)]
pub struct Case {
    pub name: &'static str,
    pub set: Set,
    pub radius: f64,
    pub p: Vector3<f64>,
    pub s: Vector3<f64>,
    pub expect: Expect,
}

const fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

/// √(d² − 1) + √(d² − 1) + π − 2·acos(1/d): P and S at distance d on opposite sides of a unit circle.
fn through_centre(d: f64) -> f64 {
    2.0 * (d * d - 1.0).sqrt() + (std::f64::consts::PI - 2.0 * (1.0 / d).acos())
}

/// Every degenerate case.
pub fn all() -> Vec<Case> {
    let pi = std::f64::consts::PI;
    vec![
        Case {
            name: "sphere: P inside",
            set: Set::Sphere,
            radius: 1.0,
            p: v(0.5, 0.0, 0.0),
            s: v(3.0, 1.0, 0.0),
            expect: Expect::Inside,
        },
        Case {
            name: "sphere: S inside",
            set: Set::Sphere,
            radius: 1.0,
            p: v(3.0, 1.0, 0.0),
            s: v(0.0, 0.0, 0.0),
            expect: Expect::Inside,
        },
        Case {
            name: "sphere: P = S",
            set: Set::Sphere,
            radius: 1.0,
            p: v(2.0, 1.0, 0.5),
            s: v(2.0, 1.0, 0.5),
            expect: Expect::Straight { pierces: false },
        },
        Case {
            name: "sphere: P, O, S collinear, O between",
            set: Set::Sphere,
            radius: 1.0,
            p: v(-2.0, 0.0, 0.0),
            s: v(3.0, 0.0, 0.0),
            expect: Expect::Wrapped {
                length: 3f64.sqrt() + 8f64.sqrt() + pi - (0.5f64).acos() - (1.0f64 / 3.0).acos(),
            },
        },
        Case {
            name: "sphere: P, O, S collinear along z, O between",
            set: Set::Sphere,
            radius: 1.0,
            p: v(0.0, 0.0, -2.0),
            s: v(0.0, 0.0, 2.0),
            expect: Expect::Wrapped { length: through_centre(2.0) },
        },
        Case {
            name: "sphere: P, O, S collinear, same side",
            set: Set::Sphere,
            radius: 1.0,
            p: v(2.0, 0.0, 0.0),
            s: v(5.0, 0.0, 0.0),
            expect: Expect::Straight { pierces: false },
        },
        Case {
            name: "sphere: P on the surface",
            set: Set::Sphere,
            radius: 1.0,
            p: v(0.0, 1.0, 0.0),
            s: v(0.0, -2.0, 0.0),
            expect: Expect::Wrapped { length: 3f64.sqrt() + pi - (0.5f64).acos() },
        },
        Case {
            name: "sphere: grazing, PS tangent at its midpoint",
            set: Set::Sphere,
            radius: 1.0,
            p: v(-2.0, 1.0, 0.0),
            s: v(2.0, 1.0, 0.0),
            expect: Expect::Onset { length: 4.0 },
        },
        Case {
            name: "sphere: just clear",
            set: Set::Sphere,
            radius: 1.0,
            p: v(-2.0, 1.0 + 1e-9, 0.0),
            s: v(2.0, 1.0 + 1e-9, 0.0),
            expect: Expect::Straight { pierces: false },
        },
        Case {
            name: "cylinder: P inside",
            set: Set::Cylinder,
            radius: 1.0,
            p: v(0.2, 0.3, 5.0),
            s: v(3.0, 0.0, 0.0),
            expect: Expect::Inside,
        },
        Case {
            name: "cylinder: S inside, negative radius",
            set: Set::Cylinder,
            radius: -1.0,
            p: v(3.0, 0.0, 0.0),
            s: v(0.0, 0.9, -1.0),
            expect: Expect::Inside,
        },
        Case {
            name: "cylinder: P = S",
            set: Set::Cylinder,
            radius: 1.0,
            p: v(2.0, 0.0, 1.0),
            s: v(2.0, 0.0, 1.0),
            expect: Expect::Straight { pierces: false },
        },
        Case {
            name: "cylinder: zero-length arc, P and S on the same tangent line",
            set: Set::Cylinder,
            radius: 1.0,
            p: v(1.0, -2.0, 0.0),
            s: v(1.0, 3.0, 2.0),
            expect: Expect::Onset { length: (25.0f64 + 4.0).sqrt() },
        },
        Case {
            name: "cylinder: P, axis, S coplanar, axis between them",
            set: Set::Cylinder,
            radius: 1.0,
            p: v(-2.0, 0.0, 0.0),
            s: v(2.0, 0.0, 0.0),
            expect: Expect::Wrapped { length: through_centre(2.0) },
        },
        Case {
            name: "cylinder: wrap angle past 180°, straight line cuts",
            set: Set::Cylinder,
            radius: 1.0,
            p: v(1.2, 0.0, 0.0),
            s: v(0.0, -1.2, 0.3),
            expect: Expect::Straight { pierces: true },
        },
        Case {
            name: "cylinder: P on the surface, axis direction",
            set: Set::Cylinder,
            radius: 1.0,
            p: v(1.0, 0.0, 0.0),
            s: v(1.0, 0.0, 4.0),
            expect: Expect::Onset { length: 4.0 },
        },
        Case {
            name: "capped: P inside the cylinder part",
            set: Set::CappedCylinder,
            radius: 1.0,
            p: v(0.5, 0.0, -3.0),
            s: v(0.0, 0.0, 3.0),
            expect: Expect::Inside,
        },
        Case {
            name: "capped: S inside the ball",
            set: Set::CappedCylinder,
            radius: -1.0,
            p: v(2.0, 0.0, -1.0),
            s: v(0.0, 0.3, 0.5),
            expect: Expect::Inside,
        },
        Case {
            name: "capped: above the cap inside the cylinder's radius is outside",
            set: Set::CappedCylinder,
            radius: 1.0,
            p: v(0.5, 0.0, 1.5),
            s: v(0.5, 0.0, 3.0),
            expect: Expect::Straight { pierces: false },
        },
        Case {
            name: "capped: P = S",
            set: Set::CappedCylinder,
            radius: 1.0,
            p: v(2.0, 0.0, -1.0),
            s: v(2.0, 0.0, -1.0),
            expect: Expect::Straight { pierces: false },
        },
        Case {
            name: "capped: both on the sphere side, through the centre",
            set: Set::CappedCylinder,
            radius: 1.0,
            p: v(-2.0, 0.0, 0.0),
            s: v(2.0, 0.0, 0.0),
            expect: Expect::Wrapped { length: through_centre(2.0) },
        },
    ]
}

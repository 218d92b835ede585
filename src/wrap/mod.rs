//! The CPU reference of Garner & Pandy's obstacle-set method, in f64: one file per obstacle
//! set, each function working in its obstacle's own frame, and [`ObstacleSet`] to dispatch over
//! them from any parent frame.
//!
//! Every function here is total: for any finite input it returns a [`WrapResult`] whose numbers
//! are finite. Inputs that cannot describe geometry are rejected when an obstacle is built
//! ([`Sphere::new`], ...) or when a path is asked for ([`ObstacleSet::wrap`]).

pub mod capped_cylinder;
pub mod cylinder;
pub mod double_cylinder;
pub mod ellipsoid;
pub mod opensim;
pub mod sphere;
pub mod tangency;

use nalgebra::Vector3;

pub use crate::codes::Status;
use crate::error::{Error, Result};
use crate::frame::{check_finite, Frame};
pub use opensim::{Engaged, Quadrant};

/// The most via points a path can have (P, Q, G, H, T, S of the double cylinder).
pub const MAX_POINTS: usize = 6;

/// How an iterative obstacle set's root solve went.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Solve {
    /// Iterations (double cylinder: Newton steps; capped cylinder: root-solver steps of (F.9)).
    pub iterations: u32,
    /// Whether the solve met its tolerance (the double cylinder: its residual at 1e-13 of the
    /// problem's size, or at its rounding floor within 1e3 of that).
    pub converged: bool,
}

/// One muscle path over an obstacle set: its length, status and via points, P first, S last.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrapResult {
    /// Total path length, the sum of [`WrapResult::segments`].
    pub length: f64,
    /// Straight, wrapped or inside.
    pub status: Status,
    /// True when the reported path is a straight line that cuts the obstacle's solid (a path
    /// the rule of (A.2) makes straight although it passes through the bone, or an `Inside`
    /// case).
    pub pierces: bool,
    /// For iterative sets, how the root solve went.
    pub solve: Option<Solve>,
    /// For the double cylinder: whether the path contacts U and V.
    pub active: Option<[bool; 2]>,
    /// For the capped cylinder: the decision tree of Appendix F had no valid answer and the
    /// shortest valid path among the candidates was returned instead.
    pub fallback: bool,
    points: [Vector3<f64>; MAX_POINTS],
    segments: [f64; MAX_POINTS - 1],
    n_points: u8,
}

impl WrapResult {
    /// The straight line from `p` to `s`.
    pub fn straight(p: Vector3<f64>, s: Vector3<f64>, status: Status, pierces: bool) -> WrapResult {
        let mut r = WrapResult::from_path(&[p, s], &[distance(&p, &s)]);
        r.status = status;
        r.pierces = pierces;
        r
    }

    /// A wrapped path through `points` (P first, S last) with the given segment lengths
    /// (straight pieces and arcs alike); the length is their sum.
    pub fn wrapped(points: &[Vector3<f64>], segments: &[f64]) -> WrapResult {
        WrapResult::from_path(points, segments)
    }

    fn from_path(points: &[Vector3<f64>], segments: &[f64]) -> WrapResult {
        assert!(points.len() >= 2 && points.len() <= MAX_POINTS && segments.len() + 1 == points.len());
        let mut r = WrapResult {
            length: segments.iter().sum(),
            status: Status::Wrapped,
            pierces: false,
            solve: None,
            active: None,
            fallback: false,
            points: [Vector3::zeros(); MAX_POINTS],
            segments: [0.0; MAX_POINTS - 1],
            n_points: points.len() as u8,
        };
        r.points[..points.len()].copy_from_slice(points);
        r.segments[..segments.len()].copy_from_slice(segments);
        r
    }

    /// A straight result whose one segment is set to its `length` (for lengths measured
    /// elsewhere, such as on the GPU).
    pub fn with_single_segment(mut self) -> WrapResult {
        debug_assert_eq!(self.n_points, 2);
        self.segments[0] = self.length;
        self
    }

    /// The via points of the path in order, from the input P to the input S.
    pub fn points(&self) -> &[Vector3<f64>] {
        &self.points[..self.n_points as usize]
    }

    /// The length of each piece between consecutive points (straight or arc).
    pub fn segments(&self) -> &[f64] {
        &self.segments[..self.n_points as usize - 1]
    }

    /// The same path with every point mapped by `f` (a change of frame or a mirror).
    pub fn map_points(mut self, f: impl Fn(&Vector3<f64>) -> Vector3<f64>) -> WrapResult {
        for p in &mut self.points[..self.n_points as usize] {
            *p = f(p);
        }
        self
    }

    /// The path of a problem solved in a scale 1/`k` of this one ([`in_own_scale`]), brought
    /// back: every length and point times `k`, with the input `p` and `s` themselves at its ends.
    fn scaled_back(mut self, k: f64, p: &Vector3<f64>, s: &Vector3<f64>) -> WrapResult {
        let n = self.n_points as usize;
        if n == 2 {
            // A straight path: its length measured in the input's own numbers.
            self.length = distance(p, s);
            self.segments[0] = self.length;
            (self.points[0], self.points[1]) = (*p, *s);
            return self;
        }
        self.length *= k;
        for x in &mut self.segments[..n - 1] {
            *x *= k;
        }
        for x in &mut self.points[1..n - 1] {
            *x *= k;
        }
        (self.points[0], self.points[n - 1]) = (*p, *s);
        self
    }

    /// The same path walked from S to P.
    pub fn reversed(mut self) -> WrapResult {
        let n = self.n_points as usize;
        self.points[..n].reverse();
        self.segments[..n - 1].reverse();
        self
    }
}

/// |b − a| over the whole f64 range: the plain form, whose squares vanish below about 1e-154
/// and overflow above 1e154, where it is exact, else scaled by the largest component.
pub fn distance(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let d = b - a;
    let n = d.norm();
    if n.is_finite() && n > 1e-150 {
        return n;
    }
    let m = d.amax();
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    m * (d / m).norm()
}

/// Obstacle sizes and coordinates within 1e±`SCALE_FREE` need no change of scale: the sets
/// take products of at most four lengths, which stay in the f64 range there.
const SCALE_FREE: f64 = 1e70;

/// `solve` on the problem of bounding points `p` and `s` scaled by 1/`k` (the obstacle's size:
/// its radius, or its largest semi-axis), the answer scaled back by `k`; `solve` is told the
/// factor its lengths are divided by (1 where the problem is solved as it is): every set computes in
/// its obstacle's own scale wherever its squares would leave the f64 range (obstacles beyond
/// 1e±70, or points beyond 1e70), so that a case scaled by any factor in that range gives that
/// factor times the length (squares of coordinates near 1e±154 would otherwise overflow or
/// vanish). Within it the problem is solved as it is, to the last bit as before.
fn in_own_scale(
    k: f64,
    p: &Vector3<f64>,
    s: &Vector3<f64>,
    solve: impl FnOnce(f64, Vector3<f64>, Vector3<f64>) -> WrapResult,
) -> WrapResult {
    match needs_own_scale(k, p, s) {
        false => solve(1.0, *p, *s),
        true => solve(k, p / k, s / k).scaled_back(k, p, s),
    }
}

/// Whether a problem of size `k` with bounding points `p` and `s` leaves the range where the
/// sets compute as they are ([`SCALE_FREE`]).
fn needs_own_scale(k: f64, p: &Vector3<f64>, s: &Vector3<f64>) -> bool {
    !((1.0 / SCALE_FREE..=SCALE_FREE).contains(&k) && p.amax().max(s.amax()) <= SCALE_FREE)
}

fn check_radius(field: &str, r: f64, signed: bool) -> Result<()> {
    if !r.is_finite() {
        return Err(Error::invalid(field, r, "a radius must be a finite number"));
    }
    if r == 0.0 {
        return Err(Error::invalid(field, r, "a radius must not be zero"));
    }
    if !signed && r < 0.0 {
        return Err(Error::invalid(field, r, "a sphere's radius must be positive (Appendix C)"));
    }
    Ok(())
}

/// A sphere (Appendix C): centre at its frame's origin, radius > 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    radius: f64,
    frame: Frame,
}

impl Sphere {
    /// A sphere of the given radius; `field` names it in errors.
    pub fn new(field: &str, radius: f64, frame: Frame) -> Result<Sphere> {
        check_radius(&format!("{field}.radius"), radius, false)?;
        Ok(Sphere { radius, frame })
    }
    /// Radius (> 0).
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Frame: origin at the centre.
    pub fn frame(&self) -> &Frame {
        &self.frame
    }
}

/// An infinite cylinder (Appendix D): axis along its frame's z, signed radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    radius: f64,
    frame: Frame,
}

impl Cylinder {
    /// A cylinder of the given signed radius; `field` names it in errors.
    pub fn new(field: &str, radius: f64, frame: Frame) -> Result<Cylinder> {
        check_radius(&format!("{field}.radius"), radius, true)?;
        Ok(Cylinder { radius, frame })
    }
    /// Signed radius: > 0 wraps counter-clockwise about the frame's +z.
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Frame: origin on the axis, z along it.
    pub fn frame(&self) -> &Frame {
        &self.frame
    }
}

/// Two cylinders wrapped in turn, U first, with no bounding point between them (Appendix E).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DoubleCylinder {
    /// The cylinder the path meets first.
    pub u: Cylinder,
    /// The cylinder the path meets second.
    pub v: Cylinder,
}

/// A semi-infinite cylinder capped by a sphere of the same radius (Appendix F): frame origin
/// at the sphere's centre on the axis, +z along the axis towards the sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CappedCylinder {
    radius: f64,
    frame: Frame,
}

impl CappedCylinder {
    /// A capped cylinder of the given signed radius; `field` names it in errors.
    pub fn new(field: &str, radius: f64, frame: Frame) -> Result<CappedCylinder> {
        check_radius(&format!("{field}.radius"), radius, true)?;
        Ok(CappedCylinder { radius, frame })
    }
    /// Signed radius of both sections.
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Frame: origin at the sphere's centre, +z towards the sphere.
    pub fn frame(&self) -> &Frame {
        &self.frame
    }
}

/// An ellipsoid (van der Helm et al. 1992, the thorax): centre at its frame's origin, semi-axes
/// along its frame's x, y and z, each > 0. Wrapped by geodesic shooting ([`ellipsoid`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipsoid {
    radii: Vector3<f64>,
    frame: Frame,
}

impl Ellipsoid {
    /// An ellipsoid of the given semi-axes; `field` names it in errors.
    pub fn new(field: &str, radii: Vector3<f64>, frame: Frame) -> Result<Ellipsoid> {
        for (i, r) in radii.iter().enumerate() {
            if !(r.is_finite() && *r > 0.0) {
                return Err(Error::invalid(
                    format!("{field}.radii[{i}]"),
                    r,
                    "a semi-axis must be a positive finite number",
                ));
            }
        }
        Ok(Ellipsoid { radii, frame })
    }
    /// Semi-axes along the frame's x, y and z.
    pub fn radii(&self) -> &Vector3<f64> {
        &self.radii
    }
    /// Frame: origin at the centre.
    pub fn frame(&self) -> &Frame {
        &self.frame
    }
}

/// OpenSim's WrapSphere with a quadrant ([`opensim`]; with `all` it is Appendix C's sphere).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrapSphere {
    /// The sphere.
    pub sphere: Sphere,
    /// The side it wraps on.
    pub quadrant: Quadrant,
}

/// OpenSim's WrapCylinder ([`opensim`]): radius > 0, axis along its frame's z, `length` long,
/// centred on the frame's origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrapCylinder {
    radius: f64,
    length: f64,
    quadrant: Quadrant,
    frame: Frame,
}

impl WrapCylinder {
    /// A wrap cylinder; `field` names it in errors.
    pub fn new(field: &str, radius: f64, length: f64, quadrant: Quadrant, frame: Frame) -> Result<WrapCylinder> {
        check_radius(&format!("{field}.radius"), radius, false)?;
        if !(length.is_finite() && length > 0.0) {
            return Err(Error::invalid(format!("{field}.length"), length, "a cylinder's length must be positive"));
        }
        Ok(WrapCylinder { radius, length, quadrant, frame })
    }
    /// Radius (> 0).
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Length along the axis.
    pub fn length(&self) -> f64 {
        self.length
    }
    /// The side it wraps on.
    pub fn quadrant(&self) -> Quadrant {
        self.quadrant
    }
    /// Frame: origin at the middle of the axis, z along it.
    pub fn frame(&self) -> &Frame {
        &self.frame
    }
}

/// One of Garner & Pandy's four obstacle sets, van der Helm's ellipsoid, or one of OpenSim's
/// classic wrap objects, placed in a parent frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ObstacleSet {
    /// Appendix C.
    Sphere(Sphere),
    /// Appendix D.
    Cylinder(Cylinder),
    /// Appendix E.
    DoubleCylinder(DoubleCylinder),
    /// Appendix F.
    CappedCylinder(CappedCylinder),
    /// van der Helm's thorax: geodesic shooting, no closed form.
    Ellipsoid(Ellipsoid),
    /// OpenSim's WrapSphere with a quadrant.
    WrapSphere(WrapSphere),
    /// OpenSim's WrapCylinder.
    WrapCylinder(WrapCylinder),
}

impl ObstacleSet {
    /// The name used in files: `sphere`, `cylinder`, `double_cylinder`, `capped_cylinder`,
    /// `ellipsoid`.
    pub fn kind(&self) -> &'static str {
        match self {
            ObstacleSet::Sphere(_) => "sphere",
            ObstacleSet::Cylinder(_) => "cylinder",
            ObstacleSet::DoubleCylinder(_) => "double_cylinder",
            ObstacleSet::CappedCylinder(_) => "capped_cylinder",
            ObstacleSet::Ellipsoid(_) => "ellipsoid",
            ObstacleSet::WrapSphere(_) => "wrap_sphere",
            ObstacleSet::WrapCylinder(_) => "wrap_cylinder",
        }
    }

    /// The shortest path from `p` to `s` (bounding-fixed via points in the parent frame) over
    /// this obstacle set; via points come back in the parent frame. Non-finite points are an
    /// error naming `p` or `s`.
    pub fn wrap(&self, p: &Vector3<f64>, s: &Vector3<f64>) -> Result<WrapResult> {
        check_finite("p", p)?;
        check_finite("s", s)?;
        Ok(self.wrap_finite(p, s))
    }

    /// [`ObstacleSet::wrap`] for points already known to be finite.
    pub fn wrap_finite(&self, p: &Vector3<f64>, s: &Vector3<f64>) -> WrapResult {
        match self {
            ObstacleSet::Sphere(o) => {
                let f = &o.frame;
                sphere::wrap_sphere(o.radius, f.to_local(p), f.to_local(s)).map_points(|x| f.to_parent(x))
            }
            ObstacleSet::Cylinder(o) => {
                let f = &o.frame;
                cylinder::wrap_cylinder(o.radius, f.to_local(p), f.to_local(s)).map_points(|x| f.to_parent(x))
            }
            ObstacleSet::DoubleCylinder(o) => double_cylinder::wrap_double_cylinder(&o.u, &o.v, p, s),
            ObstacleSet::CappedCylinder(o) => {
                let f = &o.frame;
                capped_cylinder::wrap_capped_cylinder(o.radius, f.to_local(p), f.to_local(s))
                    .map_points(|x| f.to_parent(x))
            }
            ObstacleSet::Ellipsoid(o) => {
                let f = &o.frame;
                ellipsoid::wrap_ellipsoid(o.radii, f.to_local(p), f.to_local(s)).map_points(|x| f.to_parent(x))
            }
            ObstacleSet::WrapSphere(_) | ObstacleSet::WrapCylinder(_) => self.engage(p, s).path,
        }
    }

    /// The path from `p` to `s` and whether OpenSim would count it mandatory, as a path that
    /// offers an object several segments ranks them ([`opensim`]): OpenSim's WrapCylinder and
    /// WrapEllipsoid call a wrap of a segment that cuts them mandatory, its WrapSphere does
    /// with a quadrant only. The obstacle sets of Garner & Pandy and the ellipsoid stand in for
    /// OpenSim's objects of the same rules (a sphere for a WrapSphere of `all`, the ellipsoid
    /// for a WrapEllipsoid of `all`), and rank as they would.
    pub fn engage(&self, p: &Vector3<f64>, s: &Vector3<f64>) -> Engaged {
        let local = |f: &Frame, e: Engaged| Engaged { path: e.path.map_points(|x| f.to_parent(x)), ..e };
        match self {
            ObstacleSet::WrapSphere(o) => {
                let f = &o.sphere.frame;
                local(f, opensim::wrap_opensim_sphere(o.sphere.radius, o.quadrant, f.to_local(p), f.to_local(s)))
            }
            ObstacleSet::WrapCylinder(o) => {
                let f = &o.frame;
                let e =
                    opensim::wrap_opensim_cylinder(o.radius, o.length / 2.0, o.quadrant, f.to_local(p), f.to_local(s));
                local(f, e)
            }
            other => {
                let path = other.wrap_finite(p, s);
                let mandatory = matches!(other, ObstacleSet::Ellipsoid(_)) && path.status == Status::Wrapped;
                Engaged { path, mandatory }
            }
        }
    }
}

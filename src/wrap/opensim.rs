//! OpenSim's classic wrap objects, WrapSphere and WrapCylinder: OpenSim's own rules for when a
//! segment engages the object and round which side it goes, and over that side the exact
//! shortest path of Appendices C and D (OpenSim's own path over a cylinder is an approximate
//! helix, sometimes a turn too long; over a sphere's far side its arc comes out negative).
//! The rules were read from OpenSim 4.6 and measured against it case by case (docs/opensim.md):
//!
//! - **Inside**: a bounding point inside the sphere, or nearer the cylinder's axis line than its
//!   radius, leaves the segment straight (OpenSim's `insideRadius`).
//! - **Sphere**: the segment must cut the ball, whatever the quadrant. With `all` the path
//!   goes the short way (Appendix C exactly). With a quadrant, where both points lie on its
//!   side the short way too; else the side OpenSim's tangent-point rule picks, which may be
//!   the long way round.
//! - **Cylinder**, `all`: the segment must cut the infinite cylinder; the path goes the
//!   shorter way. With a quadrant: where P or S lies on its side, the segment must cut the
//!   cylinder, or cross the quadrant's plane with its point nearest the axis on the other side;
//!   where neither does, the path wraps round the quadrant's side whether or not the segment
//!   comes near. The side is the one OpenSim's table of tangent candidates picks.
//! - **Finite length**: OpenSim's own approximate contacts decide it: where both lie beyond
//!   the cylinder's ends the segment is straight; else the exact path over the infinite
//!   cylinder is taken, as OpenSim takes its own, also where an exact contact lies beyond an end.
//!
//! Every engaged path is also marked mandatory or not: a path with several candidate segments
//! takes the first mandatory one, else the wrapped one that adds least (OpenSim's PathWrap).

use nalgebra::{Vector2, Vector3};

use super::cylinder::{cylinder_contacts, segment_cuts_cylinder};
use super::sphere::{segment_enters_ball, wrap_sphere, wrap_sphere_long_way};
use super::tangency::is_inside;
use super::{in_own_scale, Status, WrapResult};

/// The half-space a wrap must pass through (OpenSim's `quadrant`): all of space, or the side
/// of one of the object frame's coordinate planes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quadrant {
    /// Either side.
    All,
    /// Where coordinate `axis` (0, 1, 2 for x, y, z) has the sign of `positive`.
    Half {
        /// 0, 1 or 2.
        axis: usize,
        /// The + side (else the − side).
        positive: bool,
    },
}

impl Quadrant {
    /// OpenSim's names: `all`, `x`, `+x`, `-x`, `y`, … (case ignored).
    pub fn parse(text: &str) -> Option<Quadrant> {
        let t = text.trim().to_ascii_lowercase();
        if t == "all" || t.is_empty() {
            return Some(Quadrant::All);
        }
        let (positive, rest) = match t.strip_prefix('-') {
            Some(rest) => (false, rest),
            None => (true, t.strip_prefix('+').unwrap_or(&t)),
        };
        let axis = ["x", "y", "z"].iter().position(|a| *a == rest)?;
        Some(Quadrant::Half { axis, positive })
    }

    /// The name in files: `all`, `+x`, `-y`, ….
    pub fn as_str(self) -> &'static str {
        match self {
            Quadrant::All => "all",
            Quadrant::Half { axis, positive } => ["-x", "+x", "-y", "+y", "-z", "+z"][2 * axis + positive as usize],
        }
    }

    /// Whether `p` lies on the quadrant's side, a coordinate of 0 counting as positive (as
    /// OpenSim's `DSIGN` has it); every point does for `All`.
    fn holds(self, p: &Vector3<f64>) -> bool {
        match self {
            Quadrant::All => true,
            Quadrant::Half { axis, positive } => (p[axis] >= 0.0) == positive,
        }
    }
}

/// An engaged wrap and how OpenSim ranks it among a path's candidate segments.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Engaged {
    /// The path (straight where the object does not engage).
    pub path: WrapResult,
    /// OpenSim's `mandatoryWrap`: the segment cuts the object (a path with several candidate
    /// segments takes the first such).
    pub mandatory: bool,
}

impl Engaged {
    fn straight(p: Vector3<f64>, s: Vector3<f64>, status: Status, pierces: bool) -> Engaged {
        Engaged { path: WrapResult::straight(p, s, status, pierces), mandatory: false }
    }
}

/// OpenSim's WrapSphere of `radius` about the origin, `p` and `s` in its frame.
pub fn wrap_opensim_sphere(radius: f64, quadrant: Quadrant, p: Vector3<f64>, s: Vector3<f64>) -> Engaged {
    let mut mandatory = false;
    let path = in_own_scale(radius, &p, &s, |k, p, s| {
        let e = sphere_rule(radius / k, quadrant, p, s);
        mandatory = e.mandatory;
        e.path
    });
    Engaged { path, mandatory }
}

/// [`wrap_opensim_sphere`] in whatever scale `radius` gives.
fn sphere_rule(radius: f64, quadrant: Quadrant, p: Vector3<f64>, s: Vector3<f64>) -> Engaged {
    if is_inside(p.norm(), radius) || is_inside(s.norm(), radius) {
        return Engaged::straight(p, s, Status::Inside, true);
    }
    if !segment_enters_ball(&p, &s, radius) {
        return Engaged::straight(p, s, Status::Straight, false);
    }
    let (on_p, on_s) = (quadrant.holds(&p), quadrant.holds(&s));
    let mandatory = quadrant != Quadrant::All && (on_p || on_s); // OpenSim: `all` is "wrapped", never mandatory
    let long = !(on_p && on_s) && sphere_goes_long_way(radius, quadrant, &p, &s);
    let path = if long { wrap_sphere_long_way(radius, p, s) } else { wrap_sphere(radius, p, s) };
    Engaged { mandatory: mandatory && path.status == Status::Wrapped, path }
}

/// OpenSim's side rule for a sphere with a quadrant where P and S are not both on its side:
/// of the two tangent points from each end in the plane of O, P and S, the one facing away
/// from P + S; both exchanged for the others when the two tangent segments together point
/// out of the quadrant. Whether the tangent point from P so chosen starts the long way round
/// (turning from P against P × S).
fn sphere_goes_long_way(radius: f64, quadrant: Quadrant, p: &Vector3<f64>, s: &Vector3<f64>) -> bool {
    let Quadrant::Half { axis, positive } = quadrant else { return false };
    let normal = p.cross(s);
    if normal.norm() <= 1e-14 * p.norm() * s.norm() {
        // P, O and S collinear: both ways are the same length; the short one it is.
        return false;
    }
    let n = normal.normalize();
    // The two tangent points from x in the plane: at angle asin(R/|x|) either side of x → O.
    let candidates = |x: &Vector3<f64>| {
        let d = x.norm();
        let y = -x / d;
        let z = n.cross(&y);
        let (sin, cos) = (radius / d, (1.0 - (radius / d) * (radius / d)).sqrt());
        let reach = d * cos;
        (x + (y * cos - z * sin) * reach, x + (y * cos + z * sin) * reach)
    };
    let away = (-p - s).normalize();
    let pick = |(a, b): (Vector3<f64>, Vector3<f64>)| {
        if a.normalize().dot(&away) > b.normalize().dot(&away) {
            (a, b)
        } else {
            (b, a)
        }
    };
    let (mut r1, other) = pick(candidates(p));
    let (r2, _) = pick(candidates(s));
    let side = if positive { 1.0 } else { -1.0 };
    if ((r1 - p) + (r2 - s))[axis] * side < 0.0 {
        r1 = other;
    }
    // Turning from P towards r1 about P × S: the short way turns positively.
    normal.dot(&p.cross(&r1)) < 0.0
}

/// OpenSim's WrapCylinder of `radius` (> 0) about the z axis, `half_length` either side of
/// the origin, `p` and `s` in its frame.
pub fn wrap_opensim_cylinder(
    radius: f64,
    half_length: f64,
    quadrant: Quadrant,
    p: Vector3<f64>,
    s: Vector3<f64>,
) -> Engaged {
    let mut mandatory = false;
    let path = in_own_scale(radius, &p, &s, |k, p, s| {
        let e = cylinder_rule(radius / k, half_length / k, quadrant, p, s);
        mandatory = e.mandatory;
        e.path
    });
    Engaged { path, mandatory }
}

/// [`wrap_opensim_cylinder`] in whatever scale `radius` gives.
fn cylinder_rule(radius: f64, half_length: f64, quadrant: Quadrant, p: Vector3<f64>, s: Vector3<f64>) -> Engaged {
    let (p2, s2) = (p.xy(), s.xy());
    if is_inside(p2.norm(), radius) || is_inside(s2.norm(), radius) {
        return Engaged::straight(p, s, Status::Inside, true);
    }
    if p == s {
        // No segment to wrap (the rule below would send a zero-length segment round the
        // quadrant's side).
        return Engaged::straight(p, s, Status::Straight, false);
    }
    let cuts = segment_cuts_cylinder(radius, &p, &s);
    let (engages, mandatory) = match quadrant {
        Quadrant::All => (cuts, cuts),
        Quadrant::Half { axis, positive } => {
            if quadrant.holds(&p) || quadrant.holds(&s) {
                // The point of the line PS nearest the axis (OpenSim's near12).
                let d = s2 - p2;
                let t = if d.norm_squared() > 0.0 { -p2.dot(&d) / d.norm_squared() } else { 0.0 };
                let near = p + (s - p) * t;
                let crosses = quadrant.holds(&p) != quadrant.holds(&s) && (near[axis] >= 0.0) != positive;
                (cuts || crosses, cuts)
            } else {
                (true, false)
            }
        }
    };
    if !engages {
        return Engaged::straight(p, s, Status::Straight, false);
    }
    // Counter-clockwise about +z is Appendix D's positive radius.
    let ccw = match quadrant {
        Quadrant::All => shorter_way_is_ccw(radius, &p, &s),
        Quadrant::Half { .. } => cylinder_table_says_ccw(radius, quadrant, &p, &s),
    };
    let r = if ccw { radius } else { -radius };
    let Some(contacts) = cylinder_contacts(r, &p, &s) else {
        return Engaged::straight(p, s, Status::Inside, true);
    };
    // The finite length, by OpenSim's rule on its own approximate contacts: where both lie
    // beyond the ends, no wrap; else the exact path over the infinite cylinder, as OpenSim's.
    if opensim_contacts_beyond_ends(radius, half_length, quadrant, ccw, &p, &s) {
        return Engaged::straight(p, s, Status::Straight, segment_cuts_finite_cylinder(radius, half_length, &p, &s));
    }
    Engaged { path: contacts.path(&p, &s), mandatory }
}

/// Whether the two tangent points that OpenSim 4.6's WrapCylinder computes (its own
/// approximation of the contacts, which only decides the finite length here) both lie beyond
/// the cylinder's ends. OpenSim takes a tangent point on each end's cross-section, at the
/// height of P and of S (the pair the quadrant's table or, for `all`, the most nearly parallel
/// radii pick), then slides each along the axis into the plane through P, S and an apex on the
/// cylinder at the axis point nearest the segment's weighted midpoint, keeping a slide only
/// where it moves the point towards the other end's height.
fn opensim_contacts_beyond_ends(
    radius: f64,
    half_length: f64,
    quadrant: Quadrant,
    ccw: bool,
    p: &Vector3<f64>,
    s: &Vector3<f64>,
) -> bool {
    let unit = |v: Vector3<f64>| if v.norm() >= f64::EPSILON { v / v.norm() } else { Vector3::zeros() };
    let ((r1a, r1b), (r2a, r2b)) = (tangent_candidates(radius, p), tangent_candidates(radius, s));
    let (foot1, foot2) = (Vector3::new(0.0, 0.0, p.z), Vector3::new(0.0, 0.0, s.z));
    let (d1, d2) = (p.xy().norm(), s.xy().norm());
    let (mut r1, mut r2, far) = match quadrant {
        Quadrant::All => {
            let radial = |r: &Vector3<f64>, foot: &Vector3<f64>| unit(r - foot);
            let (a1, b1, a2, b2) =
                (radial(&r1a, &foot1), radial(&r1b, &foot1), radial(&r2a, &foot2), radial(&r2b, &foot2));
            let (aa, ab, ba, bb) = (a1.dot(&a2), a1.dot(&b2), b1.dot(&a2), b1.dot(&b2));
            let pair = if aa > ab && aa > ba && aa > bb {
                (r1a, r2a)
            } else if ab > ba && ab > bb {
                (r1a, r2b)
            } else if ba > bb {
                (r1b, r2a)
            } else {
                (r1b, r2b)
            };
            (pair.0, pair.1, false)
        }
        Quadrant::Half { .. } => {
            let alpha_larger = radial_angle(&r1a, &r2b) > radial_angle(&r1b, &r2a);
            match ccw {
                true => (r1a, r2b, alpha_larger),
                false => (r1b, r2a, !alpha_larger),
            }
        }
    };
    // The apex: on the cylinder at the axis point nearest the weighted midpoint, on its side
    // (the far side where the table says so).
    let mid = p + (s - p) * (d1 / (d1 + d2));
    let axis_point = Vector3::new(0.0, 0.0, mid.z);
    let normal = unit(unit(p - axis_point).cross(&unit(s - axis_point)));
    let v1 = unit(Vector3::z().cross(&normal));
    let (a1, a2) = (axis_point + v1 * radius, axis_point - v1 * radius);
    let near_a1 = (mid - a1).norm_squared() < (mid - a2).norm_squared();
    let apex = if near_a1 != far { a1 } else { a2 };
    let normal = unit(unit(p - apex).cross(&unit(s - apex)));
    let offset = -p.dot(&normal);
    // OpenSim intersects the plane with a 20 m segment along the axis centred on r, and
    // gives up where the segment's rate across the plane is below 1e-5 (|n_z| < 5e-7); here
    // the whole line, the same for every path shorter than 5 m (a slide of more than 10 m
    // could not bring r nearer the other end's height), and in any scale.
    let onto_plane =
        |r: &Vector3<f64>| (normal.z.abs() >= 5e-7).then(|| r + Vector3::z() * ((-offset - normal.dot(r)) / normal.z));
    // OpenSim tests the slide with the other end's axis point as a line's direction: the
    // slid height must lie nearer the other end's, and never where that end is at height 0.
    let towards = |slid: f64, own: f64, other: f64| other != 0.0 && (slid - other).abs() < (own - other).abs();
    if let Some(r) = onto_plane(&r1) {
        if towards(r.z, p.z, s.z) {
            r1 = r;
        }
    }
    if let Some(r) = onto_plane(&r2) {
        if towards(r.z, s.z, p.z) {
            r2 = r;
        }
    }
    r1.z.abs() > half_length && r2.z.abs() > half_length
}

/// The two tangent points from `x` on the cross-section at its height: a counter-clockwise of
/// it about +z, b clockwise.
fn tangent_candidates(radius: f64, x: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let (v, d) = (x.xy() / x.xy().norm(), x.xy().norm());
    let foot = v * (radius * radius / d);
    let side = Vector2::new(-v.y, v.x) * (radius * radius - radius.powi(4) / (d * d)).max(0.0).sqrt();
    let lift = |w: Vector2<f64>| Vector3::new(w.x, w.y, x.z);
    (lift(foot + side), lift(foot - side))
}

/// The angle between the radii to two points, seen along the axis.
fn radial_angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let (a, b) = (a.xy(), b.xy());
    (a.dot(&b) / (a.norm() * b.norm())).clamp(-1.0, 1.0).acos()
}

/// Whether the shorter of the two ways round the cylinder's cross-section is counter-clockwise:
/// the tangent lengths are the same both ways, so the smaller swept angle is the shorter path.
fn shorter_way_is_ccw(radius: f64, p: &Vector3<f64>, s: &Vector3<f64>) -> bool {
    match (cylinder_contacts(radius, p, s), cylinder_contacts(-radius, p, s)) {
        (Some(ccw), Some(cw)) => ccw.swept <= cw.swept,
        _ => true,
    }
}

/// OpenSim's table for a cylinder with a quadrant. Each end has two tangent points on the
/// cross-section, a counter-clockwise of it and b clockwise; the pair (a from P, b to S) turns
/// counter-clockwise, (b from P, a to S) clockwise. The table picks the pair by which of the
/// four points lie on the quadrant's side, and where none does, the pair whose radii make the
/// larger angle.
fn cylinder_table_says_ccw(radius: f64, quadrant: Quadrant, p: &Vector3<f64>, s: &Vector3<f64>) -> bool {
    let ((r1a, r1b), (r2a, r2b)) = (tangent_candidates(radius, p), tangent_candidates(radius, s));
    let on = |r: &Vector3<f64>| quadrant.holds(r);
    let alpha_larger = radial_angle(&r1a, &r2b) > radial_angle(&r1b, &r2a);
    match (on(&r1a), on(&r1b)) {
        (true, true) => !on(&r2a),
        (true, false) => true,
        (false, true) => false,
        (false, false) if on(&r2a) => false,
        (false, false) if on(&r2b) => true,
        (false, false) => alpha_larger,
    }
}

/// Whether the segment from `p` to `s` passes through the solid cylinder of `radius` about the
/// z axis between z = ±`half_length`.
fn segment_cuts_finite_cylinder(radius: f64, half_length: f64, p: &Vector3<f64>, s: &Vector3<f64>) -> bool {
    // The part of the segment inside the slab |z| ≤ half_length, as parameters in [0, 1].
    let dz = s.z - p.z;
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    if dz == 0.0 {
        if p.z.abs() > half_length {
            return false;
        }
    } else {
        let (a, b) = ((-half_length - p.z) / dz, (half_length - p.z) / dz);
        lo = lo.max(a.min(b));
        hi = hi.min(a.max(b));
        if lo > hi {
            return false;
        }
    }
    let (a, b) = (p + (s - p) * lo, p + (s - p) * hi);
    segment_cuts_cylinder(radius, &a, &b)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// OpenSim 4.6's answers (its WrapCylinder on ground, R = 0.02, length 0.1, a path of two
    /// points, run on these very points): the numbers are OpenSim's lengths, written down.
    #[test]
    fn finite_length_as_opensim_decides_it() {
        let straight = |e: &Engaged| e.path.status == Status::Straight;
        let at = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
        // The segment crosses the axis line at z = 0.07, beyond the end: OpenSim 0.2 straight.
        let e = wrap_opensim_cylinder(0.02, 0.05, Quadrant::All, at(-0.1, 0.01, 0.07), at(0.1, 0.01, 0.07));
        assert!(straight(&e));
        // Crossing at z = 0.055 with OpenSim's first contact inside the length: it wraps,
        // OpenSim 0.129316 (its helix; the exact one is not longer).
        let e = wrap_opensim_cylinder(0.02, 0.05, Quadrant::All, at(-0.03, 0.005, 0.0), at(0.03, 0.005, 0.11));
        assert_eq!(e.path.status, Status::Wrapped);
        assert!(e.path.length <= 0.129316 + 1e-6 && e.path.length > 0.1253, "{}", e.path.length);
        // tests/data/opensim/legacy.osim, flexor_over_radius at pose 2 (radius_cyl, R = 0.012,
        // length 0.1, +y): the exact contacts lie on the cylinder, OpenSim's both beyond its
        // ends, and OpenSim's path is straight, 0.290259.
        let (p, s) = (at(-0.02011623, -0.00126912, -0.11592371), at(0.00445819, -0.02117139, 0.1726071));
        let e = wrap_opensim_cylinder(0.012, 0.05, Quadrant::parse("+y").unwrap(), p, s);
        assert!(straight(&e));
    }

    #[test]
    fn quadrants_read_as_opensim_writes_them() {
        assert_eq!(Quadrant::parse("all"), Some(Quadrant::All));
        assert_eq!(Quadrant::parse("-x"), Some(Quadrant::Half { axis: 0, positive: false }));
        assert_eq!(Quadrant::parse("y"), Some(Quadrant::Half { axis: 1, positive: true }));
        assert_eq!(Quadrant::parse("+Z"), Some(Quadrant::Half { axis: 2, positive: true }));
        assert_eq!(Quadrant::parse("w"), None);
        for q in ["all", "-x", "+x", "-y", "+y", "-z", "+z"] {
            assert_eq!(Quadrant::parse(q).unwrap().as_str(), q);
        }
    }
}

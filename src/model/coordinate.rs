//! Coordinates: the numbers a pose gives, their kinds and units, the couplers that tie one to
//! another, and the grid axes a sweep steps them through.

use super::{Function, Units};

/// A coordinate that follows others: `dependent` = Σ fᵢ(qᵢ) over its terms at every pose
/// (OpenSim's CoordinateCouplerConstraint has one term; several make it linear, polynomial or
/// tabulated in several coordinates, each term a function of one). A pose's value of the
/// dependent coordinate is replaced by it, and a moment arm about an independent coordinate is
/// taken along the coupling, as OpenSim's is (about the dependent one too, where it follows a
/// single coordinate).
#[derive(Clone, Debug, PartialEq)]
pub struct Coupler {
    /// Its name.
    pub name: String,
    /// The coordinate set (index into [`Model::coordinates`]).
    pub dependent: usize,
    /// The coordinates it follows, each with its function.
    pub terms: Vec<(usize, Function)>,
}

impl Coupler {
    /// The dependent coordinate's value at pose `q`.
    pub fn value(&self, q: &[f64]) -> f64 {
        self.terms.iter().map(|(c, f)| f.value(q[*c])).sum()
    }

    /// Whether it follows coordinate `c`.
    pub fn follows(&self, c: usize) -> bool {
        self.terms.iter().any(|(i, _)| *i == c)
    }

    /// The coordinate that moves along with `c` through this coupler: the dependent one for an
    /// independent `c`; the independent one for the dependent `c` of a single term (of several,
    /// none: there is no one rate to move them at).
    pub fn partner(&self, c: usize) -> Option<usize> {
        match self.terms.as_slice() {
            _ if self.follows(c) => Some(self.dependent),
            [(i, _)] if self.dependent == c => Some(*i),
            _ => None,
        }
    }
}

/// A named joint coordinate (radians inside the model).
#[derive(Clone, Debug)]
pub struct Coordinate {
    /// Unique name.
    pub name: String,
    /// Its value when nothing else is said.
    pub default: f64,
    /// Lower end of its range.
    pub min: f64,
    /// Upper end of its range.
    pub max: f64,
    /// The body whose joint it drives.
    pub body: usize,
    /// An angle or a length.
    pub kind: CoordinateKind,
    /// OpenSim's `clamped`: the range is a hard limit in a simulation (kept, written in
    /// summary.json, never applied to a given pose: poses outside any range are warned of).
    pub clamped: bool,
    /// OpenSim's `locked`: held at its default whatever a pose gives.
    pub locked: bool,
}

/// What a coordinate measures: an angle (radians inside a model, degrees in files), a length
/// (the model's unit everywhere), or a number that drives its joint through functions only
/// (OpenSim's coupled coordinate: the same number everywhere, never converted).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CoordinateKind {
    /// An angle.
    Rotational,
    /// A length.
    Translational,
    /// A number that no axis takes as an angle or length of its own.
    Coupled,
}

impl CoordinateKind {
    /// Factor from a value in files (degrees, or the model's unit) to one inside a model.
    pub fn from_file_factor(self) -> f64 {
        match self {
            CoordinateKind::Rotational => std::f64::consts::PI / 180.0,
            CoordinateKind::Translational | CoordinateKind::Coupled => 1.0,
        }
    }

    /// The name in files: `rotational`, `translational`, `coupled`.
    pub fn as_str(self) -> &'static str {
        match self {
            CoordinateKind::Rotational => "rotational",
            CoordinateKind::Translational => "translational",
            CoordinateKind::Coupled => "coupled",
        }
    }
}

impl Coordinate {
    /// A value as files give it (degrees for an angle) inside the model (radians).
    pub fn from_file(&self, v: f64) -> f64 {
        match self.kind {
            CoordinateKind::Rotational => v.to_radians(),
            CoordinateKind::Translational | CoordinateKind::Coupled => v,
        }
    }

    /// A value inside the model as files give it: degrees for an angle, rounded to 1e-9
    /// degree so that a grid's 120 comes back as 120; a length or a coupled number as it is.
    pub fn to_file(&self, v: f64) -> f64 {
        match self.kind {
            CoordinateKind::Rotational => (v.to_degrees() * 1e9).round() / 1e9,
            CoordinateKind::Translational | CoordinateKind::Coupled => v,
        }
    }

    /// The unit of its values in files: `deg`, the model's length unit, or `1` for a coupled
    /// coordinate.
    pub fn file_unit(&self, units: Units) -> &'static str {
        match self.kind {
            CoordinateKind::Rotational => "deg",
            CoordinateKind::Translational => units.as_str(),
            CoordinateKind::Coupled => "1",
        }
    }
}

/// Degrees to radians, as `f64::to_radians` multiplies.
const DEGREE: f64 = std::f64::consts::PI / 180.0;

/// One axis of a grid sweep: a coordinate and its evenly spaced values, each computed when it
/// is asked for, so that a grid of 10^8 poses holds no list of them.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct GridAxis {
    /// Index into [`Model::coordinates`].
    pub coordinate: usize,
    /// Value k is (start + span·k / divisor)·scale, start and span as files give them
    /// (degrees for an angle).
    start: f64,
    span: f64,
    divisor: f64,
    count: usize,
    /// From the file's unit to the model's ([`CoordinateKind::from_file_factor`]).
    scale: f64,
}

impl GridAxis {
    /// `count` values from `start` in steps of `step` (degrees; a negative step goes down).
    pub fn stepped(coordinate: usize, start: f64, step: f64, count: usize) -> GridAxis {
        GridAxis { coordinate, start, span: step, divisor: 1.0, count, scale: DEGREE }
    }

    /// `count` values from `start` to `stop`, both included (degrees); `start` alone when
    /// `count` is 1.
    pub fn spanning(coordinate: usize, start: f64, stop: f64, count: usize) -> GridAxis {
        // One value: start itself (start + (−0.0) is start, −0.0 included).
        let (span, divisor) = if count > 1 { (stop - start, (count - 1) as f64) } else { (-0.0, 1.0) };
        GridAxis { coordinate, start, span, divisor, count, scale: DEGREE }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether it has no value.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The same axis over a coordinate of `kind` (an angle, in degrees, unless said).
    pub fn of_kind(mut self, kind: CoordinateKind) -> GridAxis {
        self.scale = kind.from_file_factor();
        self
    }

    /// Value `k` (radians for an angle).
    pub fn value(&self, k: usize) -> f64 {
        (self.start + self.span * k as f64 / self.divisor) * self.scale
    }

    /// Every value in order (radians).
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.count).map(|k| self.value(k))
    }

    /// The smallest and largest value (radians); the values are monotonic.
    pub fn range(&self) -> (f64, f64) {
        let (a, b) = (self.value(0), self.value(self.count.saturating_sub(1)));
        (a.min(b), a.max(b))
    }
}

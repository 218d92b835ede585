//! The muscles of a model file: attachments, line count and t map, the path of via points and
//! obstacles, and the lift-off of attachment points from an ellipsoid.

use super::raw::{RawAttachment, RawLiftOff, RawMoving, RawMovingAxis, RawMuscle, RawPathElement, RawWrap};
use super::{v3, Builder};
use crate::error::Result;
use crate::model::{
    Attachment, Body, Coordinate, LiftOff, MovingAxis, MovingPoint, Muscle, Obstacle, ObstacleShape, PathElement,
    PathWrap,
};

impl Builder<'_> {
    /// The muscles, on the bodies, coordinates and obstacles named.
    pub(super) fn muscles(
        &self,
        raw: &[RawMuscle],
        bodies: &[Body],
        coordinates: &[Coordinate],
        obstacles: &[Obstacle],
    ) -> Result<Vec<Muscle>> {
        let mut muscles: Vec<Muscle> = Vec::new();
        for m in raw {
            let table = format!("muscle \"{}\"", m.name);
            if muscles.iter().any(|x| x.name == m.name) {
                return Err(self.err(&table, "name", "a muscle of this name is already defined"));
            }
            let origin = self.attachment(&table, "origin", &m.origin, bodies, coordinates)?;
            let insertion = self.attachment(&table, "insertion", &m.insertion, bodies, coordinates)?;
            let lines = m.lines.unwrap_or(1);
            if lines == 0 {
                return Err(self.err(&table, "lines", "0: a muscle needs at least one line"));
            }
            if lines > super::MAX_LINES {
                return Err(self.err(&table, "lines", format!("{lines}: a muscle takes at most {}", super::MAX_LINES)));
            }
            let t_map = m.t_map.clone().unwrap_or_else(|| vec![0.0, 1.0]);
            if t_map.is_empty() {
                return Err(self.err(&table, "t_map", "an empty polynomial: give at least one coefficient"));
            }
            self.finite(&table, "t_map", &t_map)?;
            let path = self.path(&table, &m.path, bodies, coordinates, obstacles)?;
            let lift_off = match &m.lift_off {
                None => None,
                Some(l) => Some(self.lift_off(&table, l, &origin, &insertion, obstacles)?),
            };
            let flag = m.flag.clone();
            let wraps = self.wraps(&table, &m.wraps, &path, obstacles)?;
            muscles.push(Muscle { name: m.name.clone(), origin, insertion, lines, t_map, path, flag, lift_off, wraps });
        }
        Ok(muscles)
    }

    /// A muscle's OpenSim wraps: each an obstacle and a range of its points, 1-based as
    /// OpenSim counts them (origin 1, insertion last; −1 or absent: the first or last point).
    /// A muscle with wraps has no obstacle in its path: the wraps find their own segments.
    fn wraps(
        &self,
        table: &str,
        raw: &[RawWrap],
        path: &[PathElement],
        obstacles: &[Obstacle],
    ) -> Result<Vec<PathWrap>> {
        if raw.is_empty() {
            return Ok(Vec::new());
        }
        if path.iter().any(|e| matches!(e, PathElement::Obstacle(_))) {
            return Err(self.err(table, "wraps", "a muscle takes obstacles in its path or wraps, not both"));
        }
        let n = path.len() + 2;
        raw.iter()
            .enumerate()
            .map(|(k, w)| {
                let field = format!("wraps[{k}]");
                let obstacle = self.obstacle(obstacles, table, &format!("{field}.obstacle"), &w.obstacle)?;
                if matches!(obstacles[obstacle].shape, ObstacleShape::DoubleCylinder { .. }) {
                    return Err(self.err(table, &field, "a double cylinder wraps between points of its path only"));
                }
                let [from, to] = w.range.unwrap_or([-1, -1]);
                let index = |v: i64, last: bool| -> Result<usize> {
                    match v {
                        v if v < 1 => Ok(if last { n - 1 } else { 0 }),
                        v if v as usize <= n => Ok(v as usize - 1),
                        v => Err(self.err(table, &format!("{field}.range"), format!("{v}: the path has {n} points"))),
                    }
                };
                let range = (index(from, false)?, index(to, true)?);
                if range.0 >= range.1 {
                    return Err(self.err(
                        table,
                        &format!("{field}.range"),
                        format!("[{from}, {to}]: no segment lies between these points"),
                    ));
                }
                Ok(PathWrap { obstacle, range })
            })
            .collect()
    }

    /// A moving point's three coordinates and functions.
    fn moving(&self, table: &str, field: &str, raw: &RawMoving, coordinates: &[Coordinate]) -> Result<MovingPoint> {
        let axis = |key: &str, a: &RawMovingAxis| -> Result<MovingAxis> {
            let field = format!("{field}.{key}");
            let coordinate = self.coordinate(coordinates, table, &format!("{field}.coordinate"), &a.coordinate)?;
            let c = &coordinates[coordinate];
            let function = self.function(table, &format!("{field}.function"), &a.function)?;
            Ok(MovingAxis { coordinate, range: (c.min, c.max), function })
        };
        Ok(MovingPoint { axes: [axis("x", &raw.x)?, axis("y", &raw.y)?, axis("z", &raw.z)?] })
    }

    /// A muscle's path: via points (conditional ones with their coordinate's range) and
    /// obstacles, never two obstacles in a row.
    fn path(
        &self,
        table: &str,
        raw: &[RawPathElement],
        bodies: &[Body],
        coordinates: &[Coordinate],
        obstacles: &[Obstacle],
    ) -> Result<Vec<PathElement>> {
        let mut path = Vec::new();
        let mut last_was_obstacle = false;
        for (k, e) in raw.iter().enumerate() {
            let field = format!("path[{k}]");
            match (e.via, &e.obstacle) {
                (None, None) if e.moving.is_some() => {
                    if e.coordinate.is_some() {
                        return Err(self.err(table, &field, "a moving point is on the path at every pose"));
                    }
                    let name = e.body.as_deref().ok_or_else(|| {
                        self.err(table, &format!("{field}.body"), "missing: a moving point needs its body")
                    })?;
                    let body = self.body(bodies, table, &format!("{field}.body"), name)?;
                    let raw = e.moving.as_ref().unwrap_or_else(|| unreachable!("matched"));
                    let moving = self.moving(table, &format!("{field}.moving"), raw, coordinates)?;
                    let point = moving.at(&vec![0.0; coordinates.len()]);
                    path.push(PathElement::Via { body, point, condition: None, moving: Some(Box::new(moving)) });
                    last_was_obstacle = false;
                }
                (Some(via), None) => {
                    if e.moving.is_some() {
                        return Err(self.err(table, &field, "give a moving point's place by its functions, not via"));
                    }
                    self.finite(table, &format!("{field}.via"), &via)?;
                    let name = e.body.as_deref().ok_or_else(|| {
                        self.err(table, &format!("{field}.body"), "missing: a via point needs its body")
                    })?;
                    let body = self.body(bodies, table, &format!("{field}.body"), name)?;
                    let condition = match (&e.coordinate, e.min, e.max) {
                        (None, None, None) => None,
                        (Some(c), Some(min), Some(max)) => {
                            if min > max {
                                return Err(self.err(
                                    table,
                                    &format!("{field}.min"),
                                    format!("min {min} is greater than max {max}"),
                                ));
                            }
                            let c = self.coordinate(coordinates, table, &format!("{field}.coordinate"), c)?;
                            let f = self.factor(coordinates[c].kind);
                            Some((c, min * f, max * f))
                        }
                        _ => {
                            return Err(self.err(
                                table,
                                &field,
                                "a conditional via point needs coordinate, min and max",
                            ))
                        }
                    };
                    path.push(PathElement::Via { body, point: v3(via), condition, moving: None });
                    last_was_obstacle = false;
                }
                (None, Some(name)) => {
                    if last_was_obstacle {
                        return Err(self.err(table, &field, "two obstacles in a row need a via point between them"));
                    }
                    path.push(PathElement::Obstacle(self.obstacle(
                        obstacles,
                        table,
                        &format!("{field}.obstacle"),
                        name,
                    )?));
                    last_was_obstacle = true;
                }
                _ => {
                    return Err(self.err(
                        table,
                        &field,
                        "each path element is either { via, body }, { moving, body } or { obstacle }",
                    ))
                }
            }
        }
        Ok(path)
    }

    /// A muscle's lift-off: an ellipsoid on the origin's or the insertion's body, and a
    /// clearance of at least 0.
    fn lift_off(
        &self,
        table: &str,
        l: &RawLiftOff,
        origin: &Attachment,
        insertion: &Attachment,
        obstacles: &[Obstacle],
    ) -> Result<LiftOff> {
        let o = self.obstacle(obstacles, table, "lift_off.obstacle", &l.obstacle)?;
        if !matches!(obstacles[o].shape, ObstacleShape::Ellipsoid { .. }) {
            return Err(self.err(
                table,
                "lift_off.obstacle",
                format!("\"{}\" is a {}: only an ellipsoid's surface is lifted off", l.obstacle, obstacles[o].kind()),
            ));
        }
        if !(l.clearance.is_finite() && l.clearance >= 0.0) {
            return Err(self.err(
                table,
                "lift_off.clearance",
                format!("{}: must be a finite number >= 0", l.clearance),
            ));
        }
        if origin.body() != obstacles[o].body && insertion.body() != obstacles[o].body {
            return Err(self.err(
                table,
                "lift_off.obstacle",
                format!(
                    "\"{}\" is on neither the origin's nor the insertion's body: there is nothing to lift",
                    l.obstacle
                ),
            ));
        }
        Ok(LiftOff { obstacle: o, clearance: l.clearance })
    }

    fn attachment(
        &self,
        table: &str,
        field: &str,
        a: &RawAttachment,
        bodies: &[Body],
        coordinates: &[Coordinate],
    ) -> Result<Attachment> {
        let b = self.body(bodies, table, &format!("{field}.body"), &a.body)?;
        if let Some(m) = &a.moving {
            if a.point.is_some() || a.plane.is_some() || a.line.is_some() {
                return Err(self.err(table, field, "give exactly one of point, plane, line or moving"));
            }
            return Ok(Attachment::Moving {
                body: b,
                moving: Box::new(self.moving(table, &format!("{field}.moving"), m, coordinates)?),
            });
        }
        match (a.point, &a.plane, &a.line) {
            (Some(p), None, None) => {
                self.finite(table, &format!("{field}.point"), &p)?;
                Ok(Attachment::Point { body: b, point: v3(p) })
            }
            (None, Some(pl), None) => {
                self.finite(table, &format!("{field}.plane"), &[pl.centroid, pl.normal].concat())?;
                Ok(Attachment::Plane { body: b, centroid: v3(pl.centroid), normal: v3(pl.normal) })
            }
            (None, None, Some(l)) => {
                for (axis, c) in [("x", &l.x), ("y", &l.y), ("z", &l.z)] {
                    if c.is_empty() {
                        return Err(self.err(
                            table,
                            &format!("{field}.line.{axis}"),
                            "an attachment polynomial with no coefficients",
                        ));
                    }
                    self.finite(table, &format!("{field}.line.{axis}"), c)?;
                }
                Ok(Attachment::Line { body: b, coefficients: [l.x.clone(), l.y.clone(), l.z.clone()] })
            }
            _ => Err(self.err(table, field, "give exactly one of point, plane, line or moving")),
        }
    }
}

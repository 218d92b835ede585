//! The `[rhythm]` table: a shoulder rhythm ([`crate::model::rhythm`]), its driver
//! coordinates added to the model's, each bone's anatomical axes from its landmarks.

use nalgebra::{Matrix3, Vector3};

use super::raw::RawRhythm;
use super::{v3, Builder};
use crate::error::Result;
use crate::model::rhythm::{Bones, Contact, Keep, Rhythm};
use crate::model::{Coordinate, CoordinateKind, Joint, LineElement, Model, ObstacleShape};

impl Builder<'_> {
    /// The rhythm of `raw`, its drivers appended to `model.coordinates`.
    pub(super) fn rhythm(&self, raw: &RawRhythm, model: &mut Model) -> Result<Rhythm> {
        let table = format!("rhythm \"{}\"", raw.name);
        if raw.kind != "de_groot_brand_2001" {
            return Err(self.err(
                &table,
                "type",
                format!("\"{}\": the one rhythm is \"de_groot_brand_2001\"", raw.kind),
            ));
        }
        let body = |field: &str, name: &str| self.body(&model.bodies, &table, field, name);
        let bodies = Bones {
            thorax: body("thorax", &raw.thorax)?,
            clavicle: body("clavicle.body", &raw.clavicle.body)?,
            scapula: body("scapula.body", &raw.scapula.body)?,
            humerus: body("humerus.body", &raw.humerus.body)?,
        };
        let chain = [
            ("clavicle.body", bodies.clavicle, bodies.thorax),
            ("scapula.body", bodies.scapula, bodies.clavicle),
            ("humerus.body", bodies.humerus, bodies.scapula),
        ];
        let mut driven = [0; 9];
        for (k, (field, b, parent)) in chain.into_iter().enumerate() {
            let name = &model.bodies[b].name;
            if model.bodies[b].parent != Some(parent) {
                let want = &model.bodies[parent].name;
                return Err(self.err(&table, field, format!("\"{name}\" must be a child of \"{want}\"")));
            }
            let Joint::Ball { coordinates, .. } = &model.bodies[b].joint else {
                return Err(self.err(&table, field, format!("\"{name}\" needs a ball joint (three rotations)")));
            };
            driven[3 * k..3 * k + 3].copy_from_slice(coordinates);
        }
        if raw.drivers.len() != 3 {
            let n = raw.drivers.len();
            return Err(self.err(
                &table,
                "drivers",
                format!("{n} given: the humerus's plane of elevation, elevation and axial rotation"),
            ));
        }
        let mut drivers = [0; 3];
        for (k, c) in raw.drivers.iter().enumerate() {
            let field = format!("drivers[{k}]");
            self.finite(&table, &field, &[c.default, c.min, c.max])?;
            if c.kind.as_deref().is_some_and(|k| k != "rotational") || c.clamped || c.locked {
                return Err(self.err(&table, &field, "a driver is an angle, neither clamped nor locked"));
            }
            if c.min > c.max {
                return Err(self.err(&table, &field, format!("min {} is greater than max {}", c.min, c.max)));
            }
            if model.coordinate(&c.name).is_some() {
                return Err(self.err(
                    &table,
                    &field,
                    format!("\"{}\": a coordinate of this name is already defined", c.name),
                ));
            }
            drivers[k] = model.coordinates.len();
            model.coordinates.push(Coordinate {
                name: c.name.clone(),
                default: c.default * self.angle,
                min: c.min * self.angle,
                max: c.max * self.angle,
                body: bodies.thorax,
                kind: CoordinateKind::Rotational,
                clamped: false,
                locked: false,
            });
        }
        let point = |field: &str, p: [f64; 3]| -> Result<Vector3<f64>> {
            self.finite(&table, field, &p)?;
            Ok(v3(p))
        };
        let axes = |field: &str, x: Vector3<f64>, z: Vector3<f64>| -> Result<Matrix3<f64>> {
            let (x, z) = (x.normalize(), z.normalize());
            let y = z.cross(&x);
            let spans = y.norm() > 1e-6 && x.iter().chain(z.iter()).all(|v| v.is_finite());
            if !spans {
                return Err(self.err(&table, field, "its landmarks do not span a frame (coincident or collinear)"));
            }
            let y = y.normalize();
            Ok(Matrix3::from_columns(&[y.cross(&z), y, z]))
        };
        // The thorax's frame as it is: x right, y up, z dorsal.
        let thorax = Matrix3::identity();
        let (sc, ac) =
            (point("clavicle.medial", raw.clavicle.medial)?, point("clavicle.lateral", raw.clavicle.lateral)?);
        // Clavicle: x from SC to AC, z perpendicular to it and to the thorax's vertical, dorsal
        // (its axial rotation is 0 at rest by this choice; the rhythm computes it).
        let x = ac - sc;
        let clavicle = axes("clavicle", x, x.cross(&Vector3::y()))?;
        // Scapula: x from TS to AA, z perpendicular to the plane of TS, AI, AA, dorsal.
        let (ts, ai, aa) = (
            point("scapula.ts", raw.scapula.ts)?,
            point("scapula.ai", raw.scapula.ai)?,
            point("scapula.aa", raw.scapula.aa)?,
        );
        let scapula = axes("scapula", aa - ts, (ai - ts).cross(&(aa - ts)))?;
        // Humerus: y from the epicondyles' midpoint to the head, x along EM → EL (lateral)
        // made perpendicular to y, z = x × y.
        let (gh, em, el) = (
            point("humerus.head", raw.humerus.head)?,
            point("humerus.em", raw.humerus.em)?,
            point("humerus.el", raw.humerus.el)?,
        );
        let y = (gh - (em + el) / 2.0).normalize();
        let lateral = el - em;
        let x = lateral - y * y.dot(&lateral);
        let humerus = axes("humerus", x, x.cross(&y))?;
        let keep = self.keep(&table, &raw.clavicle_axial_rotation.keep_length, model, &bodies)?;
        let contact = match &raw.contact {
            None => None,
            Some(c) => {
                let o = self.obstacle(&model.obstacles, &table, "contact.ellipsoid", &c.ellipsoid)?;
                let obstacle = &model.obstacles[o];
                let ObstacleShape::Ellipsoid { radii, frame } = &obstacle.shape else {
                    return Err(self.err(
                        &table,
                        "contact.ellipsoid",
                        format!("\"{}\" is not an ellipsoid", c.ellipsoid),
                    ));
                };
                if obstacle.body != bodies.thorax {
                    return Err(self.err(
                        &table,
                        "contact.ellipsoid",
                        format!("\"{}\" is not on the thorax", c.ellipsoid),
                    ));
                }
                Some(Contact {
                    ellipsoid: c.ellipsoid.clone(),
                    centre: frame.origin,
                    axes: frame.axes,
                    radii: *radii,
                    points: [("TS".into(), ts), ("AI".into(), ai)],
                })
            }
        };
        let rest = match &raw.rest {
            None => None,
            Some(r) => {
                self.finite(&table, "rest", &[r.clavicle, r.scapula].concat())?;
                Some((r.clavicle, r.scapula))
            }
        };
        Ok(Rhythm {
            name: raw.name.clone(),
            drivers,
            bodies,
            driven,
            axes: [thorax, clavicle, scapula, humerus],
            rest,
            keep,
            contact,
            rest_cache: Default::default(),
        })
    }

    /// The line the clavicle's axial rotation keeps at its rest length: a muscle of one line
    /// from the clavicle to the scapula (either way round), fixed points at its ends.
    fn keep(&self, table: &str, name: &str, model: &Model, bones: &Bones) -> Result<Keep> {
        let field = "clavicle_axial_rotation.keep_length";
        let m = model
            .muscles
            .iter()
            .position(|m| m.name == name)
            .ok_or_else(|| self.err(table, field, format!("unknown muscle \"{name}\"")))?;
        let lines = model.lines();
        let line = lines.iter().find(|l| l.muscle == m).expect("every muscle has a line");
        let ends: Vec<_> = [line.elements.first(), line.elements.last()]
            .into_iter()
            .flatten()
            .filter_map(|e| match e {
                LineElement::Point(p) if p.condition.is_none() && p.moving.is_none() => Some((p.body, p.point)),
                _ => None,
            })
            .collect();
        let find = |b: usize| ends.iter().find(|(body, _)| *body == b).map(|(_, p)| *p);
        match (find(bones.clavicle), find(bones.scapula)) {
            (Some(on_clavicle), Some(on_scapula)) => Ok(Keep { name: name.to_string(), on_clavicle, on_scapula }),
            _ => Err(self.err(
                table,
                field,
                format!("\"{name}\" must run from the clavicle to the scapula, fixed at both ends"),
            )),
        }
    }
}

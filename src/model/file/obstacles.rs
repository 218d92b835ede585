//! The obstacles of a model file: each a sphere, cylinder, capped cylinder, ellipsoid or
//! double cylinder fixed on its body (or two), with its radius and frame checked.

use super::raw::{RawCylinder, RawObstacle};
use super::{v3, Builder};
use crate::error::Result;
use crate::frame::Frame;
use crate::model::{Body, Obstacle, ObstacleShape};
use crate::wrap::Quadrant;

impl Builder<'_> {
    /// The obstacles, on the bodies named.
    pub(super) fn obstacles(&self, raw: &[RawObstacle], bodies: &[Body]) -> Result<Vec<Obstacle>> {
        let mut obstacles = Vec::new();
        for o in raw {
            let table = format!("obstacle \"{}\"", o.name);
            if obstacles.iter().any(|x: &Obstacle| x.name == o.name) {
                return Err(self.err(&table, "name", "an obstacle of this name is already defined"));
            }
            let radius = |signed: bool| -> Result<f64> {
                let r = o.radius.ok_or_else(|| self.err(&table, "radius", "missing"))?;
                if !r.is_finite() || r == 0.0 || (!signed && r < 0.0) {
                    let need = if signed { "a finite, non-zero signed radius" } else { "a finite radius > 0" };
                    return Err(self.err(&table, "radius", format!("{r}: needs {need}")));
                }
                self.finite(&table, "radius", &[r])?;
                Ok(r)
            };
            let frame = || self.frame(&table, "frame", o.frame.as_ref());
            let own_body = || {
                self.body(bodies, &table, "body", o.body.as_deref().ok_or_else(|| self.err(&table, "body", "missing"))?)
            };
            let (b, shape) = match o.kind.as_str() {
                "sphere" => (own_body()?, ObstacleShape::Sphere { radius: radius(false)?, frame: frame()? }),
                "cylinder" => (own_body()?, ObstacleShape::Cylinder { radius: radius(true)?, frame: frame()? }),
                "capped_cylinder" => {
                    (own_body()?, ObstacleShape::CappedCylinder { radius: radius(true)?, frame: frame()? })
                }
                "ellipsoid" => {
                    let radii = o.radii.ok_or_else(|| self.err(&table, "radii", "missing"))?;
                    if radii.iter().any(|r| !r.is_finite() || *r <= 0.0) {
                        return Err(self.err(&table, "radii", format!("{radii:?}: semi-axes must be finite and > 0")));
                    }
                    self.finite(&table, "radii", &radii)?;
                    (own_body()?, ObstacleShape::Ellipsoid { radii: v3(radii), frame: frame()? })
                }
                "wrap_sphere" => {
                    if let Some(length) = o.length {
                        return Err(self.err(&table, "length", format!("{length}: a wrap_sphere has no length")));
                    }
                    let quadrant = self.quadrant(&table, o.quadrant.as_deref())?;
                    (own_body()?, ObstacleShape::WrapSphere { radius: radius(false)?, frame: frame()?, quadrant })
                }
                "wrap_cylinder" => {
                    let quadrant = self.quadrant(&table, o.quadrant.as_deref())?;
                    let length = o.length.ok_or_else(|| self.err(&table, "length", "missing"))?;
                    if !(length.is_finite() && length > 0.0) {
                        return Err(self.err(&table, "length", format!("{length}: needs a finite length > 0")));
                    }
                    self.finite(&table, "length", &[length])?;
                    (
                        own_body()?,
                        ObstacleShape::WrapCylinder { radius: radius(false)?, length, frame: frame()?, quadrant },
                    )
                }
                "double_cylinder" => {
                    let cyl = |key: &str, c: Option<&RawCylinder>| -> Result<(usize, f64, Frame)> {
                        let c = c.ok_or_else(|| self.err(&table, key, "missing: a double cylinder needs u and v"))?;
                        if !c.radius.is_finite() || c.radius == 0.0 {
                            return Err(self.err(
                                &table,
                                &format!("{key}.radius"),
                                format!("{}: needs a finite, non-zero signed radius", c.radius),
                            ));
                        }
                        self.finite(&table, &format!("{key}.radius"), &[c.radius])?;
                        Ok((
                            self.body(bodies, &table, &format!("{key}.body"), &c.body)?,
                            c.radius,
                            self.frame(&table, &format!("{key}.frame"), c.frame.as_ref())?,
                        ))
                    };
                    let (u_body, u_radius, u_frame) = cyl("u", o.u.as_ref())?;
                    let (v_body, v_radius, v_frame) = cyl("v", o.v.as_ref())?;
                    (u_body, ObstacleShape::DoubleCylinder { u_body, u_radius, u_frame, v_body, v_radius, v_frame })
                }
                other => {
                    return Err(self.err(
                        &table,
                        "type",
                        format!(
                            "\"{other}\" is not one of sphere, cylinder, double_cylinder, capped_cylinder, ellipsoid, \
                             wrap_sphere, wrap_cylinder"
                        ),
                    ))
                }
            };
            let opensim = matches!(shape, ObstacleShape::WrapSphere { .. } | ObstacleShape::WrapCylinder { .. });
            if !opensim && (o.quadrant.is_some() || o.length.is_some()) {
                return Err(self.err(
                    &table,
                    "quadrant",
                    "quadrant and length belong to wrap_sphere and wrap_cylinder",
                ));
            }
            obstacles.push(Obstacle { name: o.name.clone(), body: b, shape });
        }
        Ok(obstacles)
    }

    /// An OpenSim quadrant: `all` (the default), `+x`, `-x`, `+y`, `-y`, `+z`, `-z`.
    fn quadrant(&self, table: &str, raw: Option<&str>) -> Result<Quadrant> {
        let text = raw.unwrap_or("all");
        Quadrant::parse(text)
            .ok_or_else(|| self.err(table, "quadrant", format!("\"{text}\" is not one of all, +x, -x, +y, -y, +z, -z")))
    }
}

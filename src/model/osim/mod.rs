//! OpenSim models (.osim), 3.3 and 4.x documents (`<OpenSimDocument Version="30000"` to
//! `"40600"`), read into musclewrap's model file form ([`crate::model::file`]'s tables), so
//! that an .osim and the TOML `musclewrap import` writes from it build the same model.
//!
//! What is read: Ground, the bodies (mass ignored) and their offset frames; every joint type
//! OpenSim builds from a spatial transform, CustomJoint with its functions included; the
//! coordinates with their defaults, ranges and flags; the GeometryPath of every force that has
//! one, with its PathPoints, ConditionalPathPoints, MovingPathPoints and PathWraps; the wrap
//! objects on the bodies. `<defaults>` is skipped. Angles stay in radians (`angles = "rad"`),
//! lengths in the file's unit. How each element maps, and where OpenSim's own answer differs
//! from musclewrap's, is in docs/opensim.md.

mod bodies;
mod frames;
mod functions;
mod paths;
mod wraps;
mod xml;

use roxmltree::Document;

use super::file::raw::{OneOrMany, RawCoupler, RawHeader, RawModel, RawObstacle};
use super::Model;
use crate::error::{Error, Result};
use frames::Frames;
use xml::{child, Doc};

/// How to read a model.
#[derive(Clone, Copy, Debug, Default)]
pub struct Options {
    /// Leave out the wrap objects musclewrap cannot wrap (and drop them from the paths that
    /// name them, with a note each) instead of refusing the model.
    pub skip_unsupported: bool,
}

/// A model read from an .osim file.
#[derive(Clone, Debug)]
pub struct Import {
    /// The model as musclewrap's model file has it.
    pub raw: RawModel,
    /// What the user should know: elements left out, assumptions made.
    pub notes: Vec<String>,
    /// Where OpenSim's own answer would differ from musclewrap's, by design.
    pub differences: Vec<String>,
}

/// The OpenSim document versions read.
const VERSIONS: std::ops::RangeInclusive<u32> = 30000..=40600;

/// The state of one read.
struct Reader<'d, 'a, 'i> {
    doc: &'d Doc<'a>,
    options: Options,
    notes: Vec<String>,
    differences: Vec<String>,
    obstacles: Vec<RawObstacle>,
    _marker: std::marker::PhantomData<&'i ()>,
}

/// Reads the .osim text `text`; `file` names it in errors.
pub fn read_str(text: &str, file: &str, options: Options) -> Result<Import> {
    let xml = Document::parse(text).map_err(|e| {
        let pos = e.pos();
        Error::Osim {
            file: file.to_string(),
            line: pos.row,
            column: pos.col,
            element: "XML".into(),
            message: e.to_string(),
        }
    })?;
    let doc = Doc { xml: &xml, file };
    let root = xml.root_element();
    if root.tag_name().name() != "OpenSimDocument" {
        return Err(doc.err(root, "not an OpenSim model: the document's root is not <OpenSimDocument>"));
    }
    let version: u32 = root
        .attribute("Version")
        .and_then(|v| v.trim().parse().ok())
        .ok_or_else(|| doc.err(root, "no Version attribute (OpenSim writes e.g. Version=\"40000\")"))?;
    if !VERSIONS.contains(&version) {
        return Err(doc.err(root, format!("Version {version}: musclewrap reads OpenSim 3.3 to 4.6 (30000 to 40600)")));
    }
    let model = child(root, "Model").ok_or_else(|| doc.err(root, "no <Model> in the document"))?;
    let mut reader = Reader {
        doc: &doc,
        options,
        notes: Vec::new(),
        differences: Vec::new(),
        obstacles: Vec::new(),
        _marker: std::marker::PhantomData,
    };
    let units = reader.units(model)?;
    let ground_3x = (version < 40000).then(|| ground_body_3x(model)).flatten();
    let body = reader.bodies(model, ground_3x.as_deref())?;
    let wraps = reader.wraps(model, ground_3x.as_deref())?;
    let frames = (version >= 40000).then(|| Frames::new(model));
    let muscle = reader.paths(model, frames.as_ref(), ground_3x.as_deref(), &wraps)?;
    let coupler = reader.couplers(model)?;
    let raw = RawModel {
        model: RawHeader {
            name: model.attribute("name").unwrap_or("model").to_string(),
            units: Some(units.into()),
            angles: Some("rad".into()),
            description: format!("Read from the OpenSim model {file}"),
        },
        body,
        obstacle: reader.obstacles,
        muscle,
        sweep: None,
        coupler,
        rhythm: None,
    };
    Ok(Import { raw, notes: reader.notes, differences: reader.differences })
}

/// Reads the .osim file at `path` and builds its model.
pub fn load(path: &std::path::Path, options: Options) -> Result<(Model, Import)> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io { path: name.clone(), source })?;
    from_str(&text, &name, options)
}

/// [`load`] of a model's text; `file` names it in errors.
pub fn from_str(text: &str, file: &str, options: Options) -> Result<(Model, Import)> {
    let import = read_str(text, file, options)?;
    let model = super::file::build(import.raw.clone(), file)?;
    Ok((model, import))
}

/// A 3.x model's ground: the first body of its BodySet.
fn ground_body_3x(model: roxmltree::Node) -> Option<String> {
    child(model, "BodySet").into_iter().flat_map(xml::objects).next().map(|b| xml::name(b).to_string())
}

impl Reader<'_, '_, '_> {
    /// The CoordinateCouplerConstraints of the ConstraintSet; any other constraint is noted
    /// and left out (musclewrap evaluates the poses it is given; it assembles nothing).
    fn couplers(&mut self, model: roxmltree::Node) -> Result<Vec<RawCoupler>> {
        let mut out = Vec::new();
        for c in child(model, "ConstraintSet").into_iter().flat_map(xml::objects) {
            // 4.x says isEnforced, 3.x isDisabled.
            let enforced = self.doc.flag(c, "isEnforced", true)? && !self.doc.flag(c, "isDisabled", false)?;
            if !enforced {
                self.notes.push(format!("constraint {}: not enforced in the file, left out", xml::name(c)));
                continue;
            }
            if c.tag_name().name() != "CoordinateCouplerConstraint" {
                self.notes.push(format!(
                    "constraint {} ({}): left out; the poses are taken as they are given",
                    xml::name(c),
                    c.tag_name().name()
                ));
                continue;
            }
            let names: Vec<&str> = self.doc.required(c, "independent_coordinate_names")?.split_whitespace().collect();
            let [independent] = names[..] else {
                return Err(self.doc.err(c, format!("{} independent coordinates: only one is supported", names.len())));
            };
            let dependent = self.doc.required(c, "dependent_coordinate_name")?;
            let f = functions::property(c, "coupled_coordinates_function")
                .ok_or_else(|| self.doc.err(c, "missing its coupled_coordinates_function"))?;
            out.push(RawCoupler {
                name: xml::name(c).to_string(),
                dependent: dependent.to_string(),
                independent: OneOrMany::One(independent.to_string()),
                function: OneOrMany::One(self.doc.function(f)?),
            });
        }
        Ok(out)
    }

    /// The model's length unit (`<length_units>`, metres when absent).
    fn units(&self, model: roxmltree::Node) -> Result<&'static str> {
        match self.doc.text(model, "length_units").map(str::to_ascii_lowercase).as_deref() {
            None | Some("meters") | Some("metres") | Some("m") => Ok("m"),
            Some("centimeters") | Some("centimetres") | Some("cm") => Ok("cm"),
            Some("millimeters") | Some("millimetres") | Some("mm") => Ok("mm"),
            Some(other) => Err(self
                .doc
                .err(model, format!("length_units \"{other}\": expected meters, centimeters or millimeters"))),
        }
    }
}

//! OpenSim motion files (.mot, .sto), as inverse kinematics writes them: a header through
//! `endheader` (with `inDegrees=yes|no`), a line of column labels, then one row a time step.
//! Columns are matched to the model's coordinates by exact name, then by a 4.x state path
//! (`/jointset/J/C/value`), then by name ignoring case and underscores (DAS3's own files name
//! `SCy` for the coordinate `SC_y`); `--rename FROM=TO` names the rest. A time column is read
//! past; columns matched to nothing are listed in one note.

use std::io::BufRead;

use super::{bad_value, poses_err, RowReader};
use crate::error::{Error, Result};
use crate::model::{CoordinateKind, Model};

/// The rows of a motion file, read as they are needed.
pub struct MotRows {
    name: String,
    lines: std::io::Lines<Box<dyn BufRead>>,
    /// For each column of the file, the model coordinate it gives, if any.
    columns: Vec<Option<usize>>,
    labels: Vec<String>,
    /// Factor from a column's values to the model's (radians from degrees where the file says
    /// so), per column.
    factors: Vec<f64>,
    base: Vec<f64>,
    /// The line number of the last line read.
    line: usize,
}

/// What a coordinate name looks like with case and underscores ignored.
fn loose(name: &str) -> String {
    name.chars().filter(|&c| c != '_').flat_map(char::to_lowercase).collect()
}

/// The coordinate a column label names, by the rules of the module doc.
fn match_label(model: &Model, label: &str, renames: &[(String, String)]) -> Option<usize> {
    let label = renames.iter().find(|(from, _)| from == label).map_or(label, |(_, to)| to.as_str());
    if let Some(c) = model.coordinate(label) {
        return Some(c);
    }
    // A 4.x state path: /jointset/<joint>/<coordinate>/value.
    if let Some(path) = label.strip_suffix("/value") {
        if let Some(c) = path.rsplit('/').next().and_then(|name| model.coordinate(name)) {
            return Some(c);
        }
    }
    let wanted = loose(label);
    let mut found = model.coordinates.iter().enumerate().filter(|(_, c)| loose(&c.name) == wanted);
    match (found.next(), found.next()) {
        (Some((c, _)), None) => Some(c),
        _ => None, // no match, or an ambiguous one
    }
}

impl MotRows {
    /// Opens `path`, reads its header and matches its columns; returns the rows and the notes
    /// a user should read (columns matched to nothing, degrees assumed).
    pub fn open(model: &Model, path: &std::path::Path, renames: &[(String, String)]) -> Result<(MotRows, Vec<String>)> {
        let name = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|source| Error::Io { path: name.clone(), source })?;
        MotRows::from_reader(model, &name, Box::new(std::io::BufReader::new(file)), renames)
    }

    /// Reads a motion file from any reader; `name` labels errors.
    pub fn from_reader(
        model: &Model,
        name: &str,
        input: Box<dyn BufRead>,
        renames: &[(String, String)],
    ) -> Result<(MotRows, Vec<String>)> {
        let mut lines = input.lines();
        let mut line = 0;
        let mut in_degrees = None;
        let io = |source| Error::Io { path: name.to_string(), source };
        // The header, through `endheader`.
        loop {
            let Some(text) = lines.next() else {
                return Err(poses_err(name, "no `endheader` line: not an OpenSim motion file"));
            };
            line += 1;
            let text = text.map_err(io)?;
            let t = text.trim();
            if t.eq_ignore_ascii_case("endheader") {
                break;
            }
            if let Some((key, value)) = t.split_once('=') {
                if key.trim().eq_ignore_ascii_case("inDegrees") {
                    in_degrees = Some(match value.trim().to_ascii_lowercase().as_str() {
                        "yes" => true,
                        "no" => false,
                        other => {
                            return Err(poses_err(name, format!("line {line}: inDegrees={other}: expected yes or no")))
                        }
                    });
                }
            }
        }
        // The labels: the next line that is not blank.
        let labels: Vec<String> = loop {
            let Some(text) = lines.next() else {
                return Err(poses_err(name, "no column labels after `endheader`"));
            };
            line += 1;
            let text = text.map_err(io)?;
            if !text.trim().is_empty() {
                break text.split_whitespace().map(String::from).collect();
            }
        };
        let mut notes = Vec::new();
        let mut columns = Vec::with_capacity(labels.len());
        let mut unmatched = Vec::new();
        for label in &labels {
            let c = match label.eq_ignore_ascii_case("time") {
                true => None,
                false => match_label(model, label, renames),
            };
            if let Some(c) = c {
                if let Some(k) = columns.iter().position(|&o| o == Some(c)) {
                    return Err(poses_err(
                        name,
                        format!(
                            "columns \"{}\" and \"{label}\" both give the coordinate {}",
                            labels[k], model.coordinates[c].name
                        ),
                    ));
                }
            } else if !label.eq_ignore_ascii_case("time") {
                unmatched.push(label.as_str());
            }
            columns.push(c);
        }
        if columns.iter().all(Option::is_none) {
            return Err(poses_err(
                name,
                format!(
                    "no column names a coordinate of the model (columns: {}; coordinates: {}); --rename FROM=TO maps one",
                    labels.join(" "),
                    model.coordinates.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(" ")
                ),
            ));
        }
        if !unmatched.is_empty() {
            notes.push(format!("{name}: columns matched to no coordinate, read past: {}", unmatched.join(", ")));
        }
        let degrees = in_degrees.unwrap_or_else(|| {
            notes.push(format!("warning: {name}: no inDegrees in the header: rotational columns read as degrees"));
            true
        });
        let factors = columns
            .iter()
            .map(|c| match c.map(|c| model.coordinates[c].kind) {
                Some(CoordinateKind::Rotational) if degrees => std::f64::consts::PI / 180.0,
                _ => 1.0,
            })
            .collect();
        let rows =
            MotRows { name: name.to_string(), lines, columns, labels, factors, base: model.default_pose(), line };
        Ok((rows, notes))
    }

    /// The model coordinates the file's columns give, in column order.
    pub fn coordinates(&self) -> Vec<usize> {
        self.columns.iter().flatten().copied().collect()
    }
}

impl RowReader for MotRows {
    fn read(&mut self, max: usize, out: &mut Vec<f64>) -> Result<usize> {
        let mut n = 0;
        while n < max {
            let Some(text) = self.lines.next() else { break };
            self.line += 1;
            let text = text.map_err(|source| Error::Io { path: self.name.clone(), source })?;
            if text.trim().is_empty() {
                continue;
            }
            let values: Vec<&str> = text.split_whitespace().collect();
            if values.len() != self.columns.len() {
                return Err(poses_err(
                    &self.name,
                    format!("line {}: {} values for {} columns", self.line, values.len(), self.columns.len()),
                ));
            }
            let start = out.len();
            out.extend_from_slice(&self.base);
            for (k, (value, column)) in values.iter().zip(&self.columns).enumerate() {
                let Some(c) = column else { continue };
                let label = &self.labels[k];
                let v: f64 = value.parse().map_err(|_| {
                    poses_err(
                        &self.name,
                        format!("line {}, column \"{label}\": \"{value}\" is not a number", self.line),
                    )
                })?;
                if let Some(why) = bad_value(v) {
                    return Err(poses_err(&self.name, format!("line {}, column \"{label}\": {why}", self.line)));
                }
                out[start + c] = v * self.factors[k];
            }
            n += 1;
        }
        Ok(n)
    }
}

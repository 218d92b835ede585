//! The sweep's tables for pandas: `lines.csv`, one row a line, and `results.csv`, the long form
//! with one row per (pose, line), streamed chunk by chunk.

use std::io::Write;
use std::path::Path;

use super::files::Partial;
use crate::codes::Status;
use crate::error::Result;
use crate::evaluate::Chunk;
use crate::model::{Coordinate, Line, Model};

/// A CSV field: quoted when it holds a comma, a quote or a line end.
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `lines.csv`: `line,muscle,line_in_muscle,obstacle_set,origin_body,insertion_body`.
pub fn lines_csv(model: &Model, lines: &[Line]) -> String {
    let mut csv = String::from("line,muscle,line_in_muscle,obstacle_set,origin_body,insertion_body\n");
    for (i, l) in lines.iter().enumerate() {
        let (o, s) = l.end_bodies();
        csv.push_str(&format!(
            "{i},{},{},{},{},{}\n",
            field(&model.muscles[l.muscle].name),
            l.index_in_muscle,
            l.obstacle_set(model),
            field(&model.bodies[o].name),
            field(&model.bodies[s].name),
        ));
    }
    csv
}

/// `results.csv`, written as the chunks come: pose, every coordinate (degrees for an angle), muscle, line,
/// length, status, flags and one `moment_arm_<coordinate>` column per moment coordinate.
pub struct ResultsCsv {
    file: Partial,
    writer: std::io::BufWriter<std::fs::File>,
    /// Each line's muscle, as written.
    muscles: Vec<String>,
    /// The model's coordinates, whose values the rows give in the files' units.
    coordinates: Vec<Coordinate>,
    /// Each line's answers came from the GPU in f32: written as the shortest f32 that reads
    /// back the same, not with an f64's 17 digits.
    single: Vec<bool>,
}

/// A number as the shortest text that reads back as the stored type (`single`: f32), and
/// never "-0".
fn number(v: f64, single: bool) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    match single {
        true => format!("{}", v as f32),
        false => format!("{v}"),
    }
}

impl ResultsCsv {
    /// Starts `path` (as `path.partial` until finished) with its header.
    pub fn create(
        path: &Path,
        model: &Model,
        lines: &[Line],
        moments: &[usize],
        single: &[bool],
    ) -> Result<ResultsCsv> {
        let file = Partial::new(path);
        let f = std::fs::File::create(file.partial()).map_err(|source| file.error(source))?;
        let mut writer = std::io::BufWriter::new(f);
        let mut header = String::from("pose");
        for c in &model.coordinates {
            header.push_str(&format!(",{}", field(&c.name)));
        }
        header.push_str(",muscle,line,length,status,flags");
        for &c in moments {
            header.push_str(&format!(",{}", field(&format!("moment_arm_{}", model.coordinates[c].name))));
        }
        writeln!(writer, "{header}").map_err(|source| file.error(source))?;
        let muscles = lines.iter().map(|l| field(&model.muscles[l.muscle].name)).collect();
        Ok(ResultsCsv { file, writer, muscles, coordinates: model.coordinates.clone(), single: single.to_vec() })
    }

    /// Appends a chunk's rows.
    pub fn write(&mut self, chunk: &Chunk<'_>) -> Result<()> {
        let b = &chunk.batch;
        let (n_lines, n_m) = (b.n_lines, b.n_moments);
        let n_c = chunk.poses.len() / b.n_poses.max(1);
        for k in 0..b.n_poses {
            let q = &chunk.poses[k * n_c..(k + 1) * n_c];
            let coords: String =
                q.iter().zip(&self.coordinates).map(|(&v, c)| format!(",{}", number(c.to_file(v), false))).collect();
            for (l, muscle) in self.muscles.iter().enumerate() {
                let i = k * n_lines + l;
                let single = self.single.get(l).copied().unwrap_or(false);
                let arms: String =
                    b.moment_arms[i * n_m..(i + 1) * n_m].iter().map(|&a| format!(",{}", number(a, single))).collect();
                let status = Status::from_code(b.status[i]).map_or("?", |s| s.as_str());
                writeln!(
                    self.writer,
                    "{}{coords},{muscle},{l},{},{status},{}{arms}",
                    chunk.first_pose + k,
                    number(b.lengths[i], single),
                    b.flags[i]
                )
                .map_err(|source| self.file.error(source))?;
            }
        }
        Ok(())
    }

    /// Flushes the file, still under its temporary name; returns it.
    pub fn finish(self) -> Result<Partial> {
        let ResultsCsv { file, writer, .. } = self;
        let f = writer.into_inner().map_err(|e| file.error(e.into_error()))?;
        f.sync_all().map_err(|source| file.error(source))?;
        drop(f);
        Ok(file)
    }
}

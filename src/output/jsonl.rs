//! The JSON Lines case format of `musclewrap eval`: one case a line in, one result a line out,
//! in input order. All points of a case are in one frame, the case frame (README.md, "eval").

use nalgebra::Vector3;
use serde_json::{json, Map, Value};

use crate::codes::{split_word, GPU_RECHECK};
use crate::error::{Error, Result};
use crate::evaluate::gpu::cases::{gpu_case, to_wrap_result, CasePipelines, Entry};
use crate::evaluate::gpu::GpuContext;
use crate::frame::Frame;
use crate::wrap::{CappedCylinder, Cylinder, DoubleCylinder, Ellipsoid, ObstacleSet, Sphere, WrapResult};

/// One parsed case: an obstacle set and its two bounding points, in the case frame.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalCase {
    /// The case's `id`, echoed back as given (any JSON value; null when absent).
    pub id: Value,
    /// The obstacle set.
    pub obstacle: ObstacleSet,
    /// Bounding-fixed via point at the start of the path.
    pub p: Vector3<f64>,
    /// Bounding-fixed via point at the end of the path.
    pub s: Vector3<f64>,
}

/// What stands in for a number that JSON's grammar or f64 cannot hold (`NaN`, `Infinity`,
/// `1e400`) while a case is parsed, so that the rest of the case still reads and the error
/// names the field that held it.
const NON_FINITE: &str = "\u{1}non-finite:";

/// `line` with every `NaN`, `Infinity` (signed or not) and every number too large for f64,
/// outside strings, replaced by a string [`NON_FINITE`] + the token.
fn mark_non_finite(line: &str) -> std::borrow::Cow<'_, str> {
    let bytes = line.as_bytes();
    let (mut out, mut copied, mut i, mut in_string) = (String::new(), 0, 0, false);
    while i < bytes.len() {
        let c = bytes[i];
        if in_string {
            match c {
                b'\\' => i += 2,
                b'"' => {
                    in_string = false;
                    i += 1
                }
                _ => i += 1,
            }
            continue;
        }
        if c == b'"' {
            in_string = true;
            i += 1;
            continue;
        }
        if !(c == b'-' || c == b'+' || c.is_ascii_digit() || c == b'N' || c == b'I') {
            i += 1;
            continue;
        }
        let end =
            i + bytes[i..].iter().take_while(|b| b.is_ascii_alphanumeric() || matches!(b, b'-' | b'+' | b'.')).count();
        let token = &line[i..end];
        let bare = token.trim_start_matches(['-', '+']);
        let bad = matches!(bare, "NaN" | "Infinity") || token.parse::<f64>().is_ok_and(|v| v.is_infinite());
        if bad {
            out.push_str(&line[copied..i]);
            out.push_str(&format!("\"\\u0001non-finite:{token}\""));
            copied = end;
        }
        i = end;
    }
    match copied {
        0 => std::borrow::Cow::Borrowed(line),
        _ => {
            out.push_str(&line[copied..]);
            std::borrow::Cow::Owned(out)
        }
    }
}

/// The token a [`NON_FINITE`] marker stands for, if `v` is one.
fn non_finite(v: &Value) -> Option<&str> {
    v.as_str().and_then(|s| s.strip_prefix(NON_FINITE))
}

/// Reads one case from a JSON text (a byte-order mark before it is skipped). On failure
/// returns the id (when it could be read) with the error, whose message names the field.
pub fn parse_case(line: &str) -> std::result::Result<EvalCase, (Value, Box<Error>)> {
    let line = line.strip_prefix('\u{feff}').unwrap_or(line);
    let v: Value = serde_json::from_str(&mark_non_finite(line))
        .map_err(|e| (Value::Null, Box::new(Error::invalid("case", short(line), e.to_string()))))?;
    let id = match v.get("id") {
        Some(id) => non_finite(id).map_or_else(|| id.clone(), |t| Value::String(t.to_string())),
        None => Value::Null,
    };
    let parse = || -> Result<EvalCase> {
        let obj = v.as_object().ok_or_else(|| Error::invalid("case", short(line), "must be a JSON object"))?;
        let obstacle = parse_obstacle(field(obj, "obstacle", "obstacle")?)?;
        let p = vec3(field(obj, "p", "p")?, "p")?;
        let s = vec3(field(obj, "s", "s")?, "s")?;
        Ok(EvalCase { id: id.clone(), obstacle, p, s })
    };
    parse().map_err(|e| (id.clone(), Box::new(e)))
}

fn short(line: &str) -> String {
    let mut s: String = line.chars().take(60).collect();
    if line.chars().count() > 60 {
        s.push('…');
    }
    s
}

fn field<'a>(obj: &'a Map<String, Value>, key: &str, path: &str) -> Result<&'a Value> {
    obj.get(key).ok_or_else(|| Error::invalid(path, "missing", "is required"))
}

fn number(v: &Value, path: &str) -> Result<f64> {
    if let Some(token) = non_finite(v) {
        return Err(Error::invalid(path, token, "must be a finite number"));
    }
    v.as_f64().ok_or_else(|| Error::invalid(path, v, "must be a number"))
}

fn vec3(v: &Value, path: &str) -> Result<Vector3<f64>> {
    let a = v
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or_else(|| Error::invalid(path, v, "must be an array of three numbers"))?;
    let mut out = Vector3::zeros();
    for (i, c) in a.iter().enumerate() {
        out[i] = number(c, &format!("{path}[{i}]"))?;
        if !out[i].is_finite() {
            return Err(Error::invalid(format!("{path}[{i}]"), out[i], "must be a finite number"));
        }
    }
    Ok(out)
}

/// A frame `{"origin": [..], "x": [..], "z": [..]}`, each member optional (origin 0, z = +z,
/// x chosen perpendicular to z when absent); absent frame = identity.
fn parse_frame(v: Option<&Value>, path: &str) -> Result<Frame> {
    let Some(v) = v else {
        return Ok(Frame::IDENTITY);
    };
    let obj = v.as_object().ok_or_else(|| Error::invalid(path, v, "must be an object with origin, x and z"))?;
    for key in obj.keys() {
        if !["origin", "x", "z"].contains(&key.as_str()) {
            return Err(Error::invalid(format!("{path}.{key}"), "present", "unknown field (expected origin, x, z)"));
        }
    }
    let origin =
        obj.get("origin").map(|o| vec3(o, &format!("{path}.origin"))).transpose()?.unwrap_or_else(Vector3::zeros);
    let z = obj.get("z").map(|o| vec3(o, &format!("{path}.z"))).transpose()?.unwrap_or_else(Vector3::z);
    match obj.get("x") {
        Some(x) => Frame::from_x_z(path, origin, vec3(x, &format!("{path}.x"))?, z),
        None => Frame::from_z(path, origin, z),
    }
}

fn radius(obj: &Map<String, Value>, path: &str) -> Result<f64> {
    number(field(obj, "radius", &format!("{path}.radius"))?, &format!("{path}.radius"))
}

fn parse_obstacle(v: &Value) -> Result<ObstacleSet> {
    let obj = v.as_object().ok_or_else(|| Error::invalid("obstacle", v, "must be an object"))?;
    let kind = field(obj, "type", "obstacle.type")?;
    let kind = kind.as_str().ok_or_else(|| Error::invalid("obstacle.type", kind, "must be a string"))?;
    let frame = || parse_frame(obj.get("frame"), "obstacle.frame");
    Ok(match kind {
        "sphere" => ObstacleSet::Sphere(Sphere::new("obstacle", radius(obj, "obstacle")?, frame()?)?),
        "cylinder" => ObstacleSet::Cylinder(Cylinder::new("obstacle", radius(obj, "obstacle")?, frame()?)?),
        "capped_cylinder" => {
            ObstacleSet::CappedCylinder(CappedCylinder::new("obstacle", radius(obj, "obstacle")?, frame()?)?)
        }
        "double_cylinder" => {
            let cyl = |key: &str| -> Result<Cylinder> {
                let path = format!("obstacle.{key}");
                let c = field(obj, key, &path)?;
                let c =
                    c.as_object().ok_or_else(|| Error::invalid(&path, c, "must be an object with radius and frame"))?;
                Cylinder::new(&path, radius(c, &path)?, parse_frame(c.get("frame"), &format!("{path}.frame"))?)
            };
            ObstacleSet::DoubleCylinder(DoubleCylinder { u: cyl("u")?, v: cyl("v")? })
        }
        "ellipsoid" if obj.get("frame").is_some_and(|f| f.get("z").is_some() && f.get("x").is_none()) => {
            return Err(Error::invalid(
                "obstacle.frame.x",
                "missing",
                "an ellipsoid's semi-axes lie along its frame's x, y and z: give x with z",
            ))
        }
        "ellipsoid" => ObstacleSet::Ellipsoid(Ellipsoid::new(
            "obstacle",
            vec3(field(obj, "radii", "obstacle.radii")?, "obstacle.radii")?,
            frame()?,
        )?),
        other => {
            return Err(Error::invalid(
                "obstacle.type",
                other,
                "unknown obstacle set (expected sphere, cylinder, double_cylinder, capped_cylinder, ellipsoid)",
            ))
        }
    })
}

/// The result line of a case: points in the case frame; `iterations`/`converged` for the
/// iterative sets, `active` for the double cylinder, `fallback` for the capped cylinder.
pub fn result_json(id: &Value, obstacle: &ObstacleSet, w: &WrapResult) -> Value {
    let mut out = json!({
        "id": id,
        "length": w.length,
        "status": w.status.as_str(),
        "pierces": w.pierces,
        "points": w.points().iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>(),
        "segments": w.segments(),
    });
    let m = out.as_object_mut().expect("built as an object");
    if let Some(solve) = w.solve {
        m.insert("iterations".into(), solve.iterations.into());
        m.insert("converged".into(), solve.converged.into());
    }
    if let Some(active) = w.active {
        m.insert("active".into(), json!(active));
    }
    if matches!(obstacle, ObstacleSet::CappedCylinder(_)) {
        m.insert("fallback".into(), w.fallback.into());
    }
    out
}

/// The line written for a case that could not be evaluated.
pub fn error_json(id: &Value, error: &Error) -> Value {
    json!({ "id": id, "error": error.to_string() })
}

/// Answers a block of parsed cases in order: `Ok` with the result line, `Err` with the error
/// line. With a GPU, sphere and cylinder cases run there (f32) and the others on the CPU
/// reference; without, everything runs on the CPU reference.
pub fn eval_cases<T>(
    block: &[(T, std::result::Result<EvalCase, Value>)],
    gpu: Option<(&GpuContext, &CasePipelines)>,
) -> Result<Vec<std::result::Result<Value, Value>>> {
    let mut answers: Vec<Option<std::result::Result<Value, Value>>> = vec![None; block.len()];
    let mut on_gpu = Vec::new();
    let mut gpu_cases = Vec::new();
    for (i, (_, parsed)) in block.iter().enumerate() {
        let case = match parsed {
            Err(e) => {
                answers[i] = Some(Err(e.clone()));
                continue;
            }
            Ok(c) => c,
        };
        if gpu.is_some() {
            if let Some(g) = gpu_case(&case.obstacle, &case.p, &case.s) {
                on_gpu.push(i);
                gpu_cases.push(g);
                continue;
            }
        }
        answers[i] = Some(eval_case(case));
    }
    if let Some((ctx, pipes)) = gpu {
        let out = pipes.run(ctx, Entry::Wrap, &gpu_cases)?;
        for (&i, o) in on_gpu.iter().zip(&out) {
            let Ok(case) = &block[i].1 else { unreachable!("only parsed cases go to the GPU") };
            // An answer outside what f32 holds is the reference's instead.
            answers[i] = Some(match split_word(o.status).1 & GPU_RECHECK {
                0 => finite_result(case, &to_wrap_result(&case.obstacle, &case.p, &case.s, o)),
                _ => eval_case(case),
            });
        }
    }
    Ok(answers.into_iter().map(|a| a.expect("every case answered")).collect())
}

/// One case on the f64 reference. No panic crosses a case: one inside the solver becomes the
/// case's error line, and the run goes on.
fn eval_case(case: &EvalCase) -> std::result::Result<Value, Value> {
    let wrapped = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| case.obstacle.wrap(&case.p, &case.s)));
    match wrapped {
        Ok(Ok(w)) => finite_result(case, &w),
        Ok(Err(e)) => Err(error_json(&case.id, &e)),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            let reason = format!("the solver failed ({what}): a bug, please report it with this case");
            Err(error_json(&case.id, &Error::invalid("case", &case.id, reason)))
        }
    }
}

/// The result line, or an error line if anything came out non-finite (never expected: the
/// line says so rather than print a NaN).
fn finite_result(case: &EvalCase, w: &WrapResult) -> std::result::Result<Value, Value> {
    if w.length.is_finite() && w.points().iter().all(|p| p.iter().all(|c| c.is_finite())) {
        Ok(result_json(&case.id, &case.obstacle, w))
    } else {
        Err(error_json(
            &case.id,
            &Error::invalid("case", &case.id, "the path came out non-finite (a bug: please report it)"),
        ))
    }
}

/// Evaluates one input line on the CPU reference: `Ok` with the result line, or `Err` with the
/// error line.
pub fn eval_line(line: &str) -> std::result::Result<Value, Value> {
    let case = parse_case(line).map_err(|(id, e)| error_json(&id, &e))?;
    eval_case(&case)
}

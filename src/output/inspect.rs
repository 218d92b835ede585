//! `musclewrap inspect`: every line of a model at one pose as one JSON object each.

use crate::evaluate::evaluate_line;
use crate::kinematics::{body_frames, bounding_points_in_obstacle_frames, line_pieces, LinePiece};
use crate::model::Model;

/// Every line of `model` at pose `q` as one JSON object each: muscle, line, the active points in
/// the root frame, and per obstacle its name and bounding points P and S in its own frame, with
/// the line's length and status.
pub fn inspect(model: &Model, q: &[f64]) -> Vec<serde_json::Value> {
    let frames = body_frames(model, q);
    model
        .lines()
        .iter()
        .enumerate()
        .map(|(i, line)| {
            let pieces = line_pieces(model, line, q, &frames);
            let mut points = Vec::new();
            for (k, piece) in pieces.iter().enumerate() {
                let (a, b) = match piece {
                    LinePiece::Straight(a, b) => (a, b),
                    LinePiece::Wrap { p, s, .. } => (p, s),
                };
                if k == 0 {
                    points.push(serde_json::json!({"body": model.bodies[a.body].name, "x": [a.x.x, a.x.y, a.x.z]}));
                }
                points.push(serde_json::json!({"body": model.bodies[b.body].name, "x": [b.x.x, b.x.y, b.x.z]}));
            }
            let obstacles: Vec<_> = bounding_points_in_obstacle_frames(model, line, q)
                .into_iter()
                .map(|(o, p, s)| serde_json::json!({"obstacle": model.obstacles[o].name, "type": model.obstacles[o].kind(), "p": [p.x, p.y, p.z], "s": [s.x, s.y, s.z]}))
                .collect();
            let r = evaluate_line(model, line, q, &frames);
            serde_json::json!({
                "line": i,
                "muscle": model.muscles[line.muscle].name,
                "line_in_muscle": line.index_in_muscle,
                "points": points,
                "obstacles": obstacles,
                "length": r.length,
                "status": r.status.as_str(),
                "flags": r.flags,
            })
        })
        .collect()
}

//! Models, kinematics and pose batches: hand-computed transforms, file errors, chunked grids.

use std::f64::consts::FRAC_PI_2;

use musclewrap::kinematics::{body_frames, bounding_points_in_obstacle_frames};
use musclewrap::model::{file, Model};
use musclewrap::poses::{parse_grid_arg, CsvRows, Grid, NpyRows, PoseSource};
use nalgebra::{Matrix3, Rotation3, Vector3};

const ARM: &str = include_str!("data/arm.toml");

fn arm() -> Model {
    file::from_str(ARM, "arm.toml").unwrap()
}

#[test]
fn a_hinge_at_90_degrees_rotates_the_child_about_its_axis_through_the_centre() {
    let m = arm();
    let mut q = m.default_pose();
    q[m.coordinate("elbow_flexion").unwrap()] = FRAC_PI_2;
    let f = body_frames(&m, &q);
    // A forearm point 0.1 below the elbow centre (0, -0.3, 0) swings to 0.1 in +x (about +z).
    let x = f[1].to_parent(&Vector3::new(0.0, -0.4, 0.0));
    assert!((x - Vector3::new(0.1, -0.3, 0.0)).norm() < 1e-15, "{x:?}");
    // The centre stays put.
    assert!((f[1].to_parent(&Vector3::new(0.0, -0.3, 0.0)) - Vector3::new(0.0, -0.3, 0.0)).norm() < 1e-15);
}

#[test]
fn a_yxy_ball_joint_composes_its_rotations_in_the_joint_frame() {
    let m = arm();
    let (a, b, c) = (0.3, 0.7, -0.4);
    let mut q = m.default_pose();
    q[m.coordinate("plane").unwrap()] = a;
    q[m.coordinate("elevation").unwrap()] = b;
    q[m.coordinate("axial").unwrap()] = c;
    let f = body_frames(&m, &q);
    // Joint frame A: x = +z, z = −x, so y = z × x = (−1,0,0) × (0,0,1) = (0, 1, 0).
    let axes: Matrix3<f64> = Matrix3::from_columns(&[Vector3::z(), Vector3::y(), -Vector3::x()]);
    let ry = |t: f64| Rotation3::from_axis_angle(&Vector3::y_axis(), t).into_inner();
    let rx = |t: f64| Rotation3::from_axis_angle(&Vector3::x_axis(), t).into_inner();
    let r: Matrix3<f64> = axes * ry(a) * rx(b) * ry(c) * axes.transpose();
    let x_child = Vector3::new(0.02, -0.05, 0.01);
    // x_parent = c_parent + R (x_child − c_child), with c_child = 0.
    let expect: Vector3<f64> = Vector3::new(0.1, 0.0, 0.0) + r * x_child;
    assert!((f[2].to_parent(&x_child) - expect).norm() < 1e-15);
    // Hand check of one rotation: elevation alone about A's x (= world +z) by 90° maps world
    // +x to world +y.
    let mut q = m.default_pose();
    q[m.coordinate("elevation").unwrap()] = FRAC_PI_2;
    let f = body_frames(&m, &q);
    let moved = f[2].to_parent(&Vector3::new(1.0, 0.0, 0.0)) - Vector3::new(0.1, 0.0, 0.0);
    assert!((moved - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-15, "{moved:?}");
}

#[test]
fn lines_spread_over_the_attachment_and_follow_the_t_map() {
    let m = arm();
    let lines = m.lines();
    assert_eq!(lines.len(), 1 + 4);
    let flexor: Vec<_> = lines.iter().filter(|l| m.muscles[l.muscle].name == "flexor").collect();
    let t: Vec<f64> = flexor.iter().map(|l| l.t_origin).collect();
    assert_eq!(t, [0.125, 0.375, 0.625, 0.875]);
    assert!((flexor[1].t_insertion - (0.1 + 0.8 * 0.375)).abs() < 1e-15);
    // Origin point from the polynomial: x = 0.02 + 0.01 t, y = −0.1 − 0.02 t², z = 0.
    let musclewrap::model::LineElement::Point(o) = &flexor[2].elements[0] else { panic!() };
    assert!((o.point - Vector3::new(0.02 + 0.01 * 0.625, -0.1 - 0.02 * 0.625 * 0.625, 0.0)).norm() < 1e-15);
    assert_eq!(lines[0].obstacle_set(&m), "cylinder");
    assert_eq!(flexor[0].obstacle_set(&m), "none");
}

#[test]
fn bounding_points_come_in_the_obstacle_frame() {
    let m = arm();
    let mut q = m.default_pose();
    q[0] = FRAC_PI_2;
    let extensor = &m.lines()[0];
    let b = bounding_points_in_obstacle_frames(&m, extensor, &q);
    assert_eq!(b.len(), 1);
    let (o, p, s) = b[0];
    assert_eq!(m.obstacles[o].name, "elbow");
    // Frame origin (0, −0.3, 0), axes = world axes: P = (−0.03, −0.1, 0) − origin.
    assert!((p - Vector3::new(-0.03, 0.2, 0.0)).norm() < 1e-15);
    // Insertion (−0.025, −0.33, 0) in the forearm, 0.03 below and 0.025 behind the centre,
    // rotated 90° about +z: (0.03, −0.025, 0) from the centre.
    assert!((s - Vector3::new(0.03, -0.025, 0.0)).norm() < 1e-15, "{s:?}");
}

#[test]
fn conditional_via_points_join_the_path_only_within_their_range() {
    let m = arm();
    let flexor = &m.lines()[1];
    let frames = |deg: f64| {
        let mut q = m.default_pose();
        q[0] = deg.to_radians();
        (q.clone(), body_frames(&m, &q))
    };
    let (q, f) = frames(10.0);
    assert_eq!(musclewrap::kinematics::line_pieces(&m, flexor, &q, &f).len(), 2);
    let (q, f) = frames(45.0);
    assert_eq!(musclewrap::kinematics::line_pieces(&m, flexor, &q, &f).len(), 3);
}

fn load_err(text: &str) -> String {
    file::from_str(text, "bad.toml").unwrap_err().to_string()
}

#[test]
fn model_file_errors_name_the_file_the_table_and_the_field() {
    let e = load_err(&ARM.replace("units = \"m\"\n", ""));
    assert!(e.starts_with("bad.toml: model: units: missing"), "{e}");
    let e = load_err(&ARM.replace(
        "parent = \"humerus\"\njoint = { type = \"hinge\"",
        "parent = \"humerous\"\njoint = { type = \"hinge\"",
    ));
    assert!(e.contains("body \"forearm\": parent: unknown body \"humerous\""), "{e}");
    let e = load_err(&ARM.replace("name = \"elbow\"\nbody = \"humerus\"", "name = \"elbow\"\nbody = \"radius\""));
    assert!(e.contains("obstacle \"elbow\": body: unknown body \"radius\""), "{e}");
    let e = load_err(
        &ARM.replace("x = [1.0, 0.0, 0.0], z = [0.0, 0.0, 1.0] }", "x = [1.0, 0.0, 0.1], z = [0.0, 0.0, 1.0] }"),
    );
    assert!(e.contains("obstacle \"elbow\": frame.x"), "{e}");
    let e = load_err(&ARM.replace("z = [0.0] }", "z = [] }"));
    assert!(e.contains("muscle \"flexor\": origin.line.z: an attachment polynomial with no coefficients"), "{e}");
    let e = load_err(&ARM.replace("default = 0.0, min = 0.0, max = 140.0", "default = 0.0, min = 10.0, max = -140.0"));
    assert!(e.contains("coordinate \"elbow_flexion\": min: min 10 is greater than max -140"), "{e}");
    let e = load_err(&ARM.replace("path = [ { obstacle = \"elbow\" } ]", "path = [ { obstacle = \"elbo\" } ]"));
    assert!(e.contains("muscle \"extensor\": path[0].obstacle: unknown obstacle \"elbo\""), "{e}");
    let e = load_err(&ARM.replace("radius = -0.02", "radius = 0.0"));
    assert!(e.contains("obstacle \"elbow\": radius: 0"), "{e}");
    let e = load_err(&ARM.replace("radius = -0.02", "radiuss = -0.02"));
    assert!(e.contains("unknown field `radiuss`"), "{e}");
}

/// A model whose numbers cannot be evaluated in f64 is refused when it loads, naming the
/// field: it swept with exit code 0 and NaN lengths (a point at 1e200, a t map coefficient of
/// 1e300, a centroid of 1e308), or aborted allocating 1e12 lines.
#[test]
fn numbers_beyond_f64_evaluation_are_refused_when_the_model_loads() {
    let e = load_err(&ARM.replace("point = [-0.03, -0.1, 0.0]", "point = [-0.03, 1e200, 0.0]"));
    assert!(e.contains("muscle \"extensor\": origin.point: 1e200 is beyond 1e50"), "{e}");
    let e = load_err(&ARM.replace("t_map = [0.1, 0.8]", "t_map = [0.1, 1e300]"));
    assert!(e.contains("muscle \"flexor\": t_map: 1e300 is beyond 1e50"), "{e}");
    // Numbers within the bound that a t map takes beyond it, at the insertion's line.
    let far = ARM.replace("t_map = [0.1, 0.8]", "t_map = [0.1, 1e40]").replace(
        "insertion = { body = \"forearm\", point = [0.02, -0.4, 0.0] }",
        "insertion = { body = \"forearm\", line = { x = [0.02, 0.0, 0.01], y = [-0.4], z = [0.0] } }",
    );
    let e = load_err(&far);
    assert!(e.contains("muscle \"flexor\": line 0 point 3") && e.contains("is beyond 1e50"), "{e}");
    let e = load_err(&ARM.replace("radius = -0.02", "radius = -1e60"));
    assert!(e.contains("obstacle \"elbow\": radius: -1e60 is beyond 1e50"), "{e}");
    let e = load_err(&ARM.replace("origin = [0.0, -0.3, 0.0], x =", "origin = [0.0, -3e300, 0.0], x ="));
    assert!(e.contains("obstacle \"elbow\": frame.origin: -3e300 is beyond 1e50"), "{e}");
    let e = load_err(&ARM.replace("lines = 4", "lines = 1000000000000"));
    assert!(e.contains("muscle \"flexor\": lines: 1000000000000: a muscle takes at most 100000"), "{e}");
}

#[test]
fn a_chunked_grid_equals_the_unchunked_one() {
    let m = arm();
    let axes =
        vec![parse_grid_arg(&m, "elbow_flexion=0:140:7").unwrap(), parse_grid_arg(&m, "elevation=10:100:15").unwrap()];
    let n = m.coordinates.len();
    let mut whole = Vec::new();
    let mut source = PoseSource::Grid(Grid::new(&m, axes.clone()));
    assert_eq!(source.len_hint(), Some(21 * 7));
    assert_eq!(source.next_chunk(n, usize::MAX, &mut whole).unwrap(), 147);
    let mut chunked = Vec::new();
    let mut source = PoseSource::Grid(Grid::new(&m, axes));
    while source.next_chunk(n, 10, &mut chunked).unwrap() > 0 {}
    assert_eq!(whole, chunked);
    // Last axis fastest; the other coordinates at their defaults.
    assert_eq!(whole[n + 2], 25f64.to_radians());
    assert_eq!(whole[n], 0.0);
    assert_eq!(whole[n + 1], 0.0);
    assert_eq!(whole[7 * n], 7f64.to_radians());
}

#[test]
fn grid_arguments_are_checked() {
    let m = arm();
    let e = parse_grid_arg(&m, "elbow=0:10:1").unwrap_err().to_string();
    assert!(e.contains("unknown coordinate \"elbow\""), "{e}");
    assert!(parse_grid_arg(&m, "elbow_flexion=0:10").is_err());
    assert!(parse_grid_arg(&m, "elbow_flexion=0:10:0").unwrap_err().to_string().contains("step 0 must be > 0"));
    let axes = vec![parse_grid_arg(&m, "elbow_flexion=-10:150:10").unwrap()];
    let warnings = musclewrap::poses::out_of_range(&m, &axes);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
}

#[test]
fn csv_and_npy_pose_files_read_in_chunks() {
    let m = arm();
    let n = m.coordinates.len();
    let csv = "elevation, elbow_flexion\n20, 30\n40, 50\n60,70\n";
    let mut rows = PoseSource::Rows(Box::new(CsvRows::from_reader(&m, "poses.csv", Box::new(csv.as_bytes())).unwrap()));
    let mut out = Vec::new();
    assert_eq!(rows.next_chunk(n, 2, &mut out).unwrap(), 2);
    assert_eq!(rows.next_chunk(n, 2, &mut out).unwrap(), 1);
    assert_eq!(rows.next_chunk(n, 2, &mut out).unwrap(), 0);
    assert_eq!(out.len(), 3 * n);
    assert!((out[n] - 50f64.to_radians()).abs() < 1e-15 && (out[n + 2] - 40f64.to_radians()).abs() < 1e-15);
    let bad = CsvRows::from_reader(&m, "poses.csv", Box::new("elbow\n1\n".as_bytes())).err().unwrap().to_string();
    assert!(bad.contains("poses.csv: column \"elbow\" is not a coordinate"), "{bad}");
    // A value no angle can be (it was recorded as inf in poses.npy) is refused, by row and
    // column.
    let csv = "elevation,elbow_flexion\n20,30\n1e300,50\n";
    let mut rows = CsvRows::from_reader(&m, "poses.csv", Box::new(csv.as_bytes())).unwrap();
    let bad = musclewrap::poses::RowReader::read(&mut rows, 10, &mut Vec::new()).unwrap_err().to_string();
    assert_eq!(bad, "poses.csv: row 3, column \"elevation\": 1e300 degrees is beyond 1e6");

    // An .npy file written by hand: float64, shape (2, 4), C order.
    let dir = std::env::temp_dir().join(format!("musclewrap-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("poses.npy");
    let values = [10.0f64, 0.0, 20.0, 0.0, 30.0, 1.0, 40.0, 2.0];
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': (2, {n}), }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    for v in values {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    std::fs::write(&path, bytes).unwrap();
    let mut rows = PoseSource::Rows(Box::new(NpyRows::open(&m, &path).unwrap()));
    let mut out = Vec::new();
    while rows.next_chunk(n, 1, &mut out).unwrap() > 0 {}
    let expect: Vec<f64> = values.iter().map(|v| v.to_radians()).collect();
    assert_eq!(out, expect);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A two-body model whose muscle starts inside an ellipsoid on its origin's body.
const LIFT: &str = r#"
[model]
name = "lift"
units = "m"
[[body]]
name = "trunk"
[[body]]
name = "arm"
parent = "trunk"
joint = { type = "hinge", centre = [0.0, 0.0, 0.0], axis = [0.0, 0.0, 1.0] }
coordinates = [ { name = "q", default = 0.0, min = -90.0, max = 90.0 } ]
[[obstacle]]
name = "egg"
body = "trunk"
type = "ellipsoid"
radii = [0.1, 0.2, 0.15]
frame = { origin = [0.0, -0.3, 0.0] }
[[muscle]]
name = "m"
origin = { body = "trunk", point = [0.05, -0.3, 0.0] }
insertion = { body = "arm", point = [0.3, 0.1, 0.0] }
path = [ { obstacle = "egg" } ]
lift_off = { obstacle = "egg", clearance = 0.002 }
"#;

#[test]
fn lift_off_moves_points_inside_an_ellipsoid_to_the_clearance_outside() {
    let m = file::from_str(LIFT, "lift.toml").unwrap();
    let line = &m.lines()[0];
    let q = m.default_pose();
    let (_, p, s) = bounding_points_in_obstacle_frames(&m, line, &q)[0];
    // The origin (0.05, 0, 0) in the egg's frame was inside: it now lies 2 mm outside, on the
    // normal through its nearest surface point (0.1, 0, 0), at (0.102, 0, 0).
    assert!((p - Vector3::new(0.102, 0.0, 0.0)).norm() < 1e-12, "{p:?}");
    // The insertion is on the other body: not moved.
    assert!((s - Vector3::new(0.3, 0.4, 0.0)).norm() < 1e-12, "{s:?}");
    // A point already farther out than the clearance stays.
    let far = file::from_str(&LIFT.replace("[0.05, -0.3, 0.0]", "[0.2, -0.3, 0.0]"), "lift.toml").unwrap();
    let (_, p, _) = bounding_points_in_obstacle_frames(&far, &far.lines()[0], &q)[0];
    assert!((p - Vector3::new(0.2, 0.0, 0.0)).norm() < 1e-15);
    // Errors name the field.
    let e = load_err(&LIFT.replace("lift_off = { obstacle = \"egg\"", "lift_off = { obstacle = \"eg\""));
    assert!(e.contains("muscle \"m\": lift_off.obstacle: unknown obstacle \"eg\""), "{e}");
    let e = load_err(&LIFT.replace("clearance = 0.002", "clearance = -1.0"));
    assert!(e.contains("lift_off.clearance: -1: must be a finite number >= 0"), "{e}");
    let e =
        load_err(&LIFT.replace("type = \"ellipsoid\"\nradii = [0.1, 0.2, 0.15]", "type = \"sphere\"\nradius = 0.1"));
    assert!(e.contains("lift_off.obstacle: \"egg\" is a sphere"), "{e}");
    let e = load_err(
        &LIFT
            .replace("name = \"egg\"\nbody = \"trunk\"", "name = \"egg\"\nbody = \"arm\"")
            .replace("insertion = { body = \"arm\"", "insertion = { body = \"trunk\""),
    );
    assert!(e.contains("is on neither"), "{e}");
}

/// A coupler of several terms: the dependent coordinate is the sum of a function of each
/// independent one (here linear in one, a spline in the other); a moment arm about each
/// independent coordinate is −dL/dq with the dependent one following, as central differences
/// of the length give it (1e-7 relative); the dependent coordinate's value is replaced.
#[test]
fn a_coupler_of_several_coordinates_follows_all_of_them() {
    let text = r#"
[model]
name = "three hinges"
units = "m"
[[body]]
name = "base"
[[body]]
name = "a"
parent = "base"
joint = { type = "hinge", centre = [0.0, 0.0, 0.0], axis = [0.0, 0.0, 1.0] }
coordinates = [ { name = "q1", default = 0.0, min = -90.0, max = 90.0 } ]
[[body]]
name = "b"
parent = "a"
joint = { type = "hinge", centre = [0.0, -0.3, 0.0], axis = [1.0, 0.0, 0.0] }
coordinates = [ { name = "q2", default = 0.0, min = -90.0, max = 90.0 } ]
[[body]]
name = "c"
parent = "b"
joint = { type = "hinge", centre = [0.0, -0.55, 0.0], axis = [0.0, 0.0, 1.0] }
coordinates = [ { name = "q3", default = 0.0, min = -90.0, max = 90.0 } ]
[[coupler]]
name = "q3_follows"
dependent = "q3"
independent = ["q1", "q2"]
function = [
  { type = "linear", slope = 0.5, intercept = 0.1 },
  { type = "spline", x = [-1.5, 0.0, 0.7, 1.5], y = [0.2, 0.0, -0.3, 0.1] },
]
[[muscle]]
name = "across"
origin = { body = "base", point = [0.05, 0.02, 0.03] }
insertion = { body = "c", point = [0.04, -0.7, -0.02] }
"#;
    let m = file::from_str(text, "three.toml").unwrap();
    let (q1, q2, q3) = (m.coordinate("q1").unwrap(), m.coordinate("q2").unwrap(), m.coordinate("q3").unwrap());
    let k = &m.couplers[0];
    let mut q = m.default_pose();
    (q[q1], q[q2], q[q3]) = (0.4, -0.6, 9.0);
    m.complete(&mut q);
    let expected = 0.5 * 0.4 + 0.1 + k.terms[1].1.value(-0.6);
    assert!((q[q3] - expected).abs() < 1e-15, "{} vs {expected}", q[q3]);
    let line = &m.lines()[0];
    let length = |q: &[f64]| musclewrap::evaluate::evaluate_line(&m, line, q, &body_frames(&m, q)).length;
    let arms = musclewrap::evaluate::moment_arm::moment_arms(&m, line, &q, &body_frames(&m, &q), &[q1, q2]);
    for (i, &c) in [q1, q2].iter().enumerate() {
        let h = 1e-6;
        let (mut plus, mut minus) = (q.clone(), q.clone());
        plus[c] += h;
        minus[c] -= h;
        m.complete(&mut plus);
        m.complete(&mut minus);
        let fd = -(length(&plus) - length(&minus)) / (2.0 * h);
        assert!(
            (arms[i] - fd).abs() < 1e-7 * fd.abs().max(1e-3),
            "about {}: {} vs {fd}",
            m.coordinates[c].name,
            arms[i]
        );
    }
    let bad = text.replace(r#"independent = ["q1", "q2"]"#, r#"independent = ["q1"]"#);
    let e = file::from_str(&bad, "three.toml").unwrap_err().to_string();
    assert!(e.contains("2 function(s) for 1 independent coordinate(s)"), "{e}");
}

/// docs/model-format.md's own example, as written: it loads, has a default sweep, and its
/// triceps is an extensor (it lengthens with flexion: a negative moment arm about
/// elbow_flexion at every pose of the sweep), wrapping the back of the elbow from its onset on.
#[test]
fn the_format_documents_example_runs_and_its_triceps_extends() {
    let doc = include_str!("../docs/model-format.md");
    let example = doc.split("```toml\n").nth(1).and_then(|s| s.split("```").next()).unwrap();
    let m = file::from_str(example, "model-format.md").unwrap();
    assert_eq!(m.sweep.len(), 1);
    let line = &m.lines()[0];
    let c = m.sweep[0].coordinate;
    let (mut wrapped, mut first_wrap) = (0, None);
    for angle in m.sweep[0].values() {
        let mut q = m.default_pose();
        q[c] = angle;
        let frames = body_frames(&m, &q);
        let r = musclewrap::evaluate::evaluate_line(&m, line, &q, &frames);
        let arm = musclewrap::evaluate::moment_arm::moment_arms(&m, line, &q, &frames, &[c])[0];
        assert!(arm < 0.0, "at {:.0}°: moment arm {arm}", angle.to_degrees());
        if r.status == musclewrap::codes::Status::Wrapped {
            wrapped += 1;
            first_wrap.get_or_insert(angle.to_degrees());
            assert!((arm + 0.02).abs() < 1e-9, "wrapped at {:.0}°: {arm}", angle.to_degrees());
        }
    }
    assert!(wrapped > 20, "{wrapped} poses wrap");
    eprintln!("the example's triceps wraps from {first_wrap:?}°");
}

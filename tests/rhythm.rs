//! The shoulder rhythm (src/model/rhythm.rs, src/kinematics/rhythm.rs): its conventions held to
//! DAS3's own pose files, its angles to the regression's equations, the contact and the kept
//! ligament to their constraints, total moment arms to central differences of length along
//! the rhythm, and the pose rule (a driver in the poses moves the shoulder; joint coordinates
//! are taken as given).

use std::path::PathBuf;

use musclewrap::evaluate::evaluate_line;
use musclewrap::evaluate::moment_arm::moment_arms;
use musclewrap::kinematics::euler::{angles, compose};
use musclewrap::kinematics::{body_frames, complete_pose, PoseRule};
use musclewrap::model::rhythm::{CLAVICLE, SCAPULA};
use musclewrap::model::Axis::{X, Y, Z};
use musclewrap::model::{file, Model};

fn k2() -> Model {
    file::k2_shoulder().unwrap()
}

/// The pose of K2 at thoracohumeral (plane, elevation, axial) in degrees, by the rhythm.
fn rhythm_pose(model: &Model, hy: f64, hz: f64, hyy: f64) -> Vec<f64> {
    let r = model.rhythm.as_ref().unwrap();
    let mut q = model.default_pose();
    for (d, v) in r.drivers.iter().zip([hy, hz, hyy]) {
        q[*d] = v.to_radians();
    }
    let rule = PoseRule::new(model, &r.drivers);
    let outcome = complete_pose(model, &rule, &mut q).expect("the rhythm runs");
    assert!(outcome.converged, "the contact solve at {hy} {hz} {hyy}");
    q
}

/// DAS3's pose files (../shared/models/das3/poses, made with this regression and DAS3's rest
/// angles): the clavicle in the thorax Y-Z-X from SC, the scapula Y-Z-X from SC·AC, the humerus
/// Y-Z-Y from SC·AC·GH; read back, the regression gives every row's clavicle and scapula
/// angles within 1.4e-6° (101,039 rows; the 255 that hold every shoulder angle at 0 are not
/// rhythm poses).
#[test]
fn the_regression_and_its_conventions_are_das3s() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/models/das3/poses");
    if !dir.exists() {
        assert!(std::env::var("CI").map_or(true, |v| v != "true"), "{} is missing in CI", dir.display());
        eprintln!("SKIPPED: {} is not here", dir.display());
        return;
    }
    let (c0, s0) = ([-28.573324, 11.679804, 7.4820950], [32.047376, 10.669100, -10.320259]);
    let (mut rows, mut worst) = (0, 0.0f64);
    for entry in std::fs::read_dir(&dir).unwrap() {
        let text = std::fs::read_to_string(entry.unwrap().path()).unwrap();
        let body = text.split_once("endheader").unwrap().1;
        for line in body.lines().skip(2).filter(|l| !l.trim().is_empty()) {
            let v: Vec<f64> = line.split_whitespace().map(|x| x.parse().unwrap()).collect();
            let rad = |k: usize| [v[k].to_radians(), v[k + 1].to_radians(), v[k + 2].to_radians()];
            if v[4..13].iter().all(|&x| x == 0.0) {
                continue;
            }
            let c = compose([Y, Z, X], rad(4));
            let s = c * compose([Y, Z, X], rad(7));
            let h = s * compose([Y, Z, Y], rad(10));
            let [hy, hz, _] = angles(&h, [Y, Z, Y]).map(f64::to_degrees);
            let (cd, sd) = (angles(&c, [Y, Z, X]).map(f64::to_degrees), angles(&s, [Y, Z, X]).map(f64::to_degrees));
            for k in 0..2 {
                worst = worst.max((CLAVICLE[k].at(hy, hz, c0[k]) - cd[k]).abs());
            }
            for k in 0..3 {
                worst = worst.max((SCAPULA[k].at(hy, hz, s0[k]) - sd[k]).abs());
            }
            rows += 1;
        }
    }
    assert_eq!(rows, 101_039);
    assert!(worst < 1.4e-6, "worst {worst}°");
}

/// At several (Hy, Hz): the humerus's orientation in the thorax is the drivers', the clavicle's
/// Cy, Cz and the scapula's upward rotation Sz the regression's (rest angles K2's own, read at
/// the default pose), to 1e-9°; the contact moves only Sy and Sx.
#[test]
fn the_rhythm_gives_the_regressions_angles() {
    let model = k2();
    let r = model.rhythm.as_ref().unwrap();
    let rest = body_frames(&model, &model.default_pose());
    let orientation = |frames: &[musclewrap::frame::Frame], body: usize, bone: usize, seq| {
        angles(&(frames[r.bodies.thorax].axes.transpose() * frames[body].axes * r.axes[bone]), seq).map(f64::to_degrees)
    };
    let c0 = orientation(&rest, r.bodies.clavicle, 1, [Y, Z, X]);
    let s0 = orientation(&rest, r.bodies.scapula, 2, [Y, Z, X]);
    for (hy, hz, hyy) in
        [(35.0, 5.0, -35.0), (35.0, 60.0, -35.0), (0.0, 90.0, 10.0), (80.0, 40.0, -60.0), (20.0, 120.0, -20.0)]
    {
        let q = rhythm_pose(&model, hy, hz, hyy);
        let frames = body_frames(&model, &q);
        let h = orientation(&frames, r.bodies.humerus, 3, [Y, Z, Y]);
        for (a, b) in h.iter().zip([hy, hz, hyy]) {
            assert!((a - b).abs() < 1e-9, "humerus at {hy} {hz} {hyy}: {h:?}");
        }
        let c = orientation(&frames, r.bodies.clavicle, 1, [Y, Z, X]);
        assert!((c[0] - CLAVICLE[0].at(hy, hz, c0[0])).abs() < 1e-9, "Cy at {hy} {hz}: {c:?}");
        assert!((c[1] - CLAVICLE[1].at(hy, hz, c0[1])).abs() < 1e-9, "Cz at {hy} {hz}: {c:?}");
        let s = orientation(&frames, r.bodies.scapula, 2, [Y, Z, X]);
        assert!((s[1] - SCAPULA[1].at(hy, hz, s0[1])).abs() < 1e-9, "Sz at {hy} {hz}: {s:?}");
    }
}

/// Over the default sweep: TS and AI on their ellipsoids to 1e-9 of the thorax's size (they
/// come to 1e-13 mm), the conoid ligament at its measured length, and the solve converged.
#[test]
fn the_medial_border_stays_on_the_thorax_and_the_conoid_taut() {
    let model = k2();
    let r = model.rhythm.as_ref().unwrap();
    let rest = body_frames(&model, &model.default_pose());
    let conoid = |f: &[musclewrap::frame::Frame]| {
        (f[r.bodies.clavicle].to_parent(&r.keep.on_clavicle) - f[r.bodies.scapula].to_parent(&r.keep.on_scapula)).norm()
    };
    let contact = r.contact.as_ref().unwrap();
    let size = contact.radii.max();
    let radius = |f: &[musclewrap::frame::Frame], p| {
        let x = contact.axes.transpose() * (f[r.bodies.scapula].to_parent(p) - contact.centre);
        x.component_div(&contact.radii).norm()
    };
    let rule = PoseRule::new(&model, &r.drivers);
    for elevation in (5..=120).step_by(5) {
        let mut q = model.default_pose();
        q[r.drivers[1]] = (elevation as f64).to_radians();
        let outcome = complete_pose(&model, &rule, &mut q).unwrap();
        assert!(outcome.converged);
        assert!(outcome.distances.iter().all(|&d| d <= 1e-9 * size), "{elevation}: {:?}", outcome.distances);
        let f = body_frames(&model, &q);
        for (_, p) in &contact.points {
            let (now, then) = (radius(&f, p), radius(&rest, p));
            assert!(((now - then) * size).abs() <= 1e-9 * size, "{elevation}: {now} vs {then}");
        }
        assert!((conoid(&f) - conoid(&rest)).abs() < 1e-9, "{elevation}: conoid {} vs {}", conoid(&f), conoid(&rest));
    }
}

/// Moment arms about a driver are total derivatives along the rhythm: −dL/dθ with every
/// coordinate the rhythm drives moving with it, equal to central differences of every K2
/// line's length along the rhythm to 1e-6 relative (of the largest moment arm of the line).
#[test]
fn total_moment_arms_are_derivatives_along_the_rhythm() {
    let model = k2();
    let r = model.rhythm.as_ref().unwrap();
    let lines = model.lines();
    let h: f64 = 1e-5;
    for (hy, hz, hyy) in [(35.0, 20.0, -35.0), (35.0, 75.0, -35.0), (60.0, 110.0, -50.0)] {
        let q = rhythm_pose(&model, hy, hz, hyy);
        let frames = body_frames(&model, &q);
        for (k, &d) in r.drivers.iter().enumerate() {
            let mut at = [hy, hz, hyy];
            at[k] += h.to_degrees();
            let plus = rhythm_pose(&model, at[0], at[1], at[2]);
            at[k] -= 2.0 * h.to_degrees();
            let minus = rhythm_pose(&model, at[0], at[1], at[2]);
            let (fp, fm) = (body_frames(&model, &plus), body_frames(&model, &minus));
            for line in &lines {
                let ours = moment_arms(&model, line, &q, &frames, &[d])[0];
                let fd = -(evaluate_line(&model, line, &plus, &fp).length
                    - evaluate_line(&model, line, &minus, &fm).length)
                    / (2.0 * h);
                let scale = ours.abs().max(fd.abs()).max(1.0);
                let name = &model.muscles[line.muscle].name;
                assert!(
                    (ours - fd).abs() <= 1e-6 * scale,
                    "{name} about {} at {hy} {hz} {hyy}: {ours} vs {fd}",
                    model.coordinates[d].name
                );
            }
        }
    }
}

/// The pose rule: without a driver in the poses the rhythm does not run (the girdle stays as
/// given) and the drivers are read back from the joints; with one, a joint coordinate the
/// poses also give is kept as given.
#[test]
fn joint_coordinates_are_taken_as_given() {
    let model = k2();
    let r = model.rhythm.as_ref().unwrap();
    let gh = model.coordinate("gh_elevation").unwrap();
    let mut q = model.default_pose();
    q[gh] = 60f64.to_radians();
    assert!(complete_pose(&model, &PoseRule::new(&model, &[gh]), &mut q).is_none());
    for c in &r.driven[..6] {
        assert_eq!(q[*c], model.coordinates[*c].default, "{}", model.coordinates[*c].name);
    }
    // The humerus read back: elevated about 60° from the scapula as measured, so its
    // thoracohumeral elevation is of that order.
    let elevation = q[r.drivers[1]].to_degrees();
    assert!((40.0..80.0).contains(&elevation), "{elevation}");
    // A pose read back and completed again as given (every coordinate) is the same pose.
    let all: Vec<usize> = (0..model.coordinates.len()).collect();
    let mut again = q.clone();
    complete_pose(&model, &PoseRule::new(&model, &all), &mut again);
    assert_eq!(q, again);
    // A driver and a joint coordinate given: the rhythm moves the rest.
    let mut both = model.default_pose();
    both[r.drivers[1]] = 90f64.to_radians();
    both[gh] = 10f64.to_radians();
    complete_pose(&model, &PoseRule::new(&model, &[r.drivers[1], gh]), &mut both);
    assert_eq!(both[gh], 10f64.to_radians());
    assert!(both[r.driven[0]] != model.coordinates[r.driven[0]].default, "the clavicle moved");
}

mod common;

/// The full GPU kernel takes a coordinate that moves several joints (a rhythm's driver, a
/// coupler's coordinates) as one rigid motion per body: its moment arms equal the CPU's, about
/// K2's three drivers and a joint coordinate at rhythm poses, and about the coupled
/// coordinates of tests/data/opensim/elements.osim at its reference poses.
#[test]
fn coupled_moment_arms_on_the_gpu_match_the_cpu() {
    use musclewrap::evaluate::cpu::evaluate_reference;
    use musclewrap::evaluate::{DeviceChoice, Evaluator};
    use musclewrap::poses::{Grid, PoseSource};
    if common::gpu_or_skip("coupled_moment_arms_on_the_gpu_match_the_cpu").is_none() {
        return;
    }
    let k2 = k2();
    let r = k2.rhythm.as_ref().unwrap();
    let mut about = r.drivers.to_vec();
    about.push(k2.coordinate("gh_elevation").unwrap());
    let mut poses = Vec::new();
    for (hy, hz) in [(35.0, 10.0), (35.0, 70.0), (80.0, 110.0), (0.0, 45.0)] {
        poses.extend(rhythm_pose(&k2, hy, hz, -hy));
    }
    let (elements, _) = musclewrap::model::osim::load(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/opensim/elements.osim"),
        Default::default(),
    )
    .unwrap();
    let coupled: Vec<usize> = ["b_rot", "pin_q", "uni_x"].iter().map(|n| elements.coordinate(n).unwrap()).collect();
    let mut grid_poses = Vec::new();
    let axes = vec![musclewrap::poses::parse_grid_arg(&elements, "b_rot=-40:40:20").unwrap()];
    let mut source = PoseSource::Grid(Grid::new(&elements, axes));
    source.next_chunk(elements.coordinates.len(), 100, &mut grid_poses).unwrap();
    for q in grid_poses.chunks_exact_mut(elements.coordinates.len()) {
        elements.complete(q);
    }
    for (model, poses, about) in [(&k2, poses, about), (&elements, grid_poses, coupled)] {
        let lines = model.lines();
        let n = poses.len() / model.coordinates.len();
        let mut ev = Evaluator::new(model, lines.clone(), DeviceChoice::Gpu, 64, &about).unwrap();
        assert!(ev.on_gpu().iter().any(|&g| g), "{}: some lines on the GPU", model.name);
        let gpu = ev.evaluate(&poses, n).unwrap();
        let cpu = evaluate_reference(model, &lines, &poses, n, &about);
        let scale = musclewrap::output::check::model_scale(model);
        let on_gpu = ev.on_gpu();
        for (i, (g, c)) in gpu.moment_arms.iter().zip(&cpu.moment_arms).enumerate() {
            let line = (i / about.len()) % lines.len();
            if on_gpu[line] {
                assert!(
                    (g - c).abs() <= 2e-6 * scale,
                    "{}: line {line} about {}: {g} vs {c}",
                    model.name,
                    i % about.len()
                );
            }
        }
    }
}

/// Every K2 muscle's moment arm about thoracohumeral elevation along the default sweep (plane
/// 35°, axial rotation −35°, the rhythm), its mean over 60-90°, of the same sign as DAS3's along
/// the same rhythm (OpenSim 4.6: tools/das3_rhythm_reference.py) wherever DAS3's is clearly
/// non-zero (beyond 2 mm/rad): the signs the [A] mends of data/k2_shoulder.toml restored.
#[test]
fn k2_moment_arm_signs_agree_with_das3_along_the_rhythm() {
    use musclewrap::evaluate::{DeviceChoice, Evaluator};
    use musclewrap::poses::{Grid, PoseSource};
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/opensim/das3_rhythm_reference.json");
    let das3: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let (plane, axial) = (das3["plane"].as_f64().unwrap(), das3["axial"].as_f64().unwrap());
    let model = k2();
    let r = model.rhythm.as_ref().unwrap();
    assert_eq!(model.coordinates[r.drivers[0]].default.to_degrees().round(), plane);
    assert_eq!(model.coordinates[r.drivers[2]].default.to_degrees().round(), axial);
    let lines = model.lines();
    let elevation = model.sweep[0].coordinate;
    assert_eq!(elevation, r.drivers[1]);
    let mut ev = Evaluator::new(&model, lines.clone(), DeviceChoice::Cpu, 256, &[elevation]).unwrap();
    let mut source = PoseSource::Grid(Grid::new(&model, model.sweep.clone()));
    let mut sums: std::collections::HashMap<String, (f64, usize)> = Default::default();
    ev.run(&mut source, 256, |c| {
        for k in 0..c.batch.n_poses {
            let e = c.poses[k * model.coordinates.len() + elevation].to_degrees();
            if !(60.0 - 1e-9..=90.0 + 1e-9).contains(&e) {
                continue;
            }
            for (l, line) in lines.iter().enumerate() {
                let s = sums.entry(model.muscles[line.muscle].name.clone()).or_default();
                s.0 += c.batch.moment_arms[k * lines.len() + l];
                s.1 += 1;
            }
        }
        Ok(())
    })
    .unwrap();
    let das3_paths: Vec<&str> = das3["paths"].as_array().unwrap().iter().map(|p| p.as_str().unwrap()).collect();
    let elevations: Vec<f64> = das3["elevations"].as_array().unwrap().iter().map(|e| e.as_f64().unwrap()).collect();
    let das3_mean = |prefix: &str| {
        let of = |p: &str| {
            p == prefix
                || p.strip_prefix(prefix).is_some_and(|rest| {
                    rest.trim_start_matches('_').chars().all(|c| c.is_ascii_digit()) && !rest.is_empty()
                })
        };
        let (mut sum, mut n) = (0.0, 0);
        for (k, e) in elevations.iter().enumerate() {
            if (60.0..=90.0).contains(e) {
                for (m, _) in das3_paths.iter().enumerate().filter(|(_, p)| of(p)) {
                    sum += das3["moment_arms"][k][m].as_f64().unwrap() * 1000.0; // m → mm
                    n += 1;
                }
            }
        }
        assert!(n > 0, "no DAS3 path {prefix}");
        sum / n as f64
    };
    let pairs = [
        ("trapezius_scapular", "trap_scap"),
        ("trapezius_clavicular", "trap_clav"),
        ("levator_scapulae", "lev_scap"),
        ("rhomboids", "rhomboid"),
        ("pectoralis_minor", "pect_min"),
        ("serratus_anterior", "serr_ant"),
        ("deltoid_clavicular", "delt_clav"),
        ("deltoid_scapular", "delt_scap"),
        ("supraspinatus", "supra"),
        ("infraspinatus", "infra"),
        ("subscapularis", "subscap"),
        ("teres_minor", "ter_min"),
        ("teres_major", "ter_maj"),
        ("latissimus_dorsi", "lat_dorsi"),
        ("pectoralis_major_thoracic", "pect_maj_t"),
        ("pectoralis_major_clavicular", "pect_maj_c"),
        ("coracobrachialis", "coracobr"),
        ("biceps_long", "bic_l"),
        ("biceps_short", "bic_b"),
        ("triceps_long", "tric_long"),
    ];
    let mut compared = 0;
    for (k2_name, das3_name) in pairs {
        let (sum, n) = sums[k2_name];
        let (ours, theirs) = (sum / n as f64, das3_mean(das3_name));
        eprintln!("{k2_name:28} K2 {ours:7.1} mm/rad   DAS3 ({das3_name}) {theirs:7.1}");
        if theirs.abs() > 2.0 {
            compared += 1;
            assert_eq!(ours.signum(), theirs.signum(), "{k2_name}: K2 {ours:.1} mm/rad, DAS3 {theirs:.1}");
        }
    }
    assert!(compared >= 16, "{compared} muscles compared");
}

/// `musclewrap sweep` of K2 as a new user runs it, with `--joint-moment-arms`: the girdle moves
/// (at least three of the six SC and AC coordinates by more than 5°), the trapezius works (80 %
/// of its lines change length by more than 5 mm and have a moment arm above 1 mm/rad), the
/// contact holds (summary.json's constraints within 1e-9 mm, rhythm.npy per pose), the total
/// moment arms are the partial ones chained through the rhythm's rates, and poses.npy fed back
/// (every coordinate given: the rhythm does not run) reproduces the lengths.
#[test]
fn the_default_k2_sweep_moves_the_shoulder() {
    use common::read_npy;
    let out = std::env::temp_dir().join(format!("musclewrap-rhythm-{}", std::process::id()));
    let run = |args: &[&str], dir: &std::path::Path| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_musclewrap"))
            .args(["sweep", "--device", "cpu", "--quiet", "--no-plots", "--out"])
            .arg(dir)
            .args(args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(&["--joint-moment-arms"], &out);
    let model = k2();
    let r = model.rhythm.as_ref().unwrap();
    let (_, pshape, poses) = read_npy(&out.join("poses.npy"));
    let (n, nc) = (pshape[0], pshape[1]);
    assert_eq!((n, nc), (116, model.coordinates.len()));
    let column = |c: usize| (0..n).map(|k| poses[k * nc + c]).collect::<Vec<f64>>();
    let range = |v: &[f64]| {
        v.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - v.iter().cloned().fold(f64::INFINITY, f64::min)
    };
    let girdle_moved = r.driven[..6].iter().filter(|&&c| range(&column(c)) > 5.0).count();
    assert!(girdle_moved >= 3, "{girdle_moved} of the SC and AC coordinates move more than 5°");
    let (_, _, lengths) = read_npy(&out.join("lengths.npy"));
    let (_, _, arms) = read_npy(&out.join("moment_arms.npy"));
    let lines = model.lines();
    let nl = lines.len();
    let trapezius: Vec<usize> =
        (0..nl).filter(|&l| model.muscles[lines[l].muscle].name.starts_with("trapezius")).collect();
    let working = trapezius
        .iter()
        .filter(|&&l| {
            let ls: Vec<f64> = (0..n).map(|k| lengths[k * nl + l]).collect();
            range(&ls) > 5.0 && (0..n).any(|k| arms[k * nl + l].abs() > 1.0)
        })
        .count();
    assert!(working * 10 >= trapezius.len() * 8, "{working} of {} trapezius lines work", trapezius.len());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let constraints = summary["constraints"].as_array().unwrap();
    assert_eq!(constraints.len(), 2);
    for c in constraints {
        assert!(c["max_distance"].as_f64().unwrap() <= 1e-9, "{c}");
    }
    let (_, rshape, _) = read_npy(&out.join("rhythm.npy"));
    assert_eq!(rshape, [n, 4]);
    // Total = Σ partial × rate.
    let (_, jshape, joint) = read_npy(&out.join("joint_moment_arms.npy"));
    assert_eq!(jshape, [n, nl, 9]);
    for k in [0, 40, 100] {
        let q: Vec<f64> = (0..nc).map(|c| model.coordinates[c].from_file(poses[k * nc + c])).collect();
        let rates = musclewrap::kinematics::rhythm::driver_rates(&model, r, &q);
        for l in 0..nl {
            let chained: f64 = (0..9).map(|j| joint[(k * nl + l) * 9 + j] * rates[j][1]).sum();
            let total = arms[k * nl + l];
            assert!((chained - total).abs() <= 1e-6 * total.abs().max(1.0), "pose {k} line {l}: {chained} vs {total}");
        }
    }
    // poses.npy back in: the same lengths, to what poses.npy's rounding to 1e-9° moves them
    // (each angle by at most 8.7e-12 rad, at levers under 400 mm over nine joint angles: 3e-8
    // mm), and to the geodesic solve's tolerance over the thorax ellipsoid.
    let again = out.join("again");
    run(&["--poses", out.join("poses.npy").to_str().unwrap()], &again);
    let (_, _, lengths_again) = read_npy(&again.join("lengths.npy"));
    for (i, (a, b)) in lengths.iter().zip(&lengths_again).enumerate() {
        let iterative = lines[i % nl].obstacle_set(&model).contains("ellipsoid");
        let tolerance = if iterative { 1e-9 * a } else { 0.0 } + 3e-8;
        assert!(
            (a - b).abs() <= tolerance,
            "{} at pose {}: {a} vs {b}",
            model.muscles[lines[i % nl].muscle].name,
            i / nl
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

//! The embedded K2 shoulder of van der Helm et al. (1992): loads with no file, its lines have
//! the counts the issue asks for, its attachments are the tables' numbers, none of its lines is
//! ever inside an obstacle over the default sweep, and every muscle Table 1 says wraps does.

mod common;

use std::collections::BTreeMap;

use musclewrap::codes;
use musclewrap::evaluate::cpu::evaluate_reference;
use musclewrap::evaluate::{DeviceChoice, Evaluator};
use musclewrap::model::{file, Attachment, Model};
use musclewrap::poses::{Grid, PoseSource};
use nalgebra::Vector3;

fn k2() -> Model {
    file::k2_shoulder().expect("the embedded K2 model loads")
}

/// The poses of K2's default sweep, completed as a sweep completes them (the rhythm).
fn default_sweep(m: &Model) -> (Vec<f64>, usize) {
    grid_poses(m, m.sweep.clone())
}

/// The poses of a grid over `axes`, completed by the pose rule.
fn grid_poses(m: &Model, axes: Vec<musclewrap::model::GridAxis>) -> (Vec<f64>, usize) {
    let rule = musclewrap::kinematics::PoseRule::new(m, &axes.iter().map(|a| a.coordinate).collect::<Vec<_>>());
    let mut source = PoseSource::Grid(Grid::new(m, axes));
    let mut poses = Vec::new();
    let n = source.next_chunk(m.coordinates.len(), usize::MAX, &mut poses).unwrap();
    for q in poses.chunks_exact_mut(m.coordinates.len()) {
        musclewrap::kinematics::complete_pose(m, &rule, q);
    }
    (poses, n)
}

#[test]
fn k2_has_the_line_counts_and_the_default_sweep() {
    let m = k2();
    assert_eq!(m.units.as_str(), "mm");
    let count = |name: &str| m.muscles.iter().find(|x| x.name == name).unwrap_or_else(|| panic!("no {name}")).lines;
    assert_eq!(count("trapezius_scapular"), 20, "Fig. 8: 20 lines for the scapular part of trapezius");
    for name in [
        "serratus_anterior",
        "deltoid_clavicular",
        "deltoid_scapular",
        "supraspinatus",
        "infraspinatus",
        "subscapularis",
        "teres_major",
        "latissimus_dorsi",
        "biceps_long",
        "costoclavicular_ligament",
        "conoid_ligament",
        "trapezoid_ligament",
    ] {
        assert!(count(name) >= 1, "{name}");
    }
    // The default sweep: thoracohumeral elevation by the rhythm, 5° to 120° in the plane 35°.
    assert_eq!(m.sweep.len(), 1);
    assert_eq!(m.coordinates[m.sweep[0].coordinate].name, "th_elevation");
    let plane = m.coordinate("th_plane_of_elevation").unwrap();
    assert_eq!(m.coordinates[plane].default.to_degrees().round(), 35.0);
    assert!(m.sweep[0].values().all(|v| v.to_degrees() >= 4.9));
    assert_eq!(m.sweep[0].len(), 116);
}

fn line_of(m: &Model, muscle: &str, which: &str) -> [Vec<f64>; 3] {
    let mu = m.muscles.iter().find(|x| x.name == muscle).unwrap();
    let a = if which == "origin" { &mu.origin } else { &mu.insertion };
    match a {
        Attachment::Line { coefficients, .. } => coefficients.clone(),
        other => panic!("{muscle} {which}: {other:?}"),
    }
}

/// Polynomial attachment lines that the OCR kept whole, coefficient by coefficient.
#[test]
fn k2_attachment_polynomials_reproduce_the_tables() {
    let m = k2();
    assert_eq!(
        line_of(&m, "trapezius_scapular", "insertion"),
        [vec![104.1, 58.3], vec![13.2, 46.1], vec![162.5, -67.4]],
        "Table 4 m_trap_i"
    );
    assert_eq!(
        line_of(&m, "deltoid_clavicular", "origin"),
        [vec![109.6, 48.9], vec![53.7, 5.4], vec![56.6, 10.6]],
        "Table 3 m_delt_o"
    );
    assert_eq!(
        line_of(&m, "deltoid_scapular", "origin"),
        [vec![120.1, 39.9, 275.2, -262.1], vec![7.9, 88.2, -60.7, 22.5], vec![152.2, -71.3, -21.8, -1.4]],
        "Table 4 m_delt_o"
    );
    let sub = line_of(&m, "subscapularis", "insertion");
    assert_eq!(sub, [vec![147.5, 2.5], vec![4.7, 25.9], vec![44.8, 3.6]], "Table 5 m_subsc_i");
    let lat = line_of(&m, "latissimus_dorsi", "insertion");
    assert_eq!(lat, [vec![172.9, -12.1], vec![-41.0, 44.8], vec![52.5, -7.2]], "Table 5 m_lat_dor_i");
}

/// Each muscle's origin and insertion sit on the bones the tables put them on.
#[test]
fn k2_lines_start_and_end_on_the_right_bodies() {
    let m = k2();
    let expect: BTreeMap<&str, (&str, &str)> = [
        ("trapezius_scapular", ("thorax", "scapula")),
        ("levator_scapulae", ("thorax", "scapula")),
        ("rhomboids", ("thorax", "scapula")),
        ("pectoralis_minor", ("thorax", "scapula")),
        ("serratus_anterior", ("thorax", "scapula")),
        ("deltoid_clavicular", ("clavicula", "humerus")),
        ("deltoid_scapular", ("scapula", "humerus")),
        ("supraspinatus", ("scapula", "humerus")),
        ("infraspinatus", ("scapula", "humerus")),
        ("subscapularis", ("scapula", "humerus")),
        ("teres_minor", ("scapula", "humerus")),
        ("teres_major", ("scapula", "humerus")),
        ("latissimus_dorsi", ("thorax", "humerus")),
        ("pectoralis_major_thoracic", ("thorax", "humerus")),
        ("pectoralis_major_clavicular", ("clavicula", "humerus")),
        ("costoclavicular_ligament", ("thorax", "clavicula")),
        ("conoid_ligament", ("clavicula", "scapula")),
        ("trapezoid_ligament", ("clavicula", "scapula")),
    ]
    .into_iter()
    .collect();
    for line in m.lines() {
        let name = m.muscles[line.muscle].name.as_str();
        let Some((o, i)) = expect.get(name) else { continue };
        let (bo, bi) = line.end_bodies();
        let got = (m.bodies[bo].name.as_str(), m.bodies[bi].name.as_str());
        // A ligament has no direction: either end may be listed first.
        let ok = got == (*o, *i) || (name.ends_with("_ligament") && got == (*i, *o));
        assert!(ok, "{name}: {got:?}, expected {:?}", (o, i));
    }
}

/// Over the default sweep no line is ever inside an obstacle, no NaN, and every muscle Table 1
/// says wraps does over part of the sweep, every iterative solve converges. Prints the fraction of
/// poses at which each muscle wraps.
#[test]
fn k2_table_1_muscles_wrap_over_the_default_sweep_and_none_is_inside() {
    let m = k2();
    let lines = m.lines();
    let (poses, n) = default_sweep(&m);
    let batch = evaluate_reference(&m, &lines, &poses, n, &[]);
    let mut wraps: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    for k in 0..n {
        for (l, line) in lines.iter().enumerate() {
            let i = k * lines.len() + l;
            let name = &m.muscles[line.muscle].name;
            assert!(batch.lengths[i].is_finite() && batch.lengths[i] > 0.0, "{name} line {l} pose {k}");
            assert_ne!(batch.status[i], 2, "{name} line {l} inside its obstacle at pose {k}");
            let e = wraps.entry(name.clone()).or_default();
            e.0 += (batch.status[i] == 1) as usize;
            e.1 += 1;
            assert_eq!(batch.flags[i] & codes::NOT_CONVERGED, 0, "{name} line {l} pose {k}: a solve did not converge");
        }
    }
    for (name, (w, t)) in &wraps {
        eprintln!("{name:32} wraps at {:5.1}% of line-poses", 100.0 * *w as f64 / *t as f64);
    }
    let frac = |names: &[&str]| {
        let (w, t) = names.iter().fold((0, 0), |(w, t), n| {
            let (a, b) = wraps[*n];
            (w + a, t + b)
        });
        w as f64 / t as f64
    };
    // Table 1: deltoid (sphere), rotator cuff (humeral head), pectoralis major, latissimus, teres
    // major (humeral shaft). The pectoralis major counts as one muscle over its two parts. The
    // supraspinatus's line comes down onto the top of the head where Table 5 puts its insertion
    // and does not reach the head (data/k2_shoulder.toml): it is straight over the sweep.
    assert_eq!(frac(&["supraspinatus"]), 0.0);
    for group in [
        &["deltoid_clavicular"][..],
        &["deltoid_scapular"],
        &["infraspinatus"],
        &["subscapularis"],
        &["pectoralis_major_thoracic", "pectoralis_major_clavicular"],
        &["latissimus_dorsi"],
        &["teres_major"],
        &["serratus_anterior"],
    ] {
        let f = frac(group);
        assert!(f > 0.0, "{group:?} never wraps over the default sweep");
    }
}

/// The GPU path across the K2 sweep: lengths within max(1e-5 L, 1e-6 × model scale) of the f64
/// reference, status equal except at the onset (counted), no NaN.
#[test]
fn k2_sweep_on_the_gpu_matches_the_reference() {
    if common::gpu_or_skip("k2_sweep_on_the_gpu_matches_the_reference").is_none() {
        return;
    }
    let m = k2();
    let lines = m.lines();
    let swept = vec![m.sweep[0].coordinate];
    let mut ev = Evaluator::new(&m, lines.clone(), DeviceChoice::Gpu, 64, &swept).unwrap();
    let on_gpu = ev.on_gpu();
    assert!(on_gpu.iter().filter(|&&g| g).count() > 40, "most K2 lines run on the GPU");
    let mut source = PoseSource::Grid(Grid::new(&m, m.sweep.clone()));
    let (mut got, mut poses, mut arms) = (Vec::new(), Vec::new(), Vec::new());
    let n = ev
        .run(&mut source, 64, |c| {
            got.extend(c.batch.lengths.iter().zip(&c.batch.status).map(|(&l, &s)| (l, s)));
            poses.extend_from_slice(c.poses);
            arms.extend_from_slice(&c.batch.moment_arms);
            Ok(())
        })
        .unwrap();
    let reference = evaluate_reference(&m, &lines, &poses, n, &swept);
    let scale = musclewrap::output::check::model_scale(&m);
    let (mut flips, mut worst, mut worst_arm) = (0, 0.0f64, 0.0f64);
    for (i, &(l, s)) in got.iter().enumerate() {
        assert!(l.is_finite(), "NaN at {i}");
        let (r, rs) = (reference.lengths[i], reference.status[i]);
        if s != rs {
            flips += 1;
            assert!(
                (l - r).abs() <= musclewrap::output::check::length_tolerance(r, scale) * 10.0,
                "status flip with a length jump at {i}: {l} vs {r}"
            );
            continue;
        }
        assert!(
            (l - r).abs() <= musclewrap::output::check::length_tolerance(r, scale),
            "eval {i} ({}): {l} vs {r}",
            m.muscles[lines[i % lines.len()].muscle].name
        );
        worst = worst.max((l - r).abs() / r);
        worst_arm = worst_arm.max((arms[i] - reference.moment_arms[i]).abs());
        assert!(
            (arms[i] - reference.moment_arms[i]).abs() < 1e-3,
            "moment arm at {i}: {} vs {}",
            arms[i],
            reference.moment_arms[i]
        );
    }
    eprintln!("K2 on the GPU: {} evaluations, {flips} status flips at onset, worst relative length error {worst:.2e}, worst moment arm error {worst_arm:.2e} mm", got.len());
    assert!(flips * 100 < got.len());
}

/// The serratus anterior over the thorax ellipsoid as the scapula moves (each AC and SC
/// coordinate over its whole range, 0.25 degree steps, the others at their defaults): finite,
/// converged, `inside` exactly where the insertion has gone into the thorax (at the ends of the
/// assumed AC and SC ranges), no jump elsewhere (each step's change of length within a few times
/// its neighbours'), and the analytic moment arms equal to central differences.
#[test]
fn k2_serratus_lines_are_smooth_as_the_scapula_moves() {
    let m = k2();
    let lines: Vec<_> = m.lines().into_iter().filter(|l| m.muscles[l.muscle].name == "serratus_anterior").collect();
    let (mut wrapped, mut inside, mut total) = (0, 0, 0);
    let thorax = m.obstacles.iter().position(|o| o.name == "thorax_ellipsoid").unwrap();
    for name in ["ac_protraction", "ac_downward_rotation", "ac_posterior_tilt", "sc_protraction", "sc_depression"] {
        let c = m.coordinate(name).unwrap();
        let (lo, hi) = (m.coordinates[c].min, m.coordinates[c].max);
        let n = ((hi - lo).to_degrees() / 0.25).round() as usize;
        let steps: Vec<f64> = (0..=n).map(|k| lo + (hi - lo) * k as f64 / n as f64).collect();
        let mut q: Vec<f64> = m.coordinates.iter().map(|x| x.default).collect();
        for (l, line) in lines.iter().enumerate() {
            let mut lengths = Vec::new();
            for &v in &steps {
                q[c] = v;
                let frames = musclewrap::kinematics::body_frames(&m, &q);
                let r = musclewrap::evaluate::evaluate_line(&m, line, &q, &frames);
                let at = format!("{name} = {:.2} deg, line {l}", v.to_degrees());
                assert!(r.length.is_finite(), "{at}");
                assert_eq!(r.flags & codes::NOT_CONVERGED, 0, "{at}: not converged");
                let (_, p, s) = musclewrap::kinematics::bounding_points_in_obstacle_frames(&m, line, &q)
                    .into_iter()
                    .find(|b| b.0 == thorax)
                    .unwrap();
                let radii = Vector3::new(153.0, 404.2, 130.0);
                let deep = |x: &Vector3<f64>| x.component_div(&radii).norm() < 1.0 - 1e-9;
                assert_eq!(r.status == musclewrap::Status::Inside, deep(&p) || deep(&s), "{at}");
                wrapped += (r.status == musclewrap::Status::Wrapped) as usize;
                inside += (r.status == musclewrap::Status::Inside) as usize;
                total += 1;
                lengths.push((r.length, r.status));
            }
            let d: Vec<f64> = lengths.windows(2).map(|w| w[1].0 - w[0].0).collect();
            let largest = d.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            for k in 1..d.len() - 1 {
                if lengths[k - 1..k + 3].iter().any(|x| x.1 == musclewrap::Status::Inside) {
                    continue;
                }
                let around = d[k - 1].abs().max(d[k + 1].abs());
                assert!(
                    d[k].abs() <= 3.0 * around + 1e-3 * largest,
                    "{name} line {l}: a jump of {} mm at {:.2} deg",
                    d[k],
                    steps[k].to_degrees()
                );
            }
            q[c] = 0.5 * (lo + hi);
            let frames = musclewrap::kinematics::body_frames(&m, &q);
            let a = musclewrap::evaluate::moment_arm::moment_arms(&m, line, &q, &frames, &[c])[0];
            let f = musclewrap::evaluate::moment_arm::moment_arms_fd(&m, line, &q, &[c], 1e-5)[0];
            assert!((a - f).abs() < 1e-3 * a.abs().max(1.0), "{name} line {l}: analytic {a} vs differences {f}");
            q[c] = m.coordinates[c].default;
        }
    }
    eprintln!("serratus: {wrapped} of {total} line-poses wrapped, {inside} inside");
    assert!(wrapped > total / 2);
}

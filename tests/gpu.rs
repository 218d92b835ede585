//! The WGSL kernels held to their CPU twins in src/wrap/, case by case, on the same
//! f32-quantised inputs, and the shader/Rust layouts held to each other.

mod common;

use common::cases::{self, Set};
use common::{gpu_of, gpu_or_skip, point, rng};
use musclewrap::evaluate::gpu::cases::{CasePipelines, Entry};
use musclewrap::evaluate::gpu::layout::{
    GpuCase, GpuCaseOut, GpuFrame, GpuGroup, GpuLeanParams, GpuLine, GpuParams, GpuPiece, GpuPoint, GpuRigid,
    KIND_CYLINDER, KIND_SPHERE,
};
use musclewrap::evaluate::gpu::{shaders, BackendChoice, GpuContext};
use musclewrap::wrap::{cylinder, sphere, tangency};
use musclewrap::Status;
use nalgebra::{Vector2, Vector3};
use rand::Rng;
use wgpu::naga;

fn module(kernel: &shaders::Kernel) -> naga::Module {
    naga::front::wgsl::parse_str(&kernel.source)
        .unwrap_or_else(|e| panic!("{}: {}", kernel.name, e.emit_to_string(&kernel.source)))
}

#[test]
fn every_kernel_parses_and_validates_without_a_gpu() {
    for kernel in shaders::all() {
        let m = module(&kernel);
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
            .validate(&m)
            .unwrap_or_else(|e| panic!("{}: {}", kernel.name, e.emit_to_string(&kernel.source)));
        for entry in kernel.entry_points {
            assert!(m.entry_points.iter().any(|e| e.name == *entry), "{}: no entry point {entry}", kernel.name);
        }
    }
}

/// Each WGSL struct's size and member offsets equal its Rust twin's.
#[test]
fn wgsl_structs_match_their_rust_twins() {
    use std::mem::{offset_of, size_of};
    type Fields = Vec<(&'static str, usize)>;
    let expect: [(&str, usize, Fields); 11] = [
        (
            "Frame",
            size_of::<GpuFrame>(),
            vec![
                ("x", offset_of!(GpuFrame, x)),
                ("y", offset_of!(GpuFrame, y)),
                ("z", offset_of!(GpuFrame, z)),
                ("origin", offset_of!(GpuFrame, origin)),
            ],
        ),
        (
            "Case",
            size_of::<GpuCase>(),
            vec![
                ("kind", offset_of!(GpuCase, kind)),
                ("radius", offset_of!(GpuCase, radius)),
                ("p", offset_of!(GpuCase, p)),
                ("s", offset_of!(GpuCase, s)),
            ],
        ),
        (
            "CaseOut",
            size_of::<GpuCaseOut>(),
            vec![
                ("length", offset_of!(GpuCaseOut, length)),
                ("status", offset_of!(GpuCaseOut, status)),
                ("q", offset_of!(GpuCaseOut, q)),
                ("t", offset_of!(GpuCaseOut, t)),
            ],
        ),
        (
            "Params",
            size_of::<GpuParams>(),
            vec![
                ("n_poses", offset_of!(GpuParams, n_poses)),
                ("n_lines", offset_of!(GpuParams, n_lines)),
                ("n_bodies", offset_of!(GpuParams, n_bodies)),
                ("n_moments", offset_of!(GpuParams, n_moments)),
            ],
        ),
        (
            "LineDesc",
            size_of::<GpuLine>(),
            vec![
                ("first_point", offset_of!(GpuLine, first_point)),
                ("n_points", offset_of!(GpuLine, n_points)),
                ("wrap_after", offset_of!(GpuLine, wrap_after)),
                ("kind", offset_of!(GpuLine, kind)),
                ("obstacle_body", offset_of!(GpuLine, obstacle_body)),
                ("radius", offset_of!(GpuLine, radius)),
                ("frame", offset_of!(GpuLine, frame)),
            ],
        ),
        ("Point", size_of::<GpuPoint>(), vec![("p", offset_of!(GpuPoint, p)), ("body", offset_of!(GpuPoint, body))]),
        (
            "LeanParams",
            size_of::<GpuLeanParams>(),
            vec![
                ("n_poses", offset_of!(GpuLeanParams, n_poses)),
                ("n_groups", offset_of!(GpuLeanParams, n_groups)),
                ("frames_per_pose", offset_of!(GpuLeanParams, frames_per_pose)),
            ],
        ),
        (
            "Rigid",
            size_of::<GpuRigid>(),
            vec![("x", offset_of!(GpuRigid, x)), ("y", offset_of!(GpuRigid, y)), ("z", offset_of!(GpuRigid, z))],
        ),
        ("Piece", size_of::<GpuPiece>(), vec![("p", offset_of!(GpuPiece, p)), ("s", offset_of!(GpuPiece, s))]),
        (
            "Group",
            size_of::<GpuGroup>(),
            vec![
                ("frame_p", offset_of!(GpuGroup, frame_p)),
                ("frame_s", offset_of!(GpuGroup, frame_s)),
                ("kind", offset_of!(GpuGroup, kind)),
                ("end", offset_of!(GpuGroup, end)),
            ],
        ),
        ("Wrap", 0, vec![]),
    ];
    let mut seen = std::collections::BTreeSet::new();
    let mut checked_on_surface = 0;
    for kernel in shaders::all() {
        let m = module(&kernel);
        for (_, ty) in m.types.iter() {
            let (Some(name), naga::TypeInner::Struct { members, span }) = (&ty.name, &ty.inner) else { continue };
            let Some((_, size, fields)) = expect.iter().find(|(n, _, _)| n == name) else { continue };
            if *size == 0 {
                continue; // function-local, never in a buffer
            }
            assert_eq!(*span as usize, *size, "{}: size of {name}", kernel.name);
            for (field, offset) in fields {
                let m = members
                    .iter()
                    .find(|m| m.name.as_deref() == Some(*field))
                    .unwrap_or_else(|| panic!("{name}.{field} missing"));
                assert_eq!(m.offset as usize, *offset, "{}: offset of {name}.{field}", kernel.name);
            }
            seen.insert(name.clone());
        }
        // Shared constants equal the Rust side's (src/codes.rs, src/evaluate/gpu/layout.rs).
        use musclewrap::Status;
        for (name, value) in [
            ("KIND_SPHERE", KIND_SPHERE),
            ("KIND_CYLINDER", KIND_CYLINDER),
            ("STATUS_STRAIGHT", Status::Straight.code() as u32),
            ("STATUS_WRAPPED", Status::Wrapped.code() as u32),
            ("STATUS_INSIDE", Status::Inside.code() as u32),
            ("FLAG_PIERCES", musclewrap::codes::PIERCES as u32),
        ] {
            let c = m
                .constants
                .iter()
                .find(|(_, c)| c.name.as_deref() == Some(name))
                .unwrap_or_else(|| panic!("{name} missing"))
                .1;
            let naga::Expression::Literal(naga::Literal::U32(v)) = m.global_expressions[c.init] else {
                panic!("{name} is not a u32 literal")
            };
            assert_eq!(v, value, "{name}");
        }
        // The kernels with the tangency module: its on-surface margin is the reference's.
        let on_surface = m.constants.iter().find(|(_, c)| c.name.as_deref() == Some("ON_SURFACE")).map(|(_, c)| c.init);
        if let Some(init) = on_surface {
            let naga::Expression::Literal(naga::Literal::F32(v)) = m.global_expressions[init] else {
                panic!("ON_SURFACE is not an f32 literal")
            };
            assert_eq!(v, musclewrap::wrap::tangency::ON_SURFACE as f32, "ON_SURFACE");
            checked_on_surface += 1;
        }
    }
    assert_eq!(checked_on_surface, 2, "ON_SURFACE in the cases and full kernels");
    // Every struct that lives in a buffer was found in some kernel and checked.
    let buffered: std::collections::BTreeSet<String> =
        expect.iter().filter(|e| e.1 > 0).map(|e| e.0.to_string()).collect();
    assert_eq!(seen, buffered, "structs checked");
    // The lean kernel's marker of an end point given in its piece's frame.
    let m = module(&shaders::lean(shaders::LeanPieces::Storage));
    let (_, c) = m.constants.iter().find(|(_, c)| c.name.as_deref() == Some("FIXED")).expect("FIXED");
    assert!(
        matches!(m.global_expressions[c.init], naga::Expression::Literal(naga::Literal::U32(v)) if v == musclewrap::evaluate::gpu::lean::FIXED),
        "FIXED differs"
    );
}

fn q32(v: Vector3<f64>) -> Vector3<f64> {
    v.map(|c| c as f32 as f64)
}

fn case(kind: u32, r: f64, p: Vector3<f64>, s: Vector3<f64>) -> GpuCase {
    let v = |x: Vector3<f64>| [x.x as f32, x.y as f32, x.z as f32, 0.0];
    GpuCase { kind, radius: r as f32, _pad: [0; 2], p: v(p), s: v(s) }
}

fn v3(a: [f32; 4]) -> Vector3<f64> {
    Vector3::new(a[0] as f64, a[1] as f64, a[2] as f64)
}

/// Length tolerance of the GPU against the f64 reference on the same f32 inputs, for coordinates
/// of order `scale`: max(1e-5 L, 1e-6 scale) (issue 4).
fn length_tol(length: f64, scale: f64) -> f64 {
    (1e-5 * length).max(1e-6 * scale)
}

#[test]
fn tangency_kernel_matches_tangency_rs() {
    let Some(ctx) = gpu_or_skip("tangency_kernel_matches_tangency_rs") else { return };
    let pipes = CasePipelines::new(&ctx).unwrap();
    let mut rng = rng(21);
    let mut input = Vec::new();
    for _ in 0..20_000 {
        let r: f64 = rng.random_range(0.2..2.0) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        input.push(case(KIND_CYLINDER, r, q32(point(&mut rng, 4.0)), q32(point(&mut rng, 4.0))));
    }
    let out = pipes.run(&ctx, Entry::Tangency, &input).unwrap();
    let (mut worst, mut near) = (0.0f64, 0);
    for (c, o) in input.iter().zip(&out) {
        let (p, s, r) =
            (Vector2::new(c.p[0] as f64, c.p[1] as f64), Vector2::new(c.s[0] as f64, c.s[1] as f64), c.radius as f64);
        let (q, t) = (tangency::tangent_from_start(p, r), tangency::tangent_to_end(s, r));
        let gpu_ok = (o.q[2] == 1.0, o.t[2] == 1.0);
        // Ok flags differ only within f32 rounding of the surface.
        if (q.is_some(), t.is_some()) != gpu_ok {
            assert!((p.norm() - r.abs()).abs() < 1e-6 || (s.norm() - r.abs()).abs() < 1e-6, "{c:?} {o:?}");
            continue;
        }
        let (Some(q), Some(t)) = (q, t) else { continue };
        let (gq, gt) = (Vector2::new(o.q[0] as f64, o.q[1] as f64), Vector2::new(o.t[0] as f64, o.t[1] as f64));
        // f32 loses about sqrt(eps) in a tangent point near grazing (ρ → |R|).
        let grazing = ((p.norm() - r.abs()) / r.abs()).min((s.norm() - r.abs()) / r.abs());
        let tol = if grazing < 1e-3 { 3e-3 * r.abs() } else { 2e-5 * p.norm().max(s.norm()) };
        let err = (gq - q).norm().max((gt - t).norm());
        assert!(err <= tol, "{c:?}: tangent points off by {err}");
        worst = worst.max(err / r.abs());
        match (tangency::wrap_angle(q, t, r), o.length) {
            (Some(a), g) if g >= 0.0 => assert!((a - g as f64).abs() < 1e-4, "{c:?}: angle {a} vs {g}"),
            (None, g) if g < 0.0 => {}
            (a, g) => {
                // Only near 0° or 180°, within f32 rounding.
                let swept = tangency::swept_angle(q, t, r);
                assert!(
                    swept < 1e-3 || (swept - std::f64::consts::PI).abs() < 1e-3 || swept > std::f64::consts::TAU - 1e-3,
                    "{c:?}: {a:?} vs {g}"
                );
                near += 1;
            }
        }
    }
    eprintln!("tangency: worst tangent-point error {worst:.2e} R, {near} wrap decisions within rounding of 0°/180°");
}

/// Random sphere and cylinder cases on the same f32 inputs: lengths within
/// max(1e-5 L, 1e-6 scale), status equal except within a small margin of the (A.2) threshold
/// (counted), contact points within a measured tolerance, never a NaN.
#[test]
fn sphere_and_cylinder_kernels_match_their_cpu_twins() {
    let Some(ctx) = gpu_or_skip("sphere_and_cylinder_kernels_match_their_cpu_twins") else { return };
    let pipes = CasePipelines::new(&ctx).unwrap();
    let mut rng = rng(22);
    let mut input = Vec::new();
    for i in 0..40_000 {
        let kind = if i % 2 == 0 { KIND_SPHERE } else { KIND_CYLINDER };
        let r: f64 =
            rng.random_range(0.2..2.0) * if kind == KIND_CYLINDER && rng.random_bool(0.5) { -1.0 } else { 1.0 };
        input.push(case(kind, r, q32(point(&mut rng, 4.0)), q32(point(&mut rng, 4.0))));
    }
    let out = pipes.run(&ctx, Entry::Wrap, &input).unwrap();
    let scale = 4.0;
    let (mut flips, mut wrapped, mut worst_len, mut worst_point) = (0, 0, 0.0f64, 0.0f64);
    for (c, o) in input.iter().zip(&out) {
        assert!(o.length.is_finite() && o.q.iter().chain(&o.t).all(|x| x.is_finite()), "NaN from the GPU: {c:?} {o:?}");
        let (p, s, r) = (v3(c.p), v3(c.s), c.radius as f64);
        let w = if c.kind == KIND_SPHERE { sphere::wrap_sphere(r, p, s) } else { cylinder::wrap_cylinder(r, p, s) };
        let status = musclewrap::Status::from_code((o.status & 0xff) as u8).unwrap();
        if status != w.status {
            // Allowed only where the reference's decision is within a margin of its threshold:
            // the arc is nearly 0 or nearly 180°, or a bounding point nearly on the surface.
            let arc = if w.status == Status::Wrapped { w.segments()[1] } else { 0.0 };
            let near_surface = |x: Vector3<f64>| {
                let rho = if c.kind == KIND_SPHERE { x.norm() } else { x.xy().norm() };
                (rho - r.abs()).abs() < 1e-5 * r.abs()
            };
            let near = arc < 2e-3 * r.abs()
                || (arc - std::f64::consts::PI * r.abs()).abs() < 2e-3 * r.abs()
                || near_surface(p)
                || near_surface(s)
                || w.status == Status::Straight;
            assert!(near, "status {status:?} vs {:?} away from the threshold: {c:?} {w:?}", w.status);
            flips += 1;
            continue;
        }
        let err = (o.length as f64 - w.length).abs();
        assert!(err <= length_tol(w.length, scale), "length {} vs {}: {c:?}", o.length, w.length);
        worst_len = worst_len.max(err / w.length.max(1e-12));
        if status == Status::Wrapped {
            wrapped += 1;
            let e = (v3(o.q) - w.points()[1]).norm().max((v3(o.t) - w.points()[2]).norm());
            worst_point = worst_point.max(e);
            assert!(e < 2e-3 * r.abs(), "contact points off by {e}: {c:?}");
        }
    }
    eprintln!(
        "sphere/cylinder on {}: {wrapped} wrapped, {flips} status flips near threshold of {}, worst relative length error {worst_len:.2e}, worst contact point error {worst_point:.2e}",
        ctx.adapter,
        input.len()
    );
    assert!(flips * 1000 < input.len(), "{flips} flips");
}

#[test]
fn degenerate_cases_on_the_gpu_give_no_nan_and_the_reference_status() {
    let Some(ctx) = gpu_or_skip("degenerate_cases_on_the_gpu_give_no_nan_and_the_reference_status") else { return };
    let pipes = CasePipelines::new(&ctx).unwrap();
    let list: Vec<_> = cases::all().into_iter().filter(|c| c.set != Set::CappedCylinder).collect();
    let input: Vec<_> = list
        .iter()
        .map(|c| case(if c.set == Set::Sphere { KIND_SPHERE } else { KIND_CYLINDER }, c.radius, c.p, c.s))
        .collect();
    let out = pipes.run(&ctx, Entry::Wrap, &input).unwrap();
    for (c, o) in list.iter().zip(&out) {
        assert!(o.length.is_finite() && o.q.iter().chain(&o.t).all(|x| x.is_finite()), "{}: NaN", c.name);
        let w = if c.set == Set::Sphere {
            sphere::wrap_sphere(c.radius, c.p, c.s)
        } else {
            cylinder::wrap_cylinder(c.radius, c.p, c.s)
        };
        assert!(
            (o.length as f64 - w.length).abs() <= length_tol(w.length, 5.0),
            "{}: {} vs {}",
            c.name,
            o.length,
            w.length
        );
        let status = musclewrap::Status::from_code((o.status & 0xff) as u8).unwrap();
        // At the onset (and 1e-9 from it) f32 cannot resolve the decision; the length agrees.
        let d = tangency::segment_distance_to_origin::<2>(&c.p.xy(), &c.s.xy());
        let d = if c.set == Set::Sphere { tangency::segment_distance_to_origin::<3>(&c.p, &c.s) } else { d };
        let at_onset =
            matches!(c.expect, cases::Expect::Onset { .. }) || (d - c.radius.abs()).abs() < 1e-6 * c.radius.abs();
        if !at_onset {
            assert_eq!(status, w.status, "{}", c.name);
        }
    }
}

#[test]
fn the_gl_backend_runs_a_kernel_too() {
    let Some(ctx) = gpu_of(BackendChoice::Gl, "the_gl_backend_runs_a_kernel_too") else { return };
    let pipes = CasePipelines::new(&ctx).unwrap();
    let input = [case(KIND_CYLINDER, 1.0, Vector3::new(-2.0, -0.1, -1.0), Vector3::new(2.0, -0.1, 1.0))];
    let out = pipes.run(&ctx, Entry::Wrap, &input).unwrap();
    let w = cylinder::wrap_cylinder(1.0, v3(input[0].p), v3(input[0].s));
    assert_eq!(out[0].status & 0xff, 1);
    assert!((out[0].length as f64 - w.length).abs() < 1e-5 * w.length, "{} vs {}", out[0].length, w.length);
}

/// The lean kernel where its output buffers cannot be mapped (every hardware adapter, and
/// llvmpipe's GL here): its answers are copied into buffers that can, and read from there. On
/// lavapipe they are read where the kernel wrote them, so this is the test of the copy.
#[test]
fn the_lean_kernel_reads_its_answers_through_a_copy_where_storage_does_not_map() {
    use musclewrap::evaluate::cpu::evaluate_reference;
    use musclewrap::evaluate::gpu::lean::LeanRunner;
    use musclewrap::evaluate::gpu::LineOutputs;
    use musclewrap::evaluate::plan::Plan;
    let test = "the_lean_kernel_reads_its_answers_through_a_copy_where_storage_does_not_map";
    let Some(ctx) = gpu_of(BackendChoice::Gl, test) else { return };
    assert!(!ctx.maps_storage(), "{} maps its storage buffers: the copy is not tested", ctx.adapter);
    let m = musclewrap::model::file::from_str(&lean_twin_model(7, 60), "lean twin").unwrap();
    let lines = m.lines();
    let poses: Vec<f64> =
        (0..40).flat_map(|k| [(k as f64 * 9.0 - 180.0).to_radians(), (k as f64 * 4.0 - 80.0).to_radians()]).collect();
    let n_poses = poses.len() / 2;
    let mut runner = LeanRunner::new(&ctx, &Plan::all(&m, &lines).unwrap(), n_poses).unwrap();
    runner.start(&ctx, &m, &poses, n_poses).unwrap();
    let n = n_poses * lines.len();
    let (mut lengths, mut status, mut flags) = (vec![f64::NAN; n], vec![0; n], vec![0; n]);
    let out = LineOutputs {
        n_lines: lines.len(),
        lengths: &mut lengths,
        status: &mut status,
        flags: &mut flags,
        moment_arms: &mut [],
    };
    let finished = runner.finish_into(&ctx, out).unwrap().expect("a chunk was in flight");
    // Answers a hair off a surface are the reference's to give (GPU_NEAR): none is written.
    assert_eq!(finished.n_poses, n_poses);
    let redo: std::collections::HashSet<usize> = finished.redo.iter().map(|&(k, l)| k * lines.len() + l).collect();
    assert!(redo.len() * 5 <= n, "{} of {n} redone", redo.len());
    let reference = evaluate_reference(&m, &lines, &poses, n_poses, &[]);
    for (i, (&l, &r)) in lengths.iter().zip(&reference.lengths).enumerate().filter(|(i, _)| !redo.contains(i)) {
        assert!((l - r).abs() <= length_tol(r, 4.0), "eval {i}: {l} vs {r}");
    }
    // The status words came through the copy too: wrapped paths are reported, and the f32
    // decision differs from the reference's only at a threshold, rarely.
    let differ = (0..n).filter(|i| !redo.contains(i) && status[*i] != reference.status[*i]).count();
    assert!(status.contains(&1) && differ * 100 <= n, "{differ} of {n} statuses differ");
}

/// A model of seeded random lines over every kind the lean kernel takes: spheres and cylinders
/// of either sign on three bodies (two hinges), straight lines, via points before and after
/// the obstacle, and degenerate ones (an end point on the surface, P = S); `n` random lines.
fn lean_twin_model(seed: u64, n: usize) -> String {
    let mut rng = rng(seed);
    let mut text = String::from(
        r#"[model]
name = "lean twin"
units = "m"
[[body]]
name = "a"
[[body]]
name = "b"
parent = "a"
joint = { type = "hinge", centre = [0.0, 0.0, 0.0], axis = [0.0, 0.0, 1.0] }
coordinates = [ { name = "qb", default = 0.0, min = -180.0, max = 180.0 } ]
[[body]]
name = "c"
parent = "b"
joint = { type = "hinge", centre = [0.0, -1.0, 0.0], axis = [0.6, 0.0, 0.8] }
coordinates = [ { name = "qc", default = 0.0, min = -90.0, max = 90.0 } ]
[[obstacle]]
name = "ball"
body = "a"
type = "sphere"
radius = 0.5
frame = { origin = [0.2, 0.1, -0.1] }
[[obstacle]]
name = "roller"
body = "b"
type = "cylinder"
radius = 0.4
frame = { origin = [0.0, -0.5, 0.1], x = [1.0, 0.0, 0.0], z = [0.0, 0.6, 0.8] }
[[obstacle]]
name = "back"
body = "a"
type = "cylinder"
radius = -0.3
frame = { origin = [-0.1, 0.0, 0.0], x = [0.0, 1.0, 0.0], z = [0.0, 0.0, 1.0] }
[[obstacle]]
name = "knob"
body = "c"
type = "sphere"
radius = 0.25
frame = { origin = [0.1, -1.2, 0.0] }
"#,
    );
    let bodies = ["a", "b", "c"];
    let obstacles = [("ball", "a"), ("roller", "b"), ("back", "a"), ("knob", "c")];
    let p = |rng: &mut rand_chacha::ChaCha8Rng| {
        let v = point(rng, 1.5);
        format!("[{}, {}, {}]", v.x, v.y, v.z)
    };
    for k in 0..n {
        let (o_body, i_body) = (bodies[rng.random_range(0..3)], bodies[rng.random_range(0..3)]);
        let obstacle = obstacles[k % 5 % 4];
        let path = match k % 5 {
            4 => String::new(),
            _ => format!("{{ obstacle = \"{}\" }}", obstacle.0),
        };
        // Via points before or after the obstacle on every third line.
        let path = match k % 3 {
            0 => format!("{{ via = {}, body = \"{}\" }}, {path}", p(&mut rng), bodies[rng.random_range(0..3)]),
            1 if !path.is_empty() => format!("{path}, {{ via = {}, body = \"{}\" }}", p(&mut rng), o_body),
            _ => path,
        };
        let path = path.trim_matches([',', ' ']).to_string();
        text.push_str(&format!(
            "[[muscle]]\nname = \"m{k}\"\norigin = {{ body = \"{o_body}\", point = {} }}\ninsertion = {{ body = \"{i_body}\", point = {} }}\npath = [ {path} ]\n",
            p(&mut rng),
            p(&mut rng)
        ));
    }
    // Degenerate: origin on the ball's surface; P = S on one body; through the ball's centre.
    text.push_str(
        r#"[[muscle]]
name = "on_surface"
origin = { body = "a", point = [0.7, 0.1, -0.1] }
insertion = { body = "b", point = [-1.0, 0.5, 0.3] }
path = [ { obstacle = "ball" } ]
[[muscle]]
name = "same_point"
origin = { body = "b", point = [1.0, 1.0, 1.0] }
insertion = { body = "b", point = [1.0, 1.0, 1.0] }
path = [ { obstacle = "roller" } ]
[[muscle]]
name = "through_centre"
origin = { body = "a", point = [1.2, 0.1, -0.1] }
insertion = { body = "a", point = [-0.8, 0.1, -0.1] }
path = [ { obstacle = "ball" } ]
"#,
    );
    text
}

/// The lean kernel (lengths and status, the Evaluator's GPU path without moment arms) against
/// the f64 CPU path line by line over a two-hinge sweep: lengths within max(1e-5 L, 1e-6 × 4),
/// status and flags equal except where the f32 decision sits at a threshold, which is allowed
/// only where the two lengths agree anyway (the onset of wrapping is continuous) or an end
/// point lies within 1e-5 of the surface; flips counted and bounded; never a NaN.
#[test]
fn lean_kernel_matches_the_cpu_line_by_line() {
    let Some(ctx) = gpu_or_skip("lean_kernel_matches_the_cpu_line_by_line") else { return };
    // 343 poses in chunks of 300: the host's merge runs over blocks of 256 poses, so a chunk
    // has a whole block and a part of one, and a second chunk that is smaller.
    let pieces = lean_kernel_matches_the_cpu(&ctx, 240, "qb=-180:180:7.5", 300);
    assert!(matches!(pieces, shaders::LeanPieces::Uniform { .. }), "{pieces:?} on {}", ctx.adapter);
}

/// As [`lean_kernel_matches_the_cpu_line_by_line`], with more pieces than a uniform buffer holds:
/// the kernel then reads them and their groups from storage.
/// Four in five of the twin model's random lines wrap an obstacle, a piece each at least, so
/// twice as many lines as a uniform binding holds pieces (2048 on lavapipe) are enough.
#[test]
fn lean_kernel_matches_the_cpu_with_its_pieces_in_storage() {
    let Some(ctx) = gpu_or_skip("lean_kernel_matches_the_cpu_with_its_pieces_in_storage") else { return };
    let uniform = ctx.limits.max_uniform_buffer_binding_size.min(musclewrap::evaluate::gpu::lean::UNIFORM_PIECE_BYTES);
    let fit = uniform as usize / std::mem::size_of::<GpuPiece>();
    let pieces = lean_kernel_matches_the_cpu(&ctx, 2 * fit.min(5000), "qb=-180:180:30", 50);
    assert_eq!(pieces, shaders::LeanPieces::Storage, "{fit} pieces fit a uniform binding on {}", ctx.adapter);
}

/// Lines whose every segment lies on one body leave the lean kernel no piece: their lengths,
/// the same at every pose, come from the host, straight and unflagged, on the GPU path too.
#[test]
fn lines_fixed_on_one_body_need_no_kernel_piece() {
    use musclewrap::evaluate::{DeviceChoice, Evaluator};
    use musclewrap::poses::{parse_grid_arg, Grid, PoseSource};
    let Some(_ctx) = gpu_or_skip("lines_fixed_on_one_body_need_no_kernel_piece") else { return };
    let text = r#"[model]
name = "fixed"
units = "m"
[[body]]
name = "a"
[[body]]
name = "b"
parent = "a"
joint = { type = "hinge", centre = [0.0, 0.0, 0.0], axis = [0.0, 0.0, 1.0] }
coordinates = [ { name = "q", default = 0.0, min = -90.0, max = 90.0 } ]
[[muscle]]
name = "short"
origin = { body = "b", point = [1.0, 0.0, 0.0] }
insertion = { body = "b", point = [1.0, 3.0, 4.0] }
[[muscle]]
name = "bent"
origin = { body = "a", point = [0.0, 1.0, 0.0] }
insertion = { body = "a", point = [0.0, 1.0, 2.0] }
path = [ { via = [1.0, 1.0, 1.0], body = "a" } ]
"#;
    let m = musclewrap::model::file::from_str(text, "fixed").unwrap();
    let mut ev = Evaluator::new(&m, m.lines(), DeviceChoice::Gpu, 16, &[]).unwrap();
    assert_eq!(ev.gpu_kernel(), Some("lean"));
    let (mut lengths, mut status, mut flags) = (Vec::new(), Vec::new(), Vec::new());
    let n = ev
        .run(&mut PoseSource::Grid(Grid::new(&m, vec![parse_grid_arg(&m, "q=-90:90:10").unwrap()])), 16, |c| {
            lengths.extend_from_slice(&c.batch.lengths);
            status.extend_from_slice(&c.batch.status);
            flags.extend_from_slice(&c.batch.flags);
            Ok(())
        })
        .unwrap();
    assert_eq!(n, 19);
    let bent = 2.0 * 2f64.sqrt();
    for k in 0..n {
        assert_eq!([lengths[2 * k], lengths[2 * k + 1]], [5.0, bent], "pose {k}");
    }
    assert!(status.iter().chain(&flags).all(|&s| s == 0));
}

/// Runs the lean twin model of `n` random lines over `qb` (and qc in 30° steps) on the GPU, in
/// chunks of `chunk` poses, and holds every answer to the CPU's; returns where the kernel read
/// its pieces from.
fn lean_kernel_matches_the_cpu(ctx: &GpuContext, n: usize, qb: &str, chunk: usize) -> shaders::LeanPieces {
    use musclewrap::evaluate::cpu::evaluate_reference;
    use musclewrap::evaluate::plan::{ClosedForm, Plan, WrapKind};
    use musclewrap::evaluate::{DeviceChoice, Evaluator};
    use musclewrap::model::file;
    use musclewrap::poses::{parse_grid_arg, Grid, PoseSource};
    let m = file::from_str(&lean_twin_model(31, n), "lean twin").unwrap();
    let lines = m.lines();
    let plan = Plan::all(&m, &lines).unwrap();
    let pieces = musclewrap::evaluate::gpu::lean::LeanRunner::new(ctx, &plan, chunk).unwrap().piece_binding();
    let mut ev = Evaluator::new(&m, lines.clone(), DeviceChoice::Gpu, chunk, &[]).unwrap();
    assert_eq!(ev.gpu_kernel(), Some("lean"));
    assert!(ev.on_gpu().iter().all(|&g| g), "every line has a closed form");
    let axes = vec![parse_grid_arg(&m, qb).unwrap(), parse_grid_arg(&m, "qc=-90:90:30").unwrap()];
    let (mut lengths, mut status, mut flags, mut poses) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut chunks = Vec::new();
    let n_poses = ev
        .run(&mut PoseSource::Grid(Grid::new(&m, axes)), chunk, |c| {
            chunks.push(c.batch.n_poses);
            lengths.extend(c.batch.lengths);
            status.extend(c.batch.status);
            flags.extend(c.batch.flags);
            poses.extend_from_slice(c.poses);
            Ok(())
        })
        .unwrap();
    assert_eq!(chunks[0], chunk.min(n_poses), "chunks of {chunks:?} poses");
    // The kernel's own answers, but for the few a hair off a surface (GPU_NEAR), which the
    // reference gives: none came back non-finite.
    assert!(ev.gpu_fallbacks() * 100 <= lines.len() * n_poses, "{} redone on the CPU", ev.gpu_fallbacks());
    let reference = evaluate_reference(&m, &lines, &poses, n_poses, &[]);
    let (mut flips, mut wrapped, mut worst) = (0, 0, 0.0f64);
    for i in 0..lengths.len() {
        let (l, r) = (lengths[i], reference.lengths[i]);
        assert!(l.is_finite(), "NaN at eval {i}");
        let close = (l - r).abs() <= length_tol(r, 4.0);
        if (status[i], flags[i]) != (reference.status[i], reference.flags[i]) {
            let line = &lines[i % lines.len()];
            let q = &poses[(i / lines.len()) * 2..(i / lines.len()) * 2 + 2];
            let r = musclewrap::evaluate::evaluate_line(&m, line, q, &musclewrap::kinematics::body_frames(&m, q));
            // The reference's own margin: an end point within 1e-5 of an obstacle's surface.
            let near_surface = r.length.is_finite() && {
                let frames = musclewrap::kinematics::body_frames(&m, q);
                let form = ClosedForm::of(&m, line).unwrap();
                form.wrap.is_some_and(|w| {
                    let placed = frames[w.body].compose(&w.frame);
                    [w.after, w.after + 1].iter().any(|&k| {
                        let (b, x) = form.points[k];
                        let local = placed.to_local(&frames[b].to_parent(&x));
                        let rho = if w.kind == WrapKind::Sphere { local.norm() } else { local.xy().norm() };
                        (rho - w.radius.abs()).abs() < 1e-5 * w.radius.abs()
                    })
                })
            };
            assert!(
                close || near_surface,
                "eval {i}: status {} vs {} away from a threshold: {l} vs {r:?}",
                status[i],
                reference.status[i]
            );
            flips += 1;
            continue;
        }
        assert!(close, "eval {i} (line {}): {l} vs {r}, status {}", i % lines.len(), status[i]);
        worst = worst.max((l - r).abs() / r.max(1e-12));
        wrapped += (status[i] == 1) as usize;
    }
    eprintln!(
        "lean kernel on {}: {} evaluations, {wrapped} wrapped, {flips} status flips at a threshold, worst relative length error {worst:.2e}",
        ctx.adapter,
        lengths.len()
    );
    let inside = status.iter().filter(|&&s| s == 2).count();
    let cutting = status.iter().zip(&flags).filter(|(&s, &f)| s == 0 && f != 0).count();
    eprintln!("{inside} inside, {cutting} straight and cutting a cylinder");
    assert!(wrapped * 10 > lengths.len(), "a good share wraps: {wrapped}");
    assert!(inside > 0 && cutting > 0, "every status and the flag occur");
    assert!(flips * 500 < lengths.len(), "{flips} flips");
    pieces
}

/// Bounding points from on the surface to 1e12 radii away, sphere and cylinder (the fuzzer's
/// far case among them: 46 % long on the GPU at 1e10 radii, and errors to 8.4e-3 within 1e-6 of
/// the surface). Every `eval --device gpu` answer is within max(1e-5 L, 1e-6 scale) of the
/// reference on the same f32 inputs, with its status, or is the reference's own: the kernels
/// mark what f32 cannot hold (beyond GPU_FAR radii, within GPU_NEAR of the surface) and those
/// go to the CPU.
#[test]
fn every_gpu_answer_is_within_the_bound_or_routed_to_the_reference() {
    use musclewrap::output::jsonl::{eval_cases, parse_case};
    let Some(ctx) = gpu_or_skip("every_gpu_answer_is_within_the_bound_or_routed_to_the_reference") else { return };
    let pipes = CasePipelines::new(&ctx).unwrap();
    let mut rng = rng(1818);
    let mut lines = Vec::new();
    let fuzzed = r#"{"id":"far","obstacle":{"type":"sphere","radius":1.0},"p":[1e10,3e9,1e9],"s":[-2e9,1.1e10,-4e9]}"#;
    lines.push(fuzzed.to_string());
    for k in 0..20_000 {
        let sphere = k % 2 == 0;
        let r: f64 = rng.random_range(0.2..2.0) * if !sphere && rng.random_bool(0.5) { -1.0 } else { 1.0 };
        let u = common::unit(&mut rng);
        let p = if k % 4 < 2 {
            u * r.abs() * 10f64.powf(rng.random_range(0.0..12.0))
        } else {
            let off = 1.0 + 10f64.powf(rng.random_range(-9.0..-1.0));
            if sphere {
                u * r.abs() * off
            } else {
                Vector3::new(u.x, u.y, 0.0).normalize() * r.abs() * off + Vector3::z() * u.z
            }
        };
        let s = common::unit(&mut rng) * r.abs() * rng.random_range(1.5..4.0) * if k % 8 == 0 { p.norm() } else { 1.0 };
        let (p, s) = (q32(p), q32(s));
        let kind = if sphere { "sphere" } else { "cylinder" };
        lines.push(format!(
            r#"{{"id":{k},"obstacle":{{"type":"{kind}","radius":{r}}},"p":[{},{},{}],"s":[{},{},{}]}}"#,
            p.x, p.y, p.z, s.x, s.y, s.z
        ));
    }
    let block: Vec<_> = lines.iter().map(|l| ((), parse_case(l).map_err(|_| serde_json::Value::Null))).collect();
    let gpu = eval_cases(&block, Some((&ctx, &pipes))).unwrap();
    let cpu = eval_cases(&block, None).unwrap();
    let (mut exact, mut worst) = (0, 0.0f64);
    for ((line, g), c) in lines.iter().zip(&gpu).zip(&cpu) {
        let (g, c) = (g.as_ref().unwrap(), c.as_ref().unwrap());
        let case = parse_case(line).unwrap();
        let scale = case.p.norm().max(case.s.norm());
        let (lg, lc) = (g["length"].as_f64().unwrap(), c["length"].as_f64().unwrap());
        let tol = length_tol(lc, scale);
        assert!((lg - lc).abs() <= tol, "{line}: GPU {lg} vs the reference {lc}");
        assert_eq!(g["status"], c["status"], "{line}");
        exact += (g == c) as usize;
        worst = worst.max((lg - lc).abs() / tol);
    }
    // The far case and a share of the others were the reference's own answers.
    assert_eq!(gpu[0], cpu[0], "the fuzzed far case is routed to the reference");
    assert!(exact > lines.len() / 4, "{exact} of {} routed", lines.len());
    eprintln!("{exact} of {} answers routed to the reference; worst GPU error {worst:.2} of the bound", lines.len());
}

/// The same through the lean batch kernel: a model whose lines' bounding points lie from a hair
/// off a sphere or cylinder to 1e10 radii away. Every answer within the bound or redone on the
/// CPU (`gpu_fallbacks` counts them).
#[test]
fn every_lean_kernel_answer_is_within_the_bound_or_routed_to_the_reference() {
    use musclewrap::evaluate::cpu::evaluate_reference;
    use musclewrap::evaluate::{DeviceChoice, Evaluator};
    if gpu_or_skip("every_lean_kernel_answer_is_within_the_bound_or_routed_to_the_reference").is_none() {
        return;
    }
    let mut text = String::new();
    text.push_str("[[obstacle]]\nname = \"ball\"\nbody = \"upper\"\ntype = \"sphere\"\nradius = 0.01\n");
    text.push_str("[[obstacle]]\nname = \"drum\"\nbody = \"upper\"\ntype = \"cylinder\"\nradius = 0.01\n");
    let mut rng = rng(1819);
    for k in 0..120 {
        let u = common::unit(&mut rng);
        let d = if k % 2 == 0 {
            0.01 * 10f64.powf(rng.random_range(0.0..10.0))
        } else {
            0.01 * (1.0 + 10f64.powf(rng.random_range(-7.0..-2.0)))
        };
        let sphere = k % 4 < 2;
        let o = if sphere { u * d } else { Vector3::new(u.x, u.y, 0.0).normalize() * d + Vector3::z() * 0.01 * u.z };
        let obstacle = if sphere { "ball" } else { "drum" };
        text.push_str(&format!(
            "[[muscle]]\nname = \"m{k}\"\norigin = {{ body = \"upper\", point = [{}, {}, {}] }}\ninsertion = {{ body = \"lower\", point = [0.0, -0.05, 0.01] }}\npath = [ {{ obstacle = \"{obstacle}\" }} ]\n",
            o.x, o.y, o.z
        ));
    }
    let m = common::hinge_model("routing", 90.0, &text);
    let lines = m.lines();
    let poses: Vec<f64> = (0..60).map(|k| (k as f64 * 3.0 - 90.0).to_radians()).collect();
    let mut ev = Evaluator::new(&m, lines.clone(), DeviceChoice::Gpu, 64, &[]).unwrap();
    assert_eq!(ev.gpu_kernel(), Some("lean"));
    let gpu = ev.evaluate(&poses, poses.len()).unwrap();
    let reference = evaluate_reference(&m, &lines, &poses, poses.len(), &[]);
    let mut flips = 0;
    for i in 0..gpu.lengths.len() {
        let (g, r) = (gpu.lengths[i], reference.lengths[i]);
        let line = &lines[i % lines.len()];
        let scale = line.elements.iter().fold(0.0f64, |a, e| match e {
            musclewrap::model::LineElement::Point(p) => a.max(p.point.norm()),
            _ => a,
        });
        let pose = poses[i / lines.len()];
        if gpu.status[i] != reference.status[i] {
            // The sweep check's rule: a flip where the reference's own status changes within
            // ±1e-4 rad of the pose (the onset, or the 180° flip of (A.2)) is a threshold's.
            let status = |q: f64| {
                musclewrap::evaluate::cpu::evaluate_reference(&m, std::slice::from_ref(line), &[q], 1, &[]).status[0]
            };
            let near = [-1e-4, 1e-4].iter().any(|d| status(pose + d) != reference.status[i]);
            assert!(
                near,
                "line {} pose {}: status {} vs {} away from a threshold",
                i % lines.len(),
                i / lines.len(),
                gpu.status[i],
                reference.status[i]
            );
            flips += 1;
            continue;
        }
        assert!((g - r).abs() <= length_tol(r, scale), "line {} pose {}: {g} vs {r}", i % lines.len(), i / lines.len());
    }
    assert!(flips * 100 <= gpu.lengths.len(), "{flips} status flips at thresholds");
    assert!(ev.gpu_fallbacks() > 0, "the far and near lines were redone on the CPU");
    eprintln!("{} of {} answers redone on the CPU", ev.gpu_fallbacks(), gpu.lengths.len());
}

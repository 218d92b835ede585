//! The f64 CPU reference, one obstacle set at a time: ns per evaluation, including the
//! transform of the bounding points into the obstacle frame and of the via points back.
//! Seeded inputs, drawn so that about half of the paths wrap. Beside it, the lean path of the
//! CPU batch (lengths and status only) on the same kind of input.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use musclewrap::evaluate::cpu::kernels::{cylinder_lengths, sphere_lengths, Endpoints, Lengths};
use musclewrap::{CappedCylinder, Cylinder, DoubleCylinder, Frame, ObstacleSet, Sphere, Status};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N: usize = 4096;

fn frame(rng: &mut ChaCha8Rng) -> Frame {
    let axis = Unit::new_normalize(Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), 1.0));
    let rot: Matrix3<f64> = Rotation3::from_axis_angle(&axis, rng.random_range(0.0..1.0)).into_inner();
    Frame { origin: Vector3::new(rng.random_range(-0.1..0.1), 0.0, 0.0), axes: rot }
}

fn cases(rng: &mut ChaCha8Rng) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    (0..N)
        .map(|_| {
            let p =
                Vector3::new(rng.random_range(-4.0..-1.5), rng.random_range(-1.5..1.5), rng.random_range(-2.0..2.0));
            let s = Vector3::new(rng.random_range(1.5..4.0), rng.random_range(-1.5..1.5), rng.random_range(-2.0..2.0));
            (p, s)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let f = frame(&mut rng);
    let mut fv = frame(&mut rng);
    fv.origin += Vector3::new(3.0, 0.0, 0.0);
    let sets = [
        ObstacleSet::Sphere(Sphere::new("s", 1.0, f).unwrap()),
        ObstacleSet::Cylinder(Cylinder::new("c", 1.0, f).unwrap()),
        ObstacleSet::DoubleCylinder(DoubleCylinder {
            u: Cylinder::new("u", 0.8, f).unwrap(),
            v: Cylinder::new("v", 0.8, fv).unwrap(),
        }),
        ObstacleSet::CappedCylinder(CappedCylinder::new("f", 1.0, f).unwrap()),
    ];
    let mut group = c.benchmark_group("reference_f64_1_thread");
    group.throughput(Throughput::Elements(N as u64));
    for set in sets {
        let input = if matches!(set, ObstacleSet::DoubleCylinder(_)) {
            cases(&mut rng).into_iter().map(|(p, s)| (p, s + Vector3::new(3.0, 0.0, 0.0))).collect()
        } else {
            cases(&mut rng)
        };
        let wrapped = input.iter().filter(|(p, s)| set.wrap_finite(p, s).status == Status::Wrapped).count();
        let iterations: u32 = input.iter().filter_map(|(p, s)| set.wrap_finite(p, s).solve).map(|s| s.iterations).sum();
        eprintln!("{}: {wrapped} of {N} wrap, mean iterations {:.2}", set.kind(), iterations as f64 / N as f64);
        group.bench_function(set.kind(), |b| {
            b.iter(|| {
                let mut total = 0.0;
                for (p, s) in &input {
                    total += set.wrap_finite(black_box(p), black_box(s)).length;
                }
                total
            })
        });
    }
    group.finish();

    // The lean path (`musclewrap::evaluate::cpu::kernels`, lengths and status only) on the same kind of cases:
    // P and S transformed into the obstacle frame, then the vectorised closed form.
    let mut group = c.benchmark_group("lean_f64_1_thread");
    group.throughput(Throughput::Elements(N as u64));
    for sphere in [true, false] {
        let input = cases(&mut rng);
        let mut points = Endpoints::default();
        points.resize(N);
        let mut out = Lengths::default();
        group.bench_function(if sphere { "sphere" } else { "cylinder" }, |b| {
            b.iter(|| {
                for (i, (p, s)) in input.iter().enumerate() {
                    points.set(i, &f.to_local(black_box(p)), &f.to_local(black_box(s)), 1.0);
                }
                if sphere {
                    sphere_lengths(&points, &mut out);
                } else {
                    cylinder_lengths(&points, &mut out);
                }
                out.length.iter().sum::<f64>()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

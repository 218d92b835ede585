//! Batch paths: the CPU reference on all cores, the GPU end to end (frames computed on the CPU,
//! uploaded, lengths read back) and each kernel (full, lean) alone against batch size, and the
//! whole K2 sweep.
//! Deterministic inputs: the synthetic hinge models of `musclewrap::bench` and the K2 grid.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use musclewrap::bench::synthetic_model;
use musclewrap::evaluate::gpu::full::FullRunner;
use musclewrap::evaluate::gpu::lean::LeanRunner;
use musclewrap::evaluate::gpu::GpuContext;
use musclewrap::evaluate::plan::Plan;
use musclewrap::evaluate::{DeviceChoice, Evaluator};
use musclewrap::model::{file, GridAxis, Model};
use musclewrap::poses::{Grid, PoseSource};

fn grid(model: &Model, n_poses: usize) -> Vec<GridAxis> {
    let c = &model.coordinates[0];
    vec![GridAxis::spanning(0, c.min.to_degrees(), c.max.to_degrees(), n_poses)]
}

/// Runs every pose of `axes`, each chunk's answers handed to an opaque reader (as
/// `musclewrap bench` does): no work of the harness's own is timed.
fn run(ev: &mut Evaluator, model: &Model, axes: &[GridAxis]) {
    let mut source = PoseSource::Grid(Grid::new(model, axes.to_vec()));
    ev.run(&mut source, 1 << 14, |c| {
        black_box(&c.batch);
        Ok(())
    })
    .unwrap();
}

fn bench(c: &mut Criterion) {
    let cylinder = synthetic_model("cylinder", 64).unwrap();
    let mut g = c.benchmark_group("cpu_batch_all_cores");
    for kind in ["straight", "sphere", "cylinder", "capped_cylinder"] {
        let m = synthetic_model(kind, 64).unwrap();
        let axes = grid(&m, 4096);
        let mut ev = Evaluator::new(&m, m.lines(), DeviceChoice::Cpu, 1 << 14, &[]).unwrap();
        g.throughput(Throughput::Elements((4096 * 64) as u64));
        g.bench_function(kind, |b| b.iter(|| run(&mut ev, &m, &axes)));
    }
    g.finish();

    let Ok(Some(ctx)) = GpuContext::from_env() else {
        eprintln!("*** no GPU adapter: the GPU benches are skipped ***");
        return;
    };
    eprintln!("GPU benches on {}", ctx.adapter);
    let mut g = c.benchmark_group("gpu_end_to_end");
    g.sample_size(10);
    for evals in [1_000usize, 10_000, 100_000, 1_000_000, 10_000_000] {
        let axes = grid(&cylinder, evals / 64);
        let mut ev = Evaluator::new(&cylinder, cylinder.lines(), DeviceChoice::Gpu, 1 << 14, &[]).unwrap();
        g.throughput(Throughput::Elements(((evals / 64) * 64) as u64));
        g.bench_with_input(BenchmarkId::from_parameter(evals), &evals, |b, _| {
            b.iter(|| run(&mut ev, &cylinder, &axes))
        });
    }
    g.finish();

    let mut g = c.benchmark_group("gpu_dispatch_only");
    g.sample_size(10);
    let plan = Plan::all(&cylinder, &cylinder.lines()).unwrap();
    for evals in [1_000usize, 10_000, 100_000, 1_000_000, 4_000_000] {
        let n_poses = evals / 64;
        let mut runner = FullRunner::new(&ctx, &cylinder, &plan, n_poses, &[]).unwrap();
        let poses: Vec<f64> = grid(&cylinder, n_poses)[0].values().collect();
        g.throughput(Throughput::Elements((n_poses * 64) as u64));
        g.bench_with_input(BenchmarkId::from_parameter(evals), &evals, |b, _| {
            b.iter_custom(|iters| {
                std::time::Duration::from_secs_f64(
                    runner.time_dispatch(&ctx, &cylinder, &poses, n_poses, iters as usize).unwrap() * iters as f64,
                )
            })
        });
    }
    g.finish();

    // The lean kernel (lengths and status: what the Evaluator runs without moment arms).
    let mut g = c.benchmark_group("gpu_dispatch_only_lean");
    g.sample_size(10);
    for evals in [1_000usize, 10_000, 100_000, 1_000_000, 4_000_000] {
        let n_poses = evals / 64;
        let mut runner = LeanRunner::new(&ctx, &plan, n_poses).unwrap();
        let poses: Vec<f64> = grid(&cylinder, n_poses)[0].values().collect();
        g.throughput(Throughput::Elements((n_poses * 64) as u64));
        g.bench_with_input(BenchmarkId::from_parameter(evals), &evals, |b, _| {
            b.iter_custom(|iters| {
                std::time::Duration::from_secs_f64(
                    runner.time_dispatch(&ctx, &cylinder, &poses, n_poses, iters as usize).unwrap() * iters as f64,
                )
            })
        });
    }
    g.finish();

    let k2 = file::k2_shoulder().unwrap();
    let axes = k2.sweep.clone();
    let n = axes[0].len() * k2.lines().len();
    let mut g = c.benchmark_group("k2_sweep");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n as u64));
    for (name, device) in [("cpu_all_cores", DeviceChoice::Cpu), ("gpu", DeviceChoice::Gpu)] {
        let mut ev = Evaluator::new(&k2, k2.lines(), device, 1 << 14, &[]).unwrap();
        g.bench_function(name, |b| b.iter(|| run(&mut ev, &k2, &axes)));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

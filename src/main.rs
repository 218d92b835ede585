//! The musclewrap command line: thin, everything it does is a library call.

use std::io::{BufRead, BufWriter, Write};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use musclewrap::io::jsonl;

/// Cases read and answered together by `eval`.
const BLOCK: usize = 65_536;

#[derive(Parser)]
#[command(name = "musclewrap", version, about = "Muscle paths wrapping over bones (Garner & Pandy obstacle sets)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate JSON Lines cases (one obstacle set and P, S per line) and write one result a line.
    Eval {
        /// Input file, or `-` for standard input.
        #[arg(default_value = "-")]
        file: String,
        /// Where to evaluate: `cpu` (the f64 reference) or `gpu` (sphere and cylinder cases in f32
        /// on the GPU; double and capped cylinders and ellipsoids on the CPU reference).
        #[arg(long, value_enum, default_value_t = Device::Cpu)]
        device: Device,
    },
    /// Sweep a model through a range of motion: every line of every muscle at every pose,
    /// lengths, status and moment arms to .npy, tables to CSV, a summary, plots and a check.
    Sweep(SweepArgs),
    /// Print every line of a model at one pose: its points in the root frame, and each obstacle's
    /// bounding points in that obstacle's frame, with the path's length and status (JSON Lines).
    Inspect {
        /// A model file (TOML), or `k2_shoulder` / `garner_elbow`.
        #[arg(default_value = "k2_shoulder")]
        model: String,
        /// A coordinate's value in degrees (repeat); the others at their defaults.
        #[arg(long = "set", value_name = "NAME=DEGREES")]
        set: Vec<String>,
    },
    /// Time the same work on the CPU (1 thread, all threads) and the GPU: lines of each obstacle
    /// set, a model's lines that have a GPU kernel and its whole sweep; prints a table and writes
    /// bench.json.
    Bench {
        /// Evaluations per repetition (the double and capped cylinders and the whole model take a
        /// tenth).
        #[arg(long, default_value_t = 1_000_000)]
        evals: usize,
        /// The whole-model workload: a model file or `k2_shoulder` / `garner_elbow`.
        #[arg(long, default_value = "k2_shoulder")]
        model: String,
        /// Where bench.json goes.
        #[arg(long, default_value = ".")]
        out: std::path::PathBuf,
        /// Timed repetitions per path (after one warm-up).
        #[arg(long, default_value_t = 5)]
        reps: usize,
        /// Only these workloads, comma-separated: straight, sphere, cylinder, double_cylinder,
        /// capped_cylinder, kernel_lines (the model's lines that have a GPU kernel), sweep (the
        /// whole model); all when absent.
        #[arg(long, value_delimiter = ',')]
        workloads: Vec<String>,
    },
    /// Fit a plane, sphere, ellipsoid, cylinder or polynomial line to digitised points (van der
    /// Helm, Appendices A-E); prints the parameters, the mean residual and a TOML snippet.
    Fit {
        /// The form.
        #[arg(value_enum)]
        form: FitForm,
        /// A CSV of x,y,z per row (a header line is allowed); `-` for standard input.
        points: String,
        /// The line's polynomial order.
        #[arg(long, default_value_t = 2)]
        order: usize,
        /// Hold the ellipsoid's m_x at 0, as van der Helm does for the thorax.
        #[arg(long)]
        fix_mx0: bool,
    },
    /// List the GPU adapters wgpu sees, the one musclewrap would choose and its limits.
    Info,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum FitForm {
    Plane,
    Sphere,
    Ellipsoid,
    Cylinder,
    Line,
}

#[derive(clap::Args)]
struct SweepArgs {
    /// A model file (TOML), or an embedded model: `k2_shoulder` (the default) or `garner_elbow`.
    #[arg(default_value = "k2_shoulder")]
    model: String,
    /// A grid axis NAME=START:STOP:STEP in degrees (repeat for a multi-axis grid); the other
    /// coordinates stay at their defaults. Default: the model's `[sweep]`.
    #[arg(long = "grid", value_name = "NAME=START:STOP:STEP")]
    grid: Vec<String>,
    /// Poses from a file instead: CSV (header = coordinate names, degrees) or .npy (one column
    /// per model coordinate, in the model's order, degrees).
    #[arg(long, value_name = "FILE", conflicts_with = "grid")]
    poses: Option<std::path::PathBuf>,
    /// Where to evaluate: auto (a hardware GPU, else the CPU), the GPU or the CPU.
    #[arg(long, value_enum, default_value_t = SweepDevice::Auto)]
    device: SweepDevice,
    /// Output directory.
    #[arg(long, default_value = "musclewrap-out")]
    out: std::path::PathBuf,
    /// Re-evaluate this many random (pose, line) pairs with the f64 reference (0: no check).
    #[arg(long, default_value_t = 2000)]
    check: usize,
    /// Also plot the straight-line model beside the obstacle-set model.
    #[arg(long)]
    straight: bool,
    /// Print only the closing table and errors.
    #[arg(long)]
    quiet: bool,
    /// Skip results.csv (the long table), for huge sweeps.
    #[arg(long)]
    no_results_csv: bool,
    /// Skip the plots.
    #[arg(long)]
    no_plots: bool,
    /// A grid outside a coordinate's range is an error rather than a warning.
    #[arg(long)]
    strict: bool,
    /// Poses per chunk (the GPU may take fewer): memory grows with it, speed barely.
    #[arg(long, default_value_t = 16_384)]
    chunk: usize,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum SweepDevice {
    /// A hardware GPU when one is found, else the CPU (a software adapter only when
    /// MUSCLEWRAP_BACKEND names its backend).
    Auto,
    /// The GPU, or an error.
    Gpu,
    /// The CPU.
    Cpu,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Device {
    /// The f64 CPU reference.
    Cpu,
    /// The GPU kernels where they exist.
    Gpu,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let outcome = match cli.command {
        Command::Eval { file, device } => eval(&file, device),
        Command::Sweep(args) => sweep(args),
        Command::Inspect { model, set } => inspect(&model, &set),
        Command::Bench { evals, model, out, reps, workloads } => bench(evals, &model, &out, reps, &workloads),
        Command::Fit { form, points, order, fix_mx0 } => fit(form, &points, order, fix_mx0),
        Command::Info => info(),
    };
    match outcome {
        Ok(code) => code,
        Err(e) => {
            eprintln!("musclewrap: {e}");
            ExitCode::FAILURE
        }
    }
}

fn load_model(name: &str) -> musclewrap::Result<(musclewrap::Model, String)> {
    use musclewrap::model::file;
    match name {
        "k2_shoulder" => Ok((file::k2_shoulder()?, "embedded k2_shoulder".into())),
        "garner_elbow" => Ok((file::garner_elbow()?, "embedded garner_elbow".into())),
        path => Ok((file::load(std::path::Path::new(path))?, path.to_string())),
    }
}

fn sweep(a: SweepArgs) -> musclewrap::Result<ExitCode> {
    use musclewrap::sweep::{PoseInput, SweepOptions};
    use std::io::IsTerminal;
    let (model, model_source) = load_model(&a.model)?;
    let input = match (&a.poses, a.grid.is_empty()) {
        (Some(path), _) => {
            let is_npy = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("npy"));
            if is_npy {
                PoseInput::Npy(path.clone())
            } else {
                PoseInput::Csv(path.clone())
            }
        }
        (None, false) => {
            let axes = a
                .grid
                .iter()
                .map(|g| musclewrap::poses::parse_grid_arg(&model, g))
                .collect::<musclewrap::Result<Vec<_>>>()?;
            musclewrap::model::file::check_grid(&model, &axes)
                .map_err(|m| musclewrap::Error::Poses { source_name: "--grid".into(), message: m })?;
            for w in musclewrap::poses::out_of_range(&model, &axes) {
                if a.strict {
                    return Err(musclewrap::Error::Poses {
                        source_name: "--grid".into(),
                        message: format!("{w} (--strict)"),
                    });
                }
                eprintln!("musclewrap: warning: {w}");
            }
            PoseInput::Grid(axes)
        }
        (None, true) if model.sweep.is_empty() => {
            return Err(musclewrap::Error::Poses {
                source_name: model_source.clone(),
                message: "the model has no [sweep]: give --grid NAME=START:STOP:STEP or --poses FILE".into(),
            })
        }
        (None, true) => PoseInput::Grid(model.sweep.clone()),
    };
    musclewrap::sweep::check_writable(&a.out)?;
    let opts = SweepOptions {
        out_dir: a.out.clone(),
        device: match a.device {
            SweepDevice::Auto => musclewrap::eval::DeviceChoice::Auto,
            SweepDevice::Gpu => musclewrap::eval::DeviceChoice::Gpu,
            SweepDevice::Cpu => musclewrap::eval::DeviceChoice::Cpu,
        },
        check: a.check,
        straight: a.straight,
        results_csv: !a.no_results_csv,
        plots: !a.no_plots,
        chunk_poses: a.chunk.max(1),
        model_source: model_source.clone(),
    };
    let terminal = std::io::stderr().is_terminal();
    let started = std::time::Instant::now();
    let mut last_line = std::time::Instant::now();
    let bar = (!a.quiet && terminal).then(|| {
        let b = indicatif::ProgressBar::new(0);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} {elapsed_precise} [{bar:40}] {pos}/{len} poses ({per_sec}, eta {eta})",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        b
    });
    let mut progress = |done: usize, total: Option<usize>| {
        if let Some(b) = &bar {
            // Shown only once the run has lasted about a second.
            if started.elapsed().as_secs_f64() > 1.0 {
                if let Some(t) = total {
                    b.set_length(t as u64);
                }
                b.set_position(done as u64);
            }
        } else if !a.quiet && last_line.elapsed().as_secs() >= 5 {
            last_line = std::time::Instant::now();
            match total {
                Some(t) => eprintln!("musclewrap: {done} of {t} poses ({:.0}%)", 100.0 * done as f64 / t.max(1) as f64),
                None => eprintln!("musclewrap: {done} poses"),
            }
        }
    };
    let report = musclewrap::sweep::run(&model, input, &opts, &mut progress)?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let evals = report.poses * report.lines;
    let c = &report.check;
    let check = if c.samples == 0 {
        "off".to_string()
    } else {
        format!(
            "{} samples, max |dL| {:.3e}, median {:.3e} {}, {} near-threshold flips, {} failures",
            c.samples,
            c.max_error,
            c.median_error,
            model.units.as_str(),
            c.near_threshold,
            c.failures
        )
    };
    println!("model        {} ({model_source})", model.name);
    println!("poses        {}", report.poses);
    println!("lines        {}", report.lines);
    println!("evaluations  {evals}");
    println!("time         {:.3} s", report.seconds);
    println!("evals/s      {:.3e}", evals as f64 / report.seconds.max(1e-9));
    println!("adapter      {}", report.adapter);
    println!("check        {check}");
    println!("files        {}", a.out.display());
    for e in &c.examples {
        eprintln!("musclewrap: check failed: {e}");
    }
    Ok(if c.failures == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

fn inspect(model: &str, set: &[String]) -> musclewrap::Result<ExitCode> {
    let (model, _) = load_model(model)?;
    let mut q = model.default_pose();
    for s in set {
        let bad = |m: &str| musclewrap::Error::Poses { source_name: "--set".into(), message: format!("{s}: {m}") };
        let (name, value) = s.split_once('=').ok_or_else(|| bad("expected NAME=DEGREES"))?;
        let c = model.coordinate(name.trim()).ok_or_else(|| bad("unknown coordinate"))?;
        let v: f64 =
            value.trim().parse().ok().filter(|v: &f64| v.is_finite()).ok_or_else(|| bad("not a finite number"))?;
        q[c] = v.to_radians();
    }
    let mut out = BufWriter::new(std::io::stdout().lock());
    for value in musclewrap::kinematics::inspect(&model, &q) {
        writeln!(out, "{value}").map_err(|source| musclewrap::Error::Io { path: "stdout".into(), source })?;
    }
    out.flush().map_err(|source| musclewrap::Error::Io { path: "stdout".into(), source })?;
    Ok(ExitCode::SUCCESS)
}

fn bench(
    evals: usize,
    model: &str,
    out: &std::path::Path,
    reps: usize,
    workloads: &[String],
) -> musclewrap::Result<ExitCode> {
    let (m, _) = load_model(model)?;
    musclewrap::sweep::check_writable(out)?;
    let name = std::path::Path::new(model).file_stem().map_or(model.to_string(), |s| s.to_string_lossy().to_string());
    let report = musclewrap::bench::run(evals, reps.max(1), &m, &name, workloads, |r| {
        eprintln!("musclewrap: {} on {}: {:.1} ns/eval", r.workload, r.path, r.ns_per_eval());
    })?;
    println!("adapter: {}", report.adapter.as_deref().unwrap_or("none (GPU rows omitted)"));
    println!("cpu threads: {}", rayon::current_num_threads());
    print!("{}", musclewrap::bench::table(&report.rows));
    if !report.iterations.is_empty() {
        println!("\nroot solves (f64 reference, same poses):");
        print!("{}", musclewrap::bench::iterations_table(&report.iterations));
    }
    if let Some(p) = musclewrap::bench::peak_memory() {
        println!("peak memory: {:.1} MiB", p as f64 / 1048576.0);
    }
    let json = musclewrap::bench::json(&report, reps);
    let path = out.join("bench.json");
    musclewrap::io::npy::write_atomic(&path, serde_json::to_string_pretty(&json).expect("JSON").as_bytes())?;
    println!("wrote {}", path.display());
    Ok(ExitCode::SUCCESS)
}

fn fit(form: FitForm, points: &str, order: usize, fix_mx0: bool) -> musclewrap::Result<ExitCode> {
    use musclewrap::fit::cli::{fit_report, read_points, Form};
    let text = if points == "-" {
        let mut t = String::new();
        std::io::Read::read_to_string(&mut std::io::stdin(), &mut t)
            .map_err(|source| musclewrap::Error::Io { path: "stdin".into(), source })?;
        t
    } else {
        std::fs::read_to_string(points).map_err(|source| musclewrap::Error::Io { path: points.into(), source })?
    };
    let pts = read_points(&text, points)?;
    let form = match form {
        FitForm::Plane => Form::Plane,
        FitForm::Sphere => Form::Sphere,
        FitForm::Ellipsoid => Form::Ellipsoid,
        FitForm::Cylinder => Form::Cylinder,
        FitForm::Line => Form::Line,
    };
    let report = fit_report(form, &pts, order, fix_mx0)?;
    print!("{report}");
    Ok(if report.contains("NOT CONVERGED") { ExitCode::FAILURE } else { ExitCode::SUCCESS })
}

fn info() -> musclewrap::Result<ExitCode> {
    use musclewrap::gpu::{adapters, BackendChoice, GpuContext};
    let choice = BackendChoice::from_env()?;
    println!("MUSCLEWRAP_BACKEND: {choice:?}");
    let seen = adapters(BackendChoice::Auto);
    println!("adapters seen ({}):", seen.len());
    for a in &seen {
        println!("  {a}  driver: {}", a.driver);
    }
    match GpuContext::open(choice)? {
        None => println!("chosen: none (everything runs on the CPU reference)"),
        Some(ctx) => {
            let l = &ctx.limits;
            println!("chosen: {}", ctx.adapter);
            println!("  max_storage_buffer_binding_size: {} bytes", l.max_storage_buffer_binding_size);
            println!("  max_buffer_size: {} bytes", l.max_buffer_size);
            println!("  max_compute_workgroups_per_dimension: {}", l.max_compute_workgroups_per_dimension);
            println!("  max_compute_invocations_per_workgroup: {}", l.max_compute_invocations_per_workgroup);
            println!("  max_storage_buffers_per_shader_stage: {}", l.max_storage_buffers_per_shader_stage);
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn eval(file: &str, device: Device) -> musclewrap::Result<ExitCode> {
    let io_err = |path: &str| {
        let path = path.to_string();
        move |source| musclewrap::Error::Io { path: path.clone(), source }
    };
    let input: Box<dyn BufRead> = if file == "-" {
        Box::new(std::io::stdin().lock())
    } else {
        Box::new(std::io::BufReader::new(std::fs::File::open(file).map_err(io_err(file))?))
    };
    let gpu = match device {
        Device::Cpu => None,
        Device::Gpu => {
            let ctx = musclewrap::gpu::GpuContext::from_env()?
                .ok_or_else(|| musclewrap::Error::Gpu("no GPU adapter found (try --device cpu)".into()))?;
            eprintln!("musclewrap: sphere and cylinder cases on {}", ctx.adapter);
            let pipes = musclewrap::gpu::cases::CasePipelines::new(&ctx)?;
            Some((ctx, pipes))
        }
    };
    let mut out = BufWriter::new(std::io::stdout().lock());
    let mut failed = 0usize;
    // Lines are read and answered in blocks, so that GPU cases go to the device together.
    let mut block: Vec<(usize, Result<jsonl::Case, serde_json::Value>)> = Vec::new();
    let mut lines = input.split(b'\n').enumerate();
    loop {
        let next = lines.next();
        let done = next.is_none();
        if let Some((n, bytes)) = next {
            let bytes = bytes.map_err(io_err(file))?;
            let parsed = match String::from_utf8(bytes) {
                Ok(line) if line.trim().is_empty() => continue,
                Ok(line) => jsonl::parse_case(&line).map_err(|(id, e)| jsonl::error_json(&id, &e)),
                Err(_) => Err(serde_json::json!({ "id": null, "error": "line is not valid UTF-8 text" })),
            };
            block.push((n, parsed));
        }
        if block.len() >= BLOCK || (done && !block.is_empty()) {
            let answers = jsonl::eval_cases(&block, gpu.as_ref().map(|(c, p)| (c, p)))?;
            for ((n, _), value) in block.iter().zip(answers) {
                let value = value.unwrap_or_else(|e| {
                    failed += 1;
                    eprintln!("musclewrap: {file} line {}: {}", n + 1, e["error"].as_str().unwrap_or(""));
                    e
                });
                writeln!(out, "{value}").map_err(io_err("stdout"))?;
            }
            block.clear();
        }
        if done {
            break;
        }
    }
    out.flush().map_err(io_err("stdout"))?;
    Ok(if failed == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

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
        /// on the GPU; double and capped cylinders on the CPU reference).
        #[arg(long, value_enum, default_value_t = Device::Cpu)]
        device: Device,
    },
    /// List the GPU adapters wgpu sees, the one musclewrap would choose and its limits.
    Info,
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

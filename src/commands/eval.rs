//! `musclewrap eval`: JSON Lines cases in, one result a line out, in input order.

use std::io::{BufRead, BufWriter, Write};
use std::process::ExitCode;

use crate::error::{Error, Result};
use crate::evaluate::gpu::cases::CasePipelines;
use crate::evaluate::gpu::GpuContext;
use crate::output::jsonl::{error_json, eval_cases, parse_case, EvalCase};

/// Cases read and answered together.
const BLOCK: usize = 65_536;

/// Where `eval` evaluates.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Device {
    /// The f64 CPU reference.
    Cpu,
    /// The GPU kernels where they exist.
    Gpu,
}

/// Arguments of `musclewrap eval`.
#[derive(clap::Args)]
pub struct Args {
    /// Input file, or `-` for standard input.
    #[arg(default_value = "-")]
    pub file: String,
    /// Where to evaluate: `cpu` (the f64 reference) or `gpu` (sphere and cylinder cases in f32
    /// on the GPU; double and capped cylinders and ellipsoids on the CPU reference).
    #[arg(long, value_enum, default_value_t = Device::Cpu)]
    pub device: Device,
}

/// Answers every case of the input; the exit code is non-zero when any line failed.
pub fn run(args: &Args) -> Result<ExitCode> {
    let file = args.file.as_str();
    let io_err = |path: &str| {
        let path = path.to_string();
        move |source| Error::Io { path: path.clone(), source }
    };
    let input: Box<dyn BufRead> = if file == "-" {
        Box::new(std::io::stdin().lock())
    } else {
        Box::new(std::io::BufReader::new(std::fs::File::open(file).map_err(io_err(file))?))
    };
    let gpu = match args.device {
        Device::Cpu => None,
        Device::Gpu => {
            let ctx = GpuContext::shared_from_env()?
                .ok_or_else(|| Error::Gpu("no GPU adapter found (try --device cpu)".into()))?;
            eprintln!("musclewrap: sphere and cylinder cases on {}", ctx.adapter);
            let pipes = CasePipelines::new(&ctx)?;
            Some((ctx, pipes))
        }
    };
    let mut out = BufWriter::new(std::io::stdout().lock());
    let mut failed = 0usize;
    // Lines are read and answered in blocks, so that GPU cases go to the device together. A
    // line ends at LF, CR LF or a lone CR.
    let mut block: Vec<(usize, std::result::Result<EvalCase, serde_json::Value>)> = Vec::new();
    let mut chunks = input.split(b'\n');
    let mut pending: std::collections::VecDeque<Vec<u8>> = Default::default();
    let mut n = 0usize;
    loop {
        if pending.is_empty() {
            if let Some(bytes) = chunks.next() {
                let mut bytes = bytes.map_err(io_err(file))?;
                if bytes.last() == Some(&b'\r') {
                    bytes.pop(); // CR LF: one line end
                }
                pending.extend(bytes.split(|&b| b == b'\r').map(<[u8]>::to_vec));
            }
        }
        let next = pending.pop_front();
        let done = next.is_none();
        if let Some(bytes) = next {
            n += 1;
            let parsed = match String::from_utf8(bytes) {
                Ok(line) if line.trim().is_empty() => continue,
                Ok(line) => parse_case(&line).map_err(|(id, e)| error_json(&id, &e)),
                Err(_) => Err(serde_json::json!({ "id": null, "error": "line is not valid UTF-8 text" })),
            };
            block.push((n - 1, parsed));
        }
        if block.len() >= BLOCK || (done && !block.is_empty()) {
            let answers = eval_cases(&block, gpu.as_ref().map(|(c, p)| (c, p)))?;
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

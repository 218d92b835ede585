//! The musclewrap command line: thin, everything it does is a library call.

use std::io::{BufRead, BufWriter, Write};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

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
        /// Where to evaluate.
        #[arg(long, value_enum, default_value_t = Device::Cpu)]
        device: Device,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum Device {
    /// The f64 CPU reference.
    Cpu,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let outcome = match cli.command {
        Command::Eval { file, device: Device::Cpu } => eval(&file),
    };
    match outcome {
        Ok(code) => code,
        Err(e) => {
            eprintln!("musclewrap: {e}");
            ExitCode::FAILURE
        }
    }
}

fn eval(file: &str) -> musclewrap::Result<ExitCode> {
    let io_err = |path: &str| {
        let path = path.to_string();
        move |source| musclewrap::Error::Io { path: path.clone(), source }
    };
    let input: Box<dyn BufRead> = if file == "-" {
        Box::new(std::io::stdin().lock())
    } else {
        Box::new(std::io::BufReader::new(std::fs::File::open(file).map_err(io_err(file))?))
    };
    let mut out = BufWriter::new(std::io::stdout().lock());
    let mut failed = 0usize;
    for (n, bytes) in input.split(b'\n').enumerate() {
        let bytes = bytes.map_err(io_err(file))?;
        let value = match String::from_utf8(bytes) {
            Ok(line) if line.trim().is_empty() => continue,
            Ok(line) => musclewrap::io::jsonl::eval_line(&line),
            Err(_) => Err(serde_json::json!({ "id": null, "error": "line is not valid UTF-8 text" })),
        };
        let value = value.unwrap_or_else(|e| {
            failed += 1;
            eprintln!("musclewrap: {file} line {}: {}", n + 1, e["error"].as_str().unwrap_or(""));
            e
        });
        writeln!(out, "{value}").map_err(io_err("stdout"))?;
    }
    out.flush().map_err(io_err("stdout"))?;
    Ok(if failed == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

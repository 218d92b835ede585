//! `musclewrap info`: the GPU adapters wgpu sees, the one musclewrap would choose and its limits.

use std::process::ExitCode;

use crate::error::Result;
use crate::evaluate::gpu::{adapters, BackendChoice, GpuContext};

/// Prints the adapters and the chosen one's limits.
pub fn run() -> Result<ExitCode> {
    let choice = BackendChoice::from_env()?;
    let named = match choice {
        BackendChoice::Auto => "not set (auto)",
        BackendChoice::Vulkan => "vulkan",
        BackendChoice::Gl => "gl",
        BackendChoice::Cpu => "cpu",
    };
    println!("MUSCLEWRAP_BACKEND: {named}");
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
            if ctx.adapter.is_software() && choice == BackendChoice::Auto {
                println!(
                    "  a software adapter, slower than the CPU path: `sweep --device auto` evaluates on the CPU; \
                     --device gpu or MUSCLEWRAP_BACKEND=vulkan|gl takes this adapter"
                );
            }
            println!("  max_storage_buffer_binding_size: {} bytes", l.max_storage_buffer_binding_size);
            println!("  max_buffer_size: {} bytes", l.max_buffer_size);
            println!("  max_compute_workgroups_per_dimension: {}", l.max_compute_workgroups_per_dimension);
            println!("  max_compute_invocations_per_workgroup: {}", l.max_compute_invocations_per_workgroup);
            println!("  max_storage_buffers_per_shader_stage: {}", l.max_storage_buffers_per_shader_stage);
        }
    }
    Ok(ExitCode::SUCCESS)
}

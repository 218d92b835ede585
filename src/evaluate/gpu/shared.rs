//! One device a process, for callers that make an evaluator a call (the Python module).

use super::{BackendChoice, GpuContext};
use crate::error::Result;

impl GpuContext {
    /// [`GpuContext::from_env`] opened once a process for each choice of `MUSCLEWRAP_BACKEND`
    /// and shared from then on (an error is not kept: the next call tries again), for callers
    /// that make an evaluator a call, where opening a device costs more than a small batch.
    pub fn shared_from_env() -> Result<Option<GpuContext>> {
        static SHARED: std::sync::Mutex<Vec<(BackendChoice, Option<GpuContext>)>> = std::sync::Mutex::new(Vec::new());
        let choice = BackendChoice::from_env()?;
        let mut shared = SHARED.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some((_, ctx)) = shared.iter().find(|(c, _)| *c == choice) {
            return Ok(ctx.clone());
        }
        let ctx = GpuContext::open(choice)?;
        shared.push((choice, ctx.clone()));
        Ok(ctx)
    }
}

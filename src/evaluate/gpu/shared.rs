//! One device a process: every evaluator, `bench` and `eval` share it (opening one costs more
//! than a small batch; the Python module makes an evaluator a call).

use super::{BackendChoice, GpuContext};
use crate::error::{Error, Result};

impl GpuContext {
    /// [`GpuContext::from_env`] opened once a process for each choice of `MUSCLEWRAP_BACKEND`
    /// and shared from then on (an error is not kept: the next call tries again). A
    /// process forked from one that had opened them opens its own (the parent's are left as
    /// they are: a device does not survive a fork).
    pub fn shared_from_env() -> Result<Option<GpuContext>> {
        type Shared = (u32, Vec<(BackendChoice, Option<GpuContext>)>);
        static SHARED: std::sync::Mutex<Shared> = std::sync::Mutex::new((0, Vec::new()));
        let choice = BackendChoice::from_env()?;
        let mut shared = SHARED.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let pid = std::process::id();
        if shared.0 != pid {
            // The parent's devices: never used or dropped here.
            std::mem::forget(std::mem::take(&mut shared.1));
            shared.0 = pid;
        }
        if let Some((_, ctx)) = shared.1.iter().find(|(c, _)| *c == choice) {
            return Ok(ctx.clone());
        }
        let ctx = GpuContext::open(choice)?;
        shared.1.push((choice, ctx.clone()));
        Ok(ctx)
    }

    /// `make`'s device calls inside a validation error scope, the device's other scopes kept
    /// out meanwhile (threads sharing a device share its one stack of scopes); a validation
    /// error is an error naming `what`.
    pub fn validated<T>(&self, what: &str, make: impl FnOnce() -> T) -> Result<T> {
        let _held = self.scopes.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let made = make();
        match pollster::block_on(scope.pop()) {
            Some(e) => Err(Error::Gpu(format!("{what}: {e}"))),
            None => Ok(made),
        }
    }
}

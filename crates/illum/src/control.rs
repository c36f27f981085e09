//! Controlling a running render: its progress and its cancellation, the hooks every backend
//! and driver takes (re-exported as `illum::render::{RenderOptions, Cancelled}`).

use std::sync::atomic::{AtomicBool, Ordering};

/// The render was stopped through [`RenderOptions::cancel`].
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[error("the render was cancelled")]
pub struct Cancelled;

/// Hooks into a running render.
#[derive(Default)]
pub struct RenderOptions<'a> {
    /// Called from worker threads with the number of rows finished so far.
    pub progress: Option<&'a (dyn Fn(u32) + Sync)>,
    /// Set to stop the render; rows not yet started are skipped.
    pub cancel: Option<&'a AtomicBool>,
}

impl RenderOptions<'_> {
    /// Whether the cancel flag is set.
    #[must_use]
    #[inline]
    pub fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }
}

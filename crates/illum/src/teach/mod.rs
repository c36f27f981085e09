//! The teaching tools: the lecture's figures, "explain this pixel", and the image split into
//! the terms of the equation. Each of them runs the render's own pixel path
//! ([`crate::integrator`]) and reads its numbers, so what they show is what the render computed.

pub mod explain;
pub mod figures;
pub mod grade;
pub mod passes;

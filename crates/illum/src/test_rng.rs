//! A small deterministic generator (xorshift) for the crate's unit tests, so they need no
//! crate for their random rays and shapes.

use glam::Vec3A;

/// Marsaglia's xorshift64 (shifts 13, 7, 17), seeded by the caller.
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    /// A float in [0, 1) from the state's top 24 bits.
    pub(crate) fn f(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }

    /// A point in the cube [−scale, scale)³.
    pub(crate) fn v(&mut self, scale: f32) -> Vec3A {
        Vec3A::new(self.f() - 0.5, self.f() - 0.5, self.f() - 0.5) * 2.0 * scale
    }

    /// A unit direction (from the cube, away from its centre).
    pub(crate) fn dir(&mut self) -> Vec3A {
        loop {
            let d = self.v(1.0);
            if d.length_squared() > 0.01 {
                return d.normalize();
            }
        }
    }
}

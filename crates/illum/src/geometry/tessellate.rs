//! Shapes turned into triangle meshes.

use super::{Face, Mesh, Transform};
use glam::Vec3A;
use std::f32::consts::PI;

/// A latitude–longitude sphere: `stacks` bands from pole to pole, `slices` around the y axis,
/// with the exact normals `(p − center)/radius` at its vertices. Every triangle is wound
/// counter-clockwise seen from outside, so face normals point out.
///
/// ```
/// use illum::geometry::uv_sphere;
/// use glam::Vec3A;
/// let m = uv_sphere(Vec3A::ZERO, 1.0, 8, 16, 0);
/// // two pole fans of 16 triangles and 6 bands of 32
/// assert_eq!(m.triangles.len(), 2 * 16 + 6 * 32);
/// ```
///
/// # Panics
/// If `stacks < 2` or `slices < 3`.
#[must_use]
pub fn uv_sphere(center: Vec3A, radius: f32, stacks: u32, slices: u32, material: u32) -> Mesh {
    assert!(
        stacks >= 2 && slices >= 3,
        "a sphere needs ≥ 2 stacks and ≥ 3 slices"
    );
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    // Vertex (i, j): latitude i in 0..=stacks from +y, longitude j in 0..slices.
    let index = |i: u32, j: u32| -> u32 {
        if i == 0 {
            0
        } else if i == stacks {
            1 + (stacks - 1) * slices
        } else {
            1 + (i - 1) * slices + (j % slices)
        }
    };
    positions.push(center + radius * Vec3A::Y);
    normals.push(Vec3A::Y);
    for i in 1..stacks {
        let theta = PI * i as f32 / stacks as f32;
        for j in 0..slices {
            let phi = 2.0 * PI * j as f32 / slices as f32;
            let n = Vec3A::new(
                theta.sin() * phi.sin(),
                theta.cos(),
                theta.sin() * phi.cos(),
            );
            positions.push(center + radius * n);
            normals.push(n);
        }
    }
    positions.push(center - radius * Vec3A::Y);
    normals.push(-Vec3A::Y);
    let mut tris = Vec::new();
    for i in 0..stacks {
        for j in 0..slices {
            let (a, b) = (index(i, j), index(i, j + 1));
            let (c, d) = (index(i + 1, j), index(i + 1, j + 1));
            if i != 0 {
                tris.push(Face {
                    v: [a, c, b],
                    n: Some([a, c, b]),
                    material,
                });
            }
            if i != stacks - 1 {
                tris.push(Face {
                    v: [b, c, d],
                    n: Some([b, c, d]),
                    material,
                });
            }
        }
    }
    Mesh::new(
        &positions,
        &normals,
        &tris,
        &Transform::default(),
        format!("uv_sphere({stacks}×{slices})"),
    )
}

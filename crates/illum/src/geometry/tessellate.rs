//! Shapes turned into triangle meshes.

use super::{Face, Mesh, Transform};
use glam::{Vec2, Vec3A};
use std::f32::consts::PI;

/// A latitude–longitude sphere: `stacks` bands from pole to pole, `slices` around the y axis,
/// with the exact normals `(p − center)/radius` at its vertices and the sphere's texture
/// coordinates ([`Shape::surface_uv`](super::Shape::surface_uv): u = ½ + φ/2π, v = 1 − θ/π;
/// the seam's column repeated at u + 1, each pole's texcoord at its triangle's middle
/// longitude). Every triangle is wound counter-clockwise seen from outside, so face normals
/// point out.
///
/// ```
/// use illum::geometry::uv_sphere;
/// use glam::{Vec2, Vec3A};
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
    // Texture coordinates on a (stacks + 1) × (slices + 1) grid, (i, j) at (½ + j/slices,
    // 1 − i/stacks); a pole's triangles use (½ + (j + ½)/slices) at their pole.
    let mut texcoords = Vec::new();
    let mut face_texcoords = Vec::new();
    let mut texcoord = |i: u32, j: f32| -> u32 {
        texcoords.push(Vec2::new(
            0.5 + j / slices as f32,
            1.0 - i as f32 / stacks as f32,
        ));
        texcoords.len() as u32 - 1
    };
    for i in 0..stacks {
        for j in 0..slices {
            let (a, b) = (index(i, j), index(i, j + 1));
            let (c, d) = (index(i + 1, j), index(i + 1, j + 1));
            let jf = j as f32;
            let top = |k: f32| if i == 0 { jf + 0.5 } else { k };
            let bottom = |k: f32| if i + 1 == stacks { jf + 0.5 } else { k };
            if i != 0 {
                tris.push(Face {
                    v: [a, c, b],
                    n: Some([a, c, b]),
                    material,
                });
                face_texcoords.push(Some([
                    texcoord(i, top(jf)),
                    texcoord(i + 1, bottom(jf)),
                    texcoord(i, top(jf + 1.0)),
                ]));
            }
            if i != stacks - 1 {
                tris.push(Face {
                    v: [b, c, d],
                    n: Some([b, c, d]),
                    material,
                });
                face_texcoords.push(Some([
                    texcoord(i, top(jf + 1.0)),
                    texcoord(i + 1, bottom(jf)),
                    texcoord(i + 1, bottom(jf + 1.0)),
                ]));
            }
        }
    }
    Mesh::new_textured(
        &positions,
        &normals,
        &texcoords,
        &tris,
        &face_texcoords,
        &Transform::default(),
        format!("uv_sphere({stacks}×{slices})"),
    )
}

/// A unit sphere with a radial displacement, `r = 1 + 0.05·sin(12θ)·sin(12φ)` (θ from the +y
/// pole, φ around y from +x), as a Wavefront OBJ: `slices` vertices a ring, `stacks` bands
/// from pole to pole (a fan at each pole), faces counter-clockwise seen from outside, and no
/// normals (illum computes them, angle-weighted). The same text on every machine: the
/// coordinates are printed to 6 decimals. The benchmarks' 1,000,000-triangle mesh is
/// `displaced_sphere_obj(1000, 501)`, which `illum bench --prepare` writes.
#[must_use]
pub fn displaced_sphere_obj(slices: usize, stacks: usize) -> String {
    use std::f64::consts::PI;
    use std::fmt::Write as _;
    let vertices = (stacks - 1) * slices + 2;
    let triangles = 2 * slices * (stacks - 1);
    let mut s = String::with_capacity(vertices * 32 + triangles * 24);
    let _ = writeln!(
        s,
        "# illum benchmark mesh, written by `illum bench --prepare`: a sphere of {slices} × \
         {stacks} with r = 1 + 0.05 sin(12θ) sin(12φ)\n# {vertices} vertices, {triangles} \
         triangles"
    );
    let mut vertex = |theta: f64, phi: f64| {
        let r = 1.0 + 0.05 * (12.0 * theta).sin() * (12.0 * phi).sin();
        let (x, y, z) = (
            r * theta.sin() * phi.cos(),
            r * theta.cos(),
            r * theta.sin() * phi.sin(),
        );
        // No "-0.000000": the sign of a zero depends on rounding details.
        let clean = |v: f64| if v.abs() < 5e-7 { 0.0 } else { v };
        let _ = writeln!(s, "v {:.6} {:.6} {:.6}", clean(x), clean(y), clean(z));
    };
    vertex(0.0, 0.0);
    for i in 1..stacks {
        let theta = PI * i as f64 / stacks as f64;
        for j in 0..slices {
            vertex(theta, 2.0 * PI * j as f64 / slices as f64);
        }
    }
    vertex(PI, 0.0);
    // 1-based: the north pole is 1, ring i (1..stacks) slice j is 2 + (i − 1)·slices + j.
    let at = |i: usize, j: usize| 2 + (i - 1) * slices + j % slices;
    let south = 2 + (stacks - 1) * slices;
    for j in 0..slices {
        let _ = writeln!(s, "f 1 {} {}", at(1, j + 1), at(1, j));
    }
    for i in 1..stacks - 1 {
        for j in 0..slices {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            let _ = writeln!(s, "f {a} {c} {b}\nf {a} {d} {c}");
        }
    }
    for j in 0..slices {
        let _ = writeln!(
            s,
            "f {} {} {south}",
            at(stacks - 1, j),
            at(stacks - 1, j + 1)
        );
    }
    s
}

#[cfg(test)]
mod displaced_tests {
    use super::displaced_sphere_obj;

    #[test]
    fn the_displaced_sphere_is_closed_outward_and_counted() {
        let (slices, stacks) = (24, 13);
        let text = displaced_sphere_obj(slices, stacks);
        let v: Vec<[f64; 3]> = text
            .lines()
            .filter_map(|l| l.strip_prefix("v "))
            .map(|l| {
                let c: Vec<f64> = l.split(' ').map(|x| x.parse().unwrap()).collect();
                [c[0], c[1], c[2]]
            })
            .collect();
        let f: Vec<[usize; 3]> = text
            .lines()
            .filter_map(|l| l.strip_prefix("f "))
            .map(|l| {
                let c: Vec<usize> = l.split(' ').map(|x| x.parse().unwrap()).collect();
                [c[0] - 1, c[1] - 1, c[2] - 1]
            })
            .collect();
        assert_eq!(v.len(), (stacks - 1) * slices + 2);
        assert_eq!(f.len(), 2 * slices * (stacks - 1));
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let mut edges = std::collections::HashMap::new();
        for t in &f {
            let [a, b, c] = t.map(|i| v[i]);
            let (e1, e2) = (sub(b, a), sub(c, a));
            let n = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let centroid = [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0);
            let outward: f64 = (0..3).map(|k| n[k] * centroid[k]).sum();
            assert!(outward > 0.0, "triangle {t:?} faces inward");
            for (p, q) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *edges.entry((p, q)).or_insert(0) += 1;
            }
        }
        // Closed and consistently wound: every directed edge once, and its reverse once.
        for (&(p, q), &n) in &edges {
            assert_eq!(n, 1);
            assert_eq!(edges.get(&(q, p)), Some(&1), "edge {p}–{q} has no twin");
        }
    }
}

//! The z-buffer rasterizer: against the ray caster on every example scene, and against closed
//! forms for clipping, the fill rule and depth ordering.

use illum::film::Film;
use illum::geometry::Shape;
use illum::integrator::{Integrator, Scratch};
use illum::raster::{raster_scene, Rasterizer};
use illum::scene::{Backend, Interpolation};
use illum::Hit;
use illum::{render, Scene};
use std::path::{Path, PathBuf};

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("illum-raster-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A scene around one or more OBJ meshes written to a temporary folder.
fn mesh_scene(name: &str, head: &str, meshes: &[&str]) -> Scene {
    let dir = temp_dir(name);
    let mut text = format!("{head}\n[material.m0]\nkd = 0.5\n[material.m1]\nkd = 0.7\n");
    for (i, obj) in meshes.iter().enumerate() {
        std::fs::write(dir.join(format!("m{i}.obj")), obj).unwrap();
        text += &format!("[[object]]\nkind = \"mesh\"\npath = \"m{i}.obj\"\nmaterial = \"m{i}\"\n");
    }
    Scene::from_toml_in(&format!("{name}.toml"), &text, &dir).unwrap_or_else(|e| panic!("{e}"))
}

/// An orthographic camera on +z, one world unit per pixel: pixel (i, j)'s centre is at
/// world (i + 0.5 − w/2, h/2 − j − 0.5).
fn ortho_head(w: u32, h: u32, extra: &str) -> String {
    format!(
        "[image]\nwidth = {w}\nheight = {h}\n[camera]\nprojection = \"orthographic\"\neye = [0, 0, 10]\nheight = {h}\n[render]\nbackend = \"raster\"\n{extra}\n[[light]]\nkind = \"directional\"\ndirection = [0, 0, -1]\n"
    )
}

fn obj(vertices: &[[f32; 3]], faces: &[[usize; 3]]) -> String {
    let mut s = String::new();
    for v in vertices {
        s += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    for f in faces {
        s += &format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
    }
    s
}

// ---------------------------------------------------------------------------------------------
// Closed forms

/// A floor triangle in y = −c (c = 1.1) from z = −10 in front of the eye to z = +10 behind it,
/// seen by a 90° camera at the origin looking down −z. Its corner behind the eye must be
/// clipped, not projected (it would land mirrored), and the triangle not dropped. A floor point
/// (x, −c, z), z < 0, lands at sx = x/(−z), sy = c/z; the edges x = −5 + z/2 and x = 5 − z/2
/// land on the lines sx = (5/c) sy − 1/2 and sx = −(5/c) sy + 1/2, the far edge z = −10 on
/// sy = −c/10, and the near part runs off the bottom of the image. So pixel (i, j) is covered
/// exactly when sy < −c/10 and |sx| < 1/2 − (5/c) sy (no pixel centre is within 0.005 of
/// these lines).
#[test]
fn a_triangle_through_the_near_plane_is_clipped_not_lost() {
    let (w, h) = (64u32, 48u32);
    let c = 1.1f64;
    let head = format!(
        "[image]\nwidth = {w}\nheight = {h}\n[camera]\neye = [0, 0, 0]\nlook_at = [0, 0, -1]\nfov_y = 90\n[render]\nbackend = \"raster\"\n"
    );
    let tri = obj(
        &[[-10.0, -1.1, -10.0], [10.0, -1.1, -10.0], [0.0, -1.1, 10.0]],
        &[[0, 1, 2]],
    );
    let scene = mesh_scene("near", &head, &[&tri]);
    let raster = Rasterizer::new(&scene);
    // One corner behind: the clipped polygon has four or more corners, so two or more triangles.
    assert!(raster.triangle_count() >= 2, "{}", raster.triangle_count());
    let coverage = raster.coverage();
    let hits = raster.hits();
    let aspect = w as f64 / h as f64;
    let mut covered = 0;
    for j in 0..h {
        for i in 0..w {
            // fov 90°: half-height 1, half-width = aspect.
            let sx = (2.0 * (i as f64 + 0.5) / w as f64 - 1.0) * aspect;
            let sy = 1.0 - 2.0 * (j as f64 + 0.5) / h as f64;
            let inside = sy < -c / 10.0 && sx.abs() < 0.5 - 5.0 / c * sy;
            let k = (j * w + i) as usize;
            assert_eq!(coverage[k], u32::from(inside), "pixel ({i}, {j})");
            covered += usize::from(inside);
            if inside {
                // The ray (sx, sy, −1)/|·| meets y = −c at t = c |(sx, sy, −1)| / (−sy).
                let t = c * (sx * sx + sy * sy + 1.0).sqrt() / -sy;
                let hit = hits[k].expect("covered");
                assert!((f64::from(hit.t) - t).abs() < 1e-5 * t, "{} vs {t}", hit.t);
            }
        }
    }
    // The bottom 21 rows (sy < −0.11), nearly all of their pixels.
    assert!(covered > 21 * 56, "{covered}");
    // Wholly behind the eye: nothing reaches the divide.
    let behind = obj(
        &[[-1.0, -1.0, 1.0], [1.0, -1.0, 1.0], [0.0, 1.0, 2.0]],
        &[[0, 1, 2]],
    );
    let scene = mesh_scene("behind", &head, &[&behind]);
    assert_eq!(Rasterizer::new(&scene).triangle_count(), 0);
}

/// The same in orthographic: the eye plane is the near plane (orthographic rays start there),
/// so a triangle through it covers exactly the pixels whose centres its front part covers.
#[test]
fn orthographic_clips_at_the_eye_plane() {
    // Camera at z = 10 looking down −z; a triangle rising from z = 0 along its base (y = −8,
    // x ∈ [−8, 8]) to z = 20 at its apex (0, 8): the part above y = 0 has z > 10 and lies
    // behind the eye plane. What is left is the lower half of the upright triangle.
    let (w, h) = (32u32, 32u32);
    let tri = obj(
        &[[-8.0, -8.0, 0.0], [8.0, -8.0, 0.0], [0.0, 8.0, 20.0]],
        &[[0, 1, 2]],
    );
    let scene = mesh_scene("ortho-near", &ortho_head(w, h, ""), &[&tri]);
    let coverage = Rasterizer::new(&scene).coverage();
    for j in 0..h {
        for i in 0..w {
            let (x, y) = (i as f64 + 0.5 - 16.0, 16.0 - j as f64 - 0.5);
            // Inside the projected triangle and in front of the eye plane (z = 10(y + 8)/16 < 10).
            let inside = y > -8.0 && y < 0.0 && x.abs() < 8.0 * (8.0 - y) / 16.0;
            assert_eq!(
                coverage[(j * w + i) as usize],
                u32::from(inside),
                "({i}, {j})"
            );
        }
    }
}

/// Eight triangles around a vertex at a pixel centre, their shared edges running
/// horizontally, vertically and diagonally through pixel centres: the top-left rule gives
/// every sample inside the star to exactly one triangle — on the shared edges and at the
/// shared vertex too.
#[test]
fn shared_edges_are_drawn_exactly_once() {
    let (w, h) = (40u32, 40u32);
    // World (0.5, 0.5) is pixel (20, 19)'s centre; pixel centres are at half-integers.
    let c = [0.5f32, 0.5, 0.0];
    let r = 12.0;
    let mut v = vec![c];
    for k in 0..8 {
        let a = std::f32::consts::FRAC_PI_4 * k as f32;
        // On the square of half-side r: so edges are axis-aligned or diagonal.
        let (dx, dy) = (a.cos(), a.sin());
        let s = r / dx.abs().max(dy.abs());
        v.push([c[0] + (s * dx).round(), c[1] + (s * dy).round(), 0.0]);
    }
    let faces: Vec<[usize; 3]> = (0..8).map(|k| [0, 1 + k, 1 + (k + 1) % 8]).collect();
    // Tilt the star out of the image plane too: a different depth at each outer corner does
    // not change coverage.
    for (k, p) in v.iter_mut().enumerate().skip(1) {
        p[2] = k as f32 * 0.25;
    }
    let scene = mesh_scene("star", &ortho_head(w, h, ""), &[&obj(&v, &faces)]);
    let raster = Rasterizer::new(&scene);
    let coverage = raster.coverage();
    let (mut on_edges, mut inside_count) = (0, 0);
    for j in 0..h {
        for i in 0..w {
            let (x, y) = (i as f32 + 0.5 - 20.0 - c[0], 20.0 - j as f32 - 0.5 - c[1]);
            let n = coverage[(j * w + i) as usize];
            if x.abs().max(y.abs()) < r {
                assert_eq!(n, 1, "pixel ({i}, {j}) is covered {n} times");
                inside_count += 1;
                on_edges += usize::from(x == 0.0 || y == 0.0 || x.abs() == y.abs());
            } else if x.abs().max(y.abs()) > r {
                assert_eq!(n, 0, "pixel ({i}, {j}) outside");
            } else {
                assert!(
                    n <= 1,
                    "pixel ({i}, {j}) on the boundary is covered {n} times"
                );
            }
        }
    }
    // 4 lines through the centre, 23 samples each inside the square, the centre counted once.
    assert_eq!(on_edges, 4 * 23 - 3);
    assert_eq!(inside_count, 23 * 23);
    // The same with back-face culling: the star faces the camera, nothing changes; turned
    // around it disappears.
    let scene = mesh_scene(
        "star-cull",
        &ortho_head(w, h, "cull = \"back\""),
        &[&obj(&v, &faces)],
    );
    assert_eq!(Rasterizer::new(&scene).coverage(), coverage);
    let flipped: Vec<[usize; 3]> = faces.iter().map(|f| [f[0], f[2], f[1]]).collect();
    let scene = mesh_scene(
        "star-back",
        &ortho_head(w, h, "cull = \"back\""),
        &[&obj(&v, &flipped)],
    );
    assert_eq!(Rasterizer::new(&scene).triangle_count(), 0);
}

/// Two interpenetrating triangles: A in z = 0, B in z = 0.3 (x − 0.3 y). B is nearer where
/// x > 0.3 y, so their line of intersection x = 0.3 y, z = 0 (slanted on screen) must
/// separate them pixel for pixel, in orthographic and in perspective: a pixel shows B exactly
/// when its ray meets z = 0 at a point with x > 0.3 y.
#[test]
fn interpenetrating_triangles_meet_on_their_line_of_intersection() {
    let (w, h) = (48u32, 48u32);
    let big = 20.0f32;
    let a = obj(
        &[[-big, -big, 0.0], [big, -big, 0.0], [0.0, big, 0.0]],
        &[[0, 1, 2]],
    );
    // Scaled by 0.3 to stay in front of the orthographic eye plane (z = 10).
    let z = |x: f32, y: f32| 0.3 * (x - 0.3 * y);
    let b = obj(
        &[
            [-big, -big, z(-big, -big)],
            [big, -big, z(big, -big)],
            [0.0, big, z(0.0, big)],
        ],
        &[[0, 1, 2]],
    );
    for (name, head) in [
        ("ortho", ortho_head(w, h, "")),
        (
            "persp",
            format!(
                "[image]\nwidth = {w}\nheight = {h}\n[camera]\neye = [0, 0, 60]\nfov_y = 30\n[render]\nbackend = \"raster\"\n[[light]]\nkind = \"directional\"\ndirection = [0, 0, -1]\n"
            ),
        ),
    ] {
        let scene = mesh_scene(&format!("cross-{name}"), &head, &[&a, &b]);
        let hits = Rasterizer::new(&scene).hits();
        let tracer = Integrator::new(&scene);
        let mut checked = 0;
        for j in 0..h {
            for i in 0..w {
                let ray = tracer.frame().ray(i as f32 + 0.5, j as f32 + 0.5);
                // Where the ray meets z = 0 (A's plane): B is in front iff x > 0.3 y there.
                let t0 = -ray.origin.z / ray.dir.z;
                let p = ray.origin + t0 * ray.dir;
                let side = p.x - 0.3 * p.y;
                let in_both = p.y > -big + 1.0 && p.x.abs() < (big - p.y) / 2.0 - 1.0;
                if !in_both || side.abs() < 1e-3 {
                    continue;
                }
                let hit: Hit = hits[(j * w + i) as usize].expect("covered");
                let expected = if side > 0.0 { 1 } else { 0 };
                assert_eq!(hit.object, expected, "{name}: pixel ({i}, {j}), x − 0.3y = {side}");
                checked += 1;
            }
        }
        assert!(checked > 500, "{name}: {checked}");
    }
}

/// Culling keeps a closed surface seen from outside unchanged and halves what is drawn.
#[test]
fn back_face_culling_keeps_closed_surfaces() {
    let text = "[image]\nwidth = 64\nheight = 48\n[render]\nbackend = \"raster\"\n[[light]]\nkind = \"point\"\nposition = [-5, 5, 5]\n[[object]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1.2\n";
    let both = raster_scene(&Scene::from_toml("a.toml", text).unwrap());
    let front = raster_scene(
        &Scene::from_toml(
            "b.toml",
            &text.replace("[render]", "[render]\ncull = \"back\""),
        )
        .unwrap(),
    );
    let (rb, rf) = (Rasterizer::new(&both), Rasterizer::new(&front));
    assert!(
        rf.triangle_count() * 10 < rb.triangle_count() * 6,
        "{} {}",
        rf.triangle_count(),
        rb.triangle_count()
    );
    assert_eq!(render(&both), render(&front));
}

#[test]
fn scene_keys() {
    let s = Scene::from_toml(
        "k.toml",
        "[render]\nbackend = \"raster\"\ncull = \"back\"\n",
    )
    .unwrap();
    assert_eq!(s.backend, Backend::Raster);
    assert_eq!(s.cull, illum::scene::Cull::Back);
    let e = Scene::from_toml("k.toml", "[render]\ncull = \"front\"\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "k.toml:2:8: `render.cull` is \"front\": expected one of \"none\", \"back\""
    );
}

/// One writer per pixel and no shared state: the same bytes for 1, 2 and 3 threads.
#[test]
fn same_image_for_any_thread_count() {
    let mut scene = Scene::load(&scenes_dir().join("spot.toml")).unwrap();
    scene.image.width = 150;
    scene.image.height = 110;
    scene.backend = Backend::Raster;
    let films: Vec<Film> = [1, 2, 3]
        .iter()
        .map(|&n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(|| render(&scene))
        })
        .collect();
    assert!(films[0] == films[1] && films[1] == films[2]);
}

// ---------------------------------------------------------------------------------------------
// Against the ray caster

/// What one comparison found.
#[derive(Debug, Default)]
struct Agreement {
    /// Pixels covered by both with the same surface.
    both: usize,
    /// Pixels covered by one backend only, or by different surfaces: silhouettes, each on an
    /// edge of the triangle one of the backends saw.
    silhouette: usize,
    /// Largest |Δ| (0..1, clamped colours) where both see the same surface.
    worst: f32,
    /// Same surface but |Δ| > 1/255: a shadow, reflection or refraction edge whose sub-pixel
    /// position moved with the hit point (allowed only where the ray-cast image itself jumps
    /// by as much between neighbours).
    secondary_edges: usize,
    /// Same surface, |Δ| > 1/255, the sample on an edge two facets share (exactly, up to
    /// rounding) and each backend giving it to a different facet: a tie, which shows only under
    /// flat shading.
    ties: usize,
    /// The same, but not explained by the image's own variation: must be 0.
    unexplained: usize,
}

const TOLERANCE: f32 = 1.0 / 255.0 + 1e-6;

fn clamp(c: glam::Vec3A) -> glam::Vec3A {
    c.clamp(glam::Vec3A::ZERO, glam::Vec3A::ONE)
}

/// Rasterize and ray-cast the same derived scene at samples = 1 and compare pixel by pixel.
fn compare(scene: &Scene) -> Agreement {
    assert_eq!(scene.image.samples, 1);
    let derived = raster_scene(scene);
    let (w, h) = (derived.image.width as usize, derived.image.height as usize);
    let raster = Rasterizer::new(&derived);
    let raster_hits = raster.hits();
    let raster_film = raster.render(&Default::default()).unwrap();
    let tracer = Integrator::new(&derived);
    let ray_hits: Vec<Option<Hit>> = (0..w * h)
        .map(|k| {
            let ray = tracer
                .frame()
                .ray((k % w) as f32 + 0.5, (k / w) as f32 + 0.5);
            tracer.camera_hit(&ray)
        })
        .collect();
    let mut ray_scene = derived.clone();
    ray_scene.backend = Backend::Raytrace;
    let ray_film = render(&ray_scene);
    // The rasterizer's film is exactly its hits, shaded by the integrator (whatever the
    // batches); tests/fast_path.rs holds the integrator to the scalar reference.
    let rays: Vec<_> = (0..w * h)
        .map(|k| {
            tracer
                .frame()
                .ray((k % w) as f32 + 0.5, (k / w) as f32 + 0.5)
        })
        .collect();
    let mut shaded = vec![glam::Vec3A::ZERO; w * h];
    tracer.shade_samples(&rays, &raster_hits, &mut shaded, &mut Scratch::default());
    assert_eq!(shaded, raster_film.pixels);
    let same = |a: &Option<Hit>, b: &Option<Hit>| match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => a.object == b.object && (a.t - b.t).abs() <= 1e-3 * a.t.max(b.t),
        _ => false,
    };
    let neighbours = |k: usize| {
        let (x, y) = ((k % w) as i64, (k / w) as i64);
        (-1i64..=1)
            .flat_map(move |dy| (-1i64..=1).map(move |dx| (x + dx, y + dy)))
            .filter(move |&(nx, ny)| {
                (nx, ny) != (x, y) && nx >= 0 && ny >= 0 && nx < w as i64 && ny < h as i64
            })
            .map(move |(nx, ny)| ny as usize * w + nx as usize)
    };
    // The sample lies on an edge of the triangle a backend saw (a barycentric weight ≈ 0;
    // 1e-4 is far above either backend's rounding and far below a pixel): there the two may
    // rightly differ. A plane has no edges in view.
    let on_edge = |h: &Option<Hit>| {
        h.is_some_and(|h| {
            let (u, v) = (h.shape.u, h.shape.v);
            matches!(derived.objects[h.object].shape, Shape::Mesh(_))
                && u.min(v).min(1.0 - u - v) < 1e-4
        })
    };
    let mut out = Agreement::default();
    for k in 0..w * h {
        let (r, c) = (&raster_hits[k], &ray_hits[k]);
        if !same(r, c) {
            assert!(
                on_edge(r) || on_edge(c),
                "pixel ({}, {}): raster {r:?}, ray {c:?}, not on an edge",
                k % w,
                k / w
            );
            out.silhouette += 1;
            continue;
        }
        if r.is_none() {
            continue;
        }
        out.both += 1;
        let (a, b) = (clamp(raster_film.pixels[k]), clamp(ray_film.pixels[k]));
        let d = (a - b).abs().max_element();
        if d <= TOLERANCE {
            out.worst = out.worst.max(d);
            continue;
        }
        let jump = neighbours(k)
            .map(|q| (clamp(ray_film.pixels[q]) - b).abs().max_element())
            .fold(0.0, f32::max);
        // On an edge two facets share either face is right: the top-left rule gives the
        // sample to one, the watertight ray test to one.
        let (rh, ch) = (r.unwrap(), c.unwrap());
        if rh.shape.triangle != ch.shape.triangle && on_edge(r) && on_edge(c) {
            out.ties += 1;
        } else if d <= jump + TOLERANCE {
            out.secondary_edges += 1;
        } else {
            out.unexplained += 1;
        }
    }
    out
}

/// Every example scene, small, in flat, Gouraud and Phong interpolation, spheres tessellated
/// identically for both: the same pixels covered except along silhouettes, and the same
/// shaded values within 1/255 where both see the same surface. With the ray-traced terms off
/// that holds for every such pixel; with them on, shadow, reflection and refraction edges
/// can move by the hit point's rounding (the hit itself agrees), and each such pixel must lie
/// on an edge of the ray-cast image at least as steep as its difference.
#[test]
fn rasterizer_agrees_with_the_ray_caster_on_every_example_scene() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 10);
    let mut worst: f32 = 0.0;
    eprintln!("scene                 interp   rays  covered silhouette worst×255 ties edges");
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        let base = Scene::from_toml_in(&file.display().to_string(), &text, &scenes_dir())
            .unwrap_or_else(|e| panic!("{e}"));
        for interpolation in [
            Interpolation::Flat,
            Interpolation::Gouraud,
            Interpolation::Phong,
        ] {
            for rays in [false, true] {
                let mut scene = base.clone();
                let aspect = scene.image.height as f32 / scene.image.width as f32;
                scene.image.width = 120;
                scene.image.height = (120.0 * aspect).round() as u32;
                scene.image.samples = 1;
                scene.shading.interpolation = interpolation;
                if !rays {
                    scene.shading.shadows = false;
                    scene.shading.max_depth = 0;
                }
                let a = compare(&scene);
                let name = file.file_name().unwrap().to_string_lossy();
                eprintln!(
                    "{name:<21} {:<8} {rays:<5} {:>7} {:>10} {:>9.2} {:>4} {:>5}",
                    format!("{interpolation:?}"),
                    a.both,
                    a.silhouette,
                    a.worst * 255.0,
                    a.ties,
                    a.secondary_edges
                );
                assert!(a.both > 0, "{name}: nothing covered");
                assert_eq!(
                    a.unexplained, 0,
                    "{name} {interpolation:?} rays {rays}: {a:?}"
                );
                if !rays {
                    assert_eq!(a.secondary_edges, 0, "{name} {interpolation:?}: {a:?}");
                }
                assert!(a.ties * 50 < a.both, "{name} {interpolation:?}: {a:?}");
                // Silhouettes are lines: a small share of what is covered.
                assert!(
                    a.silhouette * 20 < a.both,
                    "{name} {interpolation:?}: {a:?}"
                );
                worst = worst.max(a.worst);
            }
        }
    }
    assert!(worst <= TOLERANCE, "{worst}");
}

/// Sub-pixel samples sit where the ray caster puts them: with samples = 2 the two backends
/// still agree within 1/255 away from edges.
#[test]
fn samples_match_the_ray_caster() {
    let mut scene = Scene::load(&scenes_dir().join("cornell-box.toml")).unwrap();
    scene.image.width = 90;
    scene.image.height = 90;
    assert_eq!(scene.image.samples, 2);
    let derived = raster_scene(&scene);
    let raster = Rasterizer::new(&derived)
        .render(&Default::default())
        .unwrap();
    let ray = render(&derived);
    let far = raster
        .pixels
        .iter()
        .zip(&ray.pixels)
        .filter(|(a, b)| (clamp(**a) - clamp(**b)).abs().max_element() > TOLERANCE)
        .count();
    assert!(
        far * 200 < raster.pixels.len(),
        "{far} pixels differ by more than 1/255"
    );
}

//! The lecture's figures, each reproduced with the parameters it gives.

use crate::film::Film;
use crate::render::{render_with, Cancelled, RenderOptions};
use crate::scene::Scene;
use illum_shading::{Attenuation, Vec3A};

/// A figure: one or more panels rendered side by side, with a caption that states every
/// parameter.
#[derive(Clone, Debug)]
pub struct Figure {
    /// The name `illum figure NAME` takes.
    pub name: &'static str,
    /// A one-line title.
    pub title: &'static str,
    /// What the figure shows and with which parameters.
    pub caption: String,
    /// The panels, left to right.
    pub panels: Vec<Scene>,
    /// Each panel's scene file (TOML), from which it was read.
    pub texts: Vec<String>,
}

/// Every figure, in the order of the lecture.
#[must_use]
pub fn all() -> Vec<Figure> {
    vec![
        from_scene(
            "ambient-only",
            "Ambient light only",
            include_str!("../../../../scenes/ambient-only.toml"),
            "I = k_a I_a with I_a = 1, k_a = 0.6 (spheres) and 0.3 (floor): every face has the same \
             intensity whatever its orientation, so the spheres lose their edges and look like flat discs.",
        ),
        from_scene(
            "diffuse-only",
            "Diffuse reflection only",
            include_str!("../../../../scenes/diffuse-only.toml"),
            "I = k_d I_p N·L with k_d = 0.45, I_p = 1, I_a = 0: Lambert's law alone. Surfaces turned \
             away from the light (N·L ≤ 0) are black.",
        ),
        from_scene(
            "ambient-diffuse",
            "Ambient + diffuse",
            include_str!("../../../../scenes/ambient-diffuse.toml"),
            "I = k_a I_a + k_d I_p N·L with k_a = 0.1, k_d = 0.45, I_a = I_p = 1: the ambient term lifts \
             the unlit side off black, the diffuse term shows the shape.",
        ),
        Figure {
            name: "phong-grid",
            title: "The Phong model for different k_s and n",
            caption: "I = k_a I_a + I_p [k_d N·L + k_s (R·V)^n], I_a = I_p = 1, k_a = 0.1, k_d = 0.45. \
                      Left to right n = 3, 5, 10, 27, 200; top to bottom k_s = 0.1, 0.25, 0.5. The \
                      highlight shrinks as n grows and brightens with k_s."
                .into(),
            panels: vec![Scene::phong_grid()],
            // The built-in scene as a file (a test holds the two to the same bytes).
            texts: vec![crate::scene::PHONG_GRID_TOML.to_owned()],
        },
        from_scene(
            "phong-vs-blinn",
            "R·V against N·H",
            include_str!("../../../../scenes/phong-vs-blinn.toml"),
            "k_a = 0.1, k_d = 0.45, k_s = 0.5. Top row: Phong (R·V)^n with n = 10, 27, 100. Middle row: \
             Blinn-Phong (N·H)^n with the same n: wider highlights, because the angle between N and H \
             is half the angle between R and V. Bottom row: Blinn-Phong with 4n = 40, 108, 400, which \
             matches Phong's highlight size (for small angles, cos^4n(α/2) ≈ cos^n(α)).",
        ),
        attenuation_faces(),
        from_scene(
            "colored",
            "Coloured lights and objects: the three per-channel equations",
            include_str!("../../../../scenes/colored.toml"),
            "I_λ = k_a I_aλ O_dλ + f_att I_pλ [k_d O_dλ N·L + k_s O_sλ (R·V)^n] for λ = R, G, B. A red, \
             a green and a blue light (I_p = (1,0,0), (0,1,0), (0,0,1)) on white, yellow (O_d = (1,1,0)) \
             and cyan (O_d = (0,1,1)) spheres, O_s = 1, k_a = 0.2, k_d = 0.7, k_s = 0.5, n = 40, \
             I_a = 0.15. The cyan sphere has no diffuse red, but its white highlight still shows the \
             red light.",
        ),
        from_scene(
            "depth-cue",
            "Atmospheric attenuation",
            include_str!("../../../../scenes/depth-cue.toml"),
            "I' = s0 I + (1 − s0) I_dc, s0 = s_b + (z0 − z_b)(s_f − s_b)/(z_f − z_b), with z_f = 8, \
             z_b = 40, s_f = 1, s_b = 0, I_dc = (0.55, 0.6, 0.7): a row of identical spheres fades into \
             the atmosphere with distance.",
        ),
        from_scene(
            "refraction",
            "Refraction: Snell's law",
            include_str!("../../../../scenes/glass-sphere.toml"),
            "sin θ_r = (η_i/η_r) sin θ_i. A glass sphere, η = 1.5, k_t = 0.9, k_r = 0.1, in front of a \
             grid of coloured spheres: each ray bends entering and leaving, so the ball acts as a lens \
             and shows the grid upside down and mirrored.",
        ),
    ]
}

/// The figure with this name.
#[must_use]
pub fn get(name: &str) -> Option<Figure> {
    all().into_iter().find(|f| f.name == name)
}

fn from_scene(name: &'static str, title: &'static str, toml: &str, caption: &str) -> Figure {
    let scene = Scene::from_toml(&format!("scenes/{name}.toml"), toml)
        .unwrap_or_else(|e| panic!("the figure {name}'s scene is invalid: {e}"));
    Figure {
        name,
        title,
        caption: caption.split_whitespace().collect::<Vec<_>>().join(" "),
        panels: vec![scene],
        texts: vec![toml.to_owned()],
    }
}

/// The lecture's argument for f_att: two parallel faces, one 4 units behind the other and
/// overlapping it in the picture, lit by a point light in front. Without attenuation they have
/// the same intensity and cannot be told apart; each attenuation separates them differently.
fn attenuation_faces() -> Figure {
    // The near face at z = 0, the far one at z = −4, the light at z = 4 on the axis: the faces'
    // centres are at d = 4 and d = 8. Each panel's intensity makes the near centre 0.75.
    let forms: [(Attenuation, f32); 4] = [
        (Attenuation::None, 1.0),
        (Attenuation::Elementary { d0: 1.0 }, 5.0), // 1/(4 + 1)
        (
            Attenuation::OpenGl {
                kc: 0.0,
                kl: 0.0,
                kq: 1.0,
            },
            16.0,
        ), // 1/4²
        (
            Attenuation::Clamped {
                kc: 1.0,
                kl: 0.05,
                kq: 0.01,
            },
            1.0 / 0.735_294,
        ), // 1/(1 + 0.2 + 0.16)
    ];
    let texts: Vec<String> = forms
        .iter()
        .map(|&(attenuation, scale)| {
            let attenuation = match attenuation {
                Attenuation::None => "\"none\"".to_owned(),
                Attenuation::Elementary { d0 } => format!("{{ d0 = {d0:?} }}"),
                Attenuation::Clamped { kc, kl, kq } => {
                    format!("{{ kc = {kc:?}, kl = {kl:?}, kq = {kq:?} }}")
                }
                Attenuation::OpenGl { kc, kl, kq } => {
                    format!("{{ kc = {kc:?}, kl = {kl:?}, kq = {kq:?}, clamp = false }}")
                }
            };
            let mut text = format!(
                "[image]\nwidth = 320\nheight = 320\n\n[camera]\neye = [5, 3, 9]\nlook_at = [0.8, 0, -2]\nfov_y = 40\n\n\
                 [shading]\nmodel = \"lambert\"\nambient = 0.1\n\n\
                 [[light]]\nkind = \"point\"\nposition = [0, 0, 4]\nintensity = {:?}\nattenuation = {attenuation}\n\n\
                 [material.face]\nka = 0.5\nkd = 1.0\nks = 0.0\nn = 1.0\ncolor = [0.9, 0.9, 0.85]\n",
                0.75 * scale
            );
            for (z, dx) in [(0.0f32, 0.0f32), (-4.0, -1.5)] {
                text.push_str(&format!(
                    "\n[[object]]\nkind = \"mesh\"\nmaterial = \"face\"\nobj = \"\"\"\n{}\"\"\"\n",
                    square(Vec3A::new(dx, 0.0, z), 1.5)
                ));
            }
            text
        })
        .collect();
    let panels = texts
        .iter()
        .map(|t| Scene::from_toml("faces.toml", t).expect("the faces figure is valid"))
        .collect();
    Figure {
        name: "attenuation-faces",
        title: "Why f_att: two parallel faces at different distances",
        caption: "Two identical parallel faces, the far one 4 units behind the near one, lit by a point \
                  light on the axis 4 units in front of the near one (its centre at d = 4; the far face's \
                  centre, offset 1.5 sideways, at d = 8.14 with N·L = 0.983); k_d = 1, k_a = 0.5, I_a = 0.1. Left to right: no attenuation (the faces can hardly be told apart \
                  where they overlap); the lecture's 1/(d + d0), d0 = 1; the physical 1/d²; and \
                  f_att = min(1, 1/(k_c + k_l d + k_q d²)) with k_c = 1, k_l = 0.05, k_q = 0.01. Each \
                  panel's I_p is chosen so the near face's centre gets a diffuse term of 0.75: the far \
                  face's centre then gets 0.737, 0.403, 0.178 and 0.484. 1/d² varies the most between near objects and the least \
                  between far ones; f_att sits between."
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" "),
        panels,
        texts,
    }
}

/// A square of side 2·half in the plane z = center.z, facing +z, as OBJ text (one quad, which
/// the reader fans into two triangles).
fn square(center: Vec3A, half: f32) -> String {
    let mut obj = String::new();
    for (x, y) in [(-half, -half), (half, -half), (half, half), (-half, half)] {
        let p = center + Vec3A::new(x, y, 0.0);
        obj.push_str(&format!("v {:?} {:?} {:?}\n", p.x, p.y, p.z));
    }
    obj.push_str("f 1 2 3 4\n");
    obj
}

/// Render a figure: its panels side by side, separated by a 4-pixel black gap.
///
/// # Errors
/// [`Cancelled`] if the cancel flag in `options` was set.
pub fn render_figure(figure: &Figure, options: &RenderOptions) -> Result<Film, Cancelled> {
    let films = figure
        .panels
        .iter()
        .map(|s| render_with(s, options))
        .collect::<Result<Vec<_>, _>>()?;
    const GAP: u32 = 4;
    let width = films.iter().map(|f| f.width).sum::<u32>() + GAP * (films.len() as u32 - 1);
    let height = films.iter().map(|f| f.height).max().unwrap_or(1);
    let mut out = Film::new(width, height);
    let mut x0 = 0;
    for f in &films {
        for y in 0..f.height {
            for x in 0..f.width {
                out.pixels[(y * width + x0 + x) as usize] = f.get(x, y);
            }
        }
        x0 += f.width + GAP;
    }
    Ok(out)
}

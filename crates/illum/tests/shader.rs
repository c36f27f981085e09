//! `illum::gl::shader` without Mesa: the generated programs are the committed ones, which
//! Mesa ran (tests/fixtures/shader/runs, made by tools/gl-reference/shader_regen.sh), and
//! those colours agree with `illum shade` and with Mesa's fixed function; every WGSL module
//! validates with naga, whose layout gives the offsets of `uniform_values`; baked constants
//! are the numbers worked out by hand.

use illum::gl::shader::{generate, uniform_values, Match, Mode, Options, Target};
use illum::gl::{evaluate, parse_cases, parse_states, Case};
use serde_json::Value;
use std::path::{Path, PathBuf};

const TOL: f64 = 5e-5;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/shader")
}

fn read(name: &str) -> String {
    let p = fixtures().join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn options(target: Target, mode: Mode, per_fragment: bool) -> Options {
    Options {
        target,
        mode,
        per_fragment,
        matching: Match::Spec,
    }
}

/// Where the generator's output differs from the committed program, it is written beside
/// the build, and the message says how to bring the fixtures up to date.
fn same_as_committed(actual: &str, committed: &str, what: &str) {
    if actual != committed {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("shader-actual");
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(what.replace('/', "_"));
        std::fs::write(&p, actual).unwrap();
        panic!(
            "{what} is not the committed program (the generator's output is in {}): the Mesa \
             runs in tests/fixtures/shader/runs are for the committed one; rerun \
             tools/gl-reference/shader_regen.sh (needs Mesa)",
            p.display()
        );
    }
}

#[test]
fn uniform_programs_are_the_committed_ones() {
    let states = parse_states(&read("states.json")).unwrap();
    for target in Target::ALL {
        for per_fragment in [false, true] {
            let dir = format!(
                "programs/{}{}",
                target.name(),
                if per_fragment { "-per-fragment" } else { "" }
            );
            let out = generate(&states[0], &options(target, Mode::Uniforms, per_fragment));
            // One program for every state.
            assert_eq!(
                out,
                generate(&states[77], &options(target, Mode::Uniforms, per_fragment))
            );
            if target == Target::Wgsl {
                same_as_committed(&out.vertex, &read(&format!("{dir}/illum.wgsl")), &dir);
            } else {
                same_as_committed(&out.vertex, &read(&format!("{dir}/illum.vert")), &dir);
                same_as_committed(&out.fragment, &read(&format!("{dir}/illum.frag")), &dir);
            }
        }
    }
}

fn fnv1a(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

#[test]
fn baked_programs_are_the_committed_ones() {
    let states = parse_states(&read("bake-states.json")).unwrap();
    let manifest: Value = serde_json::from_str(&read("runs/bake-programs.json")).unwrap();
    let hashes = manifest["fnv1a64"].as_object().unwrap();
    assert_eq!(hashes.len(), 2 * states.len());
    for (i, s) in states.iter().enumerate() {
        let out = generate(s, &options(Target::Glsl330, Mode::Bake, false));
        for (ext, text) in [("vert", &out.vertex), ("frag", &out.fragment)] {
            let name = format!("illum.{i}.{ext}");
            assert_eq!(
                hashes[&name].as_str().unwrap(),
                fnv1a(text.as_bytes()),
                "{name} is not the program Mesa ran: rerun tools/gl-reference/shader_regen.sh"
            );
        }
    }
}

/// Per case, per vertex: the colour (None for a vertex the run marked to skip).
fn run_colors(v: &Value) -> Vec<Vec<Option<[f64; 4]>>> {
    v["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            c["vertices"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| {
                    (x.get("skip").is_none()).then(|| {
                        std::array::from_fn(|i| x["color"][i].as_f64().unwrap_or(f64::NAN))
                    })
                })
                .collect()
        })
        .collect()
}

#[test]
fn mesa_ran_the_shaders_to_the_colours_of_illum_shade() {
    let states_text = read("states.json");
    let cases = parse_cases(&states_text).unwrap();
    let ours: Vec<_> = cases.iter().map(evaluate).collect();
    let mesa = run_colors(&serde_json::from_str(&read("mesa-states.json")).unwrap());
    let bake_cases = parse_cases(&read("bake-states.json")).unwrap();
    let mut runs = Vec::new();
    for t in Target::ALL {
        runs.push(format!("{}-uniforms", t.name()));
        runs.push(format!("{}-uniforms-per-fragment", t.name()));
    }
    runs.push("glsl330-bake".to_owned());
    for run in runs {
        let got = run_colors(&serde_json::from_str(&read(&format!("runs/{run}.json"))).unwrap());
        let n = if run.ends_with("bake") {
            bake_cases.len()
        } else {
            cases.len()
        };
        assert_eq!(got.len(), n, "{run}");
        let (mut vs_illum, mut vs_mesa, mut compared, mut skipped) = (0.0f64, 0.0f64, 0, 0);
        for (ci, case) in got.iter().enumerate() {
            for (vi, c) in case.iter().enumerate() {
                let Some(c) = c else {
                    skipped += 1;
                    continue;
                };
                compared += 1;
                let m = mesa[ci][vi].unwrap();
                for ch in 0..4 {
                    let d = (c[ch] - f64::from(ours[ci].vertices[vi].color[ch])).abs();
                    vs_illum = vs_illum.max(if d.is_nan() { f64::INFINITY } else { d });
                    vs_mesa = vs_mesa.max((c[ch] - m[ch]).abs());
                }
            }
        }
        println!(
            "{run}: {compared} vertices (skipped {skipped} on a per-fragment step): max |shader − \
             illum shade| = {vs_illum:.2e}, max |shader − Mesa fixed function| = {vs_mesa:.2e}"
        );
        assert!(vs_illum <= TOL && vs_mesa <= TOL, "{run}");
        assert!(compared >= 9 * n, "{run}: too few vertices compared");
    }
}

fn naga_module(text: &str, what: &str) -> (naga::Module, naga::valid::ModuleInfo) {
    let module = naga::front::wgsl::parse_str(text)
        .unwrap_or_else(|e| panic!("{what}: {}", e.emit_to_string(text)));
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{what}: {}", e.emit_to_string(text)));
    (module, info)
}

#[test]
fn every_wgsl_module_validates_with_naga() {
    let states = parse_states(&read("states.json")).unwrap();
    let mut n = 0;
    for matching in [Match::Spec, Match::Mesa] {
        for per_fragment in [false, true] {
            for (i, s) in states.iter().enumerate() {
                for mode in [Mode::Bake, Mode::Uniforms] {
                    if mode == Mode::Uniforms && i > 0 {
                        continue;
                    }
                    let o = Options {
                        target: Target::Wgsl,
                        mode,
                        per_fragment,
                        matching,
                    };
                    let text = generate(s, &o).vertex;
                    let (module, _) = naga_module(&text, &format!("{o:?} state {i}"));
                    let entries: Vec<&str> = module
                        .entry_points
                        .iter()
                        .map(|e| e.name.as_str())
                        .collect();
                    assert_eq!(entries, ["illum_vertex", "illum_fragment"]);
                    n += 1;
                }
            }
        }
    }
    assert_eq!(n, 4 * (states.len() + 1));
}

/// The byte offset naga gives to `path` (`a.b[2].c`) inside the struct type `ty`.
fn naga_offset(module: &naga::Module, ty: naga::Handle<naga::Type>, path: &str) -> u32 {
    let mut ty = ty;
    let mut at = 0;
    for part in path.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((n, i)) => (n, Some(i.trim_end_matches(']').parse::<u32>().unwrap())),
            None => (part, None),
        };
        let naga::TypeInner::Struct { members, .. } = &module.types[ty].inner else {
            panic!("{path}: not a struct");
        };
        let m = members
            .iter()
            .find(|m| m.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no member {name}"));
        at += m.offset;
        ty = m.ty;
        if let Some(i) = index {
            let naga::TypeInner::Array { base, stride, .. } = module.types[ty].inner else {
                panic!("{name}: not an array");
            };
            at += i * stride;
            ty = base;
        }
    }
    at
}

#[test]
fn uniform_offsets_are_those_naga_lays_out() {
    let states = parse_states(&read("states.json")).unwrap();
    let o = options(Target::Wgsl, Mode::Uniforms, false);
    let (module, _) = naga_module(&generate(&states[0], &o).vertex, "uniforms");
    let ty = |name: &str| {
        module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .map(|(h, _)| h)
            .unwrap()
    };
    let json: Value = serde_json::from_str(&uniform_values(&states, &o)).unwrap();
    let mut checked = 0;
    for case in json["cases"].as_array().unwrap() {
        for e in case["uniforms"].as_array().unwrap() {
            let root = match e["block"].as_str().unwrap() {
                "illum_State" => ty("illum_StateBlock"),
                "illum_Transform" => ty("illum_Transforms"),
                other => panic!("block {other}"),
            };
            let name = e["name"].as_str().unwrap();
            assert_eq!(
                e["offset"].as_u64().unwrap(),
                u64::from(naga_offset(&module, root, name)),
                "{name}"
            );
            checked += 1;
        }
    }
    assert!(checked > 100 * 40, "{checked}");
    // The block sizes too.
    for b in json["blocks"].as_array().unwrap() {
        let span = match &module.types[ty(b["type"].as_str().unwrap())].inner {
            naga::TypeInner::Struct { span, .. } => *span,
            _ => unreachable!(),
        };
        assert_eq!(b["size"].as_u64().unwrap(), u64::from(span));
    }
    // std140 for GLSL: the same offsets (the JSON of glsl330 equals WGSL's but for the
    // matrices, which are plain uniforms in GLSL).
    let g: Value = serde_json::from_str(&uniform_values(
        &states,
        &options(Target::Glsl330, Mode::Uniforms, false),
    ))
    .unwrap();
    let state_entries = |v: &Value| -> Vec<Value> {
        v["cases"][3]["uniforms"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|e| e["block"] == "illum_State")
            .cloned()
            .collect()
    };
    assert_eq!(state_entries(&g), state_entries(&json));
}

fn one(text: &str) -> Case {
    parse_states(text).unwrap().remove(0)
}

#[test]
fn baked_constants_are_the_state_worked_out() {
    // e_cm + a_cm a_cs = 0.125 + 0.5 · 0.25 = 0.25 (exact in binary); a point light at
    // (0, 0, 2) with k = (1, 0.5, 0); light 0's white diffuse times d_cm = 0.75.
    let s = one(r#"{"light_model": {"ambient": [0.25, 0.25, 0.25, 1]},
            "material": {"emission": [0.125, 0.125, 0.125, 1], "ambient": [0.5, 0.5, 0.5, 1],
                         "diffuse": [0.75, 0.75, 0.75, 0.5]},
            "lights": [{"position": [0, 0, 4, 2], "linear_attenuation": 0.5}]}"#);
    let g = generate(&s, &options(Target::Glsl330, Mode::Bake, false)).vertex;
    assert!(g.contains("vec3 primary = vec3(0.25);"), "{g}");
    assert!(g.contains("vec3 d_i = vec3(0.0, 0.0, 2.0) - P_e;"), "{g}");
    assert!(g.contains("float att = 1.0 / (1.0 + 0.5 * dist_i);"), "{g}");
    assert!(g.contains("max(n_VP, 0.0) * vec3(0.75)"), "{g}");
    assert!(g.contains("vec3(0.0), vec3(1.0)), 0.5)"), "{g}"); // the lit alpha: d_cm's
                                                               // No specular colour: no specular term is written at all.
    assert!(!g.contains("specular = specular +"), "{g}");
    let w = generate(&s, &options(Target::Wgsl, Mode::Bake, false)).vertex;
    assert!(
        w.contains("var primary: vec3<f32> = vec3<f32>(0.25);"),
        "{w}"
    );
    naga_module(&w, "baked");
}

#[test]
fn each_target_declares_the_fixed_interface() {
    let s = one(r#"{"lights": [{}]}"#);
    for target in Target::ALL {
        let out = generate(&s, &options(target, Mode::Uniforms, false));
        let all = format!("{}{}", out.vertex, out.fragment);
        for name in [
            "illum_Position",
            "illum_Normal",
            "illum_Color",
            "illum_ModelView",
            "illum_NormalMatrix",
            "illum_Projection",
            "illum_FragColor",
        ] {
            assert!(all.contains(name), "{target:?}: {name}");
        }
        let first = out.vertex.lines().next().unwrap();
        let want = match target {
            Target::Glsl330 => "#version 330 core",
            Target::Glsl120 => "#version 120",
            Target::Es100 => "#version 100",
            Target::Es300 => "#version 300 es",
            Target::Wgsl => {
                "// illum shader module: OpenGL 1.5 fixed-function lighting (2.14.1), the clamp"
            }
        };
        assert_eq!(first, want);
        // Every comment and line is ASCII (GLSL ES 1.00 takes nothing else).
        assert!(all.is_ascii(), "{target:?}");
    }
    // GLSL 1.20 and ES 1.00 have no blocks: the state is plain uniforms.
    let legacy = generate(&s, &options(Target::Glsl120, Mode::Uniforms, false)).vertex;
    assert!(legacy.contains("uniform illum_LightParameters illum_LightSource[8];"));
    assert!(legacy.contains("attribute vec4 illum_Position;"));
    let core = generate(&s, &options(Target::Es300, Mode::Uniforms, false)).vertex;
    assert!(core.contains("layout(std140) uniform illum_State {"));
}

#[test]
fn bad_state_is_refused_with_illum_shades_message() {
    let text = r#"{"cases": [{"name": "bad", "lights": [{}, {"spot_cutoff": 91}]}]}"#;
    assert_eq!(
        parse_states(text).unwrap_err().to_string(),
        "case 0 (\"bad\"): lights[1].spot_cutoff = 91 is outside [0, 90] and not 180 (GL_INVALID_VALUE)"
    );
}

fn scene(text: &str) -> illum::Scene {
    illum::Scene::from_toml("test.toml", text).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn scene_shaders_validate_for_every_model_and_interpolation() {
    use illum::gl::shader::scene_shader;
    for (model, interpolation, atmosphere) in [
        ("phong", "phong", ""),
        (
            "blinn-phong",
            "gouraud",
            "[depth_cue]\nfront = 5\nback = 20\n",
        ),
        ("lambert", "phong", "[fog]\nmode = \"exp\"\ndensity = 0.1\n"),
        ("ambient", "gouraud", ""),
    ] {
        let s = scene(&format!(
            "[shading]\nmodel = \"{model}\"\ninterpolation = \"{interpolation}\"\n{atmosphere}\
             [[light]]\nkind = \"spot\"\nposition = [0, 5, 5]\ndirection = [0, -1, -1]\ncutoff = 30\n\
             attenuation = {{ kc = 1, kl = 0.1, kq = 0.01 }}\n\
             [[light]]\nkind = \"directional\"\ndirection = [1, -1, 0]\n\
             [[object]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n"
        ));
        let o = options(Target::Wgsl, Mode::Bake, false);
        let out = scene_shader(&s, &o).unwrap_or_else(|e| panic!("{model}: {e}"));
        naga_module(&out.shaders.vertex, model);
        let g = scene_shader(&s, &options(Target::Glsl330, Mode::Bake, false)).unwrap();
        // Gouraud lights the vertices: the lecture's equation is in the vertex shader.
        let in_vertex = g.shaders.vertex.contains("illum_local(");
        assert_eq!(in_vertex, interpolation == "gouraud", "{model}");
        assert!(
            g.shaders
                .vertex
                .contains("f_att = min(1, 1/(kc + kl d + kq d^2))")
                == in_vertex
        );
    }
}

#[test]
fn scenes_a_shader_cannot_draw_are_refused_by_key() {
    use illum::gl::shader::scene_shader;
    let base = "[[light]]\nkind = \"point\"\nposition = [0, 5, 5]\n\
                [[object]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n";
    for (extra, key) in [
        ("[shading]\nshadows = true\n", "shading.shadows"),
        (
            "[shading]\ninterpolation = \"flat\"\n",
            "shading.interpolation",
        ),
        ("[shading]\nmodel = \"gl\"\n", "material."),
        ("[image]\nsamples = 2\n", "image.samples"),
    ] {
        let e = scene_shader(&scene(&format!("{extra}{base}")), &Options::default()).unwrap_err();
        assert!(e.to_string().starts_with(key), "{extra}: {e}");
    }
}

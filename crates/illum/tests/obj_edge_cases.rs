//! The OBJ and MTL readers against the files that loaders have broken on (tinyobjloader's test
//! suite, in `tests/data/obj-edge-cases/`), the real models of `scenes/models/`, and random
//! input. Both folders are in the repository (credits in `tests/data/CREDITS.md` and
//! `scenes/models/CREDITS.md`); a missing file is a failure, never a skip.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use illum::mesh::mtl::{parse_mtl, MtlMaterial};
use illum::mesh::obj::{load_obj, parse_obj, ObjModel};
use illum::mesh::MeshError;
use proptest::prelude::*;

/// `sub` of the repository's root, which must exist: the data is committed.
fn data_dir(sub: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(sub);
    assert!(
        dir.is_dir(),
        "test data folder {} is missing: it is part of the repository",
        dir.display()
    );
    dir
}

fn edge(name: &str) -> PathBuf {
    data_dir("tests/data/obj-edge-cases").join(name)
}

fn model(name: &str) -> PathBuf {
    data_dir("scenes/models").join(name)
}

fn obj(name: &str) -> ObjModel {
    load_obj(&edge(name)).unwrap_or_else(|e| panic!("{name} should load: {e}"))
}

fn mtl(name: &str) -> Vec<MtlMaterial> {
    let path = edge(name);
    let text = std::fs::read_to_string(&path).unwrap();
    parse_mtl(&path.display().to_string(), &text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The error of a file that must fail, as (file name, line, column, message).
fn obj_error(name: &str) -> (String, usize, usize, String) {
    match load_obj(&edge(name)) {
        Ok(_) => panic!("{name} should fail to load"),
        Err(MeshError::Parse {
            file,
            line,
            column,
            message,
        }) => {
            let file = Path::new(&file)
                .file_name()
                .unwrap()
                .to_string_lossy()
                .into_owned();
            (file, line, column, message)
        }
        Err(e) => panic!("{name}: expected a parse error, got {e}"),
    }
}

/// Loads (or parses, for `.mtl`) `path` on its own thread, catching a panic, and gives up after
/// `timeout`. `Ok(Ok(()))`: loaded; `Ok(Err(display))`: failed with that error; `Err(why)`:
/// panicked or hung.
fn load_guarded(path: &Path, timeout: Duration) -> Result<Result<(), String>, String> {
    let (send, receive) = mpsc::channel();
    let owned = path.to_path_buf();
    std::thread::spawn(move || {
        let result = catch_unwind(AssertUnwindSafe(|| {
            if owned.extension().is_some_and(|e| e == "mtl") {
                let text = std::fs::read_to_string(&owned).unwrap();
                parse_mtl(&owned.display().to_string(), &text)
                    .map(drop)
                    .map_err(|e| e.to_string())
            } else {
                load_obj(&owned).map(drop).map_err(|e| e.to_string())
            }
        }));
        let _ = send.send(result);
    });
    match receive.recv_timeout(timeout) {
        Ok(Ok(outcome)) => Ok(outcome),
        Ok(Err(_)) => Err("panicked".into()),
        Err(_) => Err(format!("did not finish within {timeout:?}")),
    }
}

/// `display` starts with the path of an OBJ or MTL file of `dir`, then `:LINE:COLUMN: `.
fn names_file_and_line(display: &str, dir: &Path) -> bool {
    let Some((file, rest)) = display
        .split_once(".obj:")
        .map(|(f, r)| (format!("{f}.obj"), r))
        .or_else(|| {
            display
                .split_once(".mtl:")
                .map(|(f, r)| (format!("{f}.mtl"), r))
        })
    else {
        return false;
    };
    let mut parts = rest.splitn(3, ':');
    let numbers_ok = (0..2).all(|_| {
        parts
            .next()
            .is_some_and(|n| n.parse::<usize>().is_ok_and(|n| n >= 1))
    });
    numbers_ok && Path::new(&file).parent() == Some(dir) && Path::new(&file).is_file()
}

#[test]
fn every_edge_case_file_loads_or_fails_with_file_and_line() {
    let dir = data_dir("tests/data/obj-edge-cases");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj" || e == "mtl"))
        .collect();
    files.sort();
    assert!(
        files.len() >= 70,
        "only {} files in {}",
        files.len(),
        dir.display()
    );
    let mut problems = Vec::new();
    let mut failed = 0;
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy();
        match load_guarded(path, Duration::from_secs(20)) {
            Ok(Ok(())) => {}
            Ok(Err(display)) if names_file_and_line(&display, &dir) => failed += 1,
            Ok(Err(display)) => {
                problems.push(format!("{name}: error without `file:line:`: {display}"))
            }
            Err(why) => problems.push(format!("{name}: {why}")),
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    // The files that are invalid: see `files_that_must_fail`.
    assert_eq!(failed, 6);
}

#[test]
fn files_that_must_fail() {
    let cases: [(&str, usize, usize, &str); 6] = [
        // `f 1`: a face of one vertex.
        (
            "invalid-face-definition.obj",
            15,
            1,
            "`f` needs at least 3 vertices, found 1",
        ),
        // `f -4 -3 -2` in a file without vertices.
        (
            "invalid-relative-vertex-index.obj",
            1,
            3,
            "`f` refers to vertex -4, but no vertices are defined so far (indices are 1-based; \
             negative indices count back from the last vertex)",
        ),
        // `vt 0 0` then `f 1/-1 ...`: vertex 1 does not exist (before the texture index does).
        (
            "invalid-relative-texture-index.obj",
            2,
            3,
            "`f` refers to vertex 1, but no vertices",
        ),
        // `f 0/0/0 1/1/0 3/3/0`.
        (
            "issue-140-zero-face-idx.obj",
            16,
            3,
            "`f` refers to vertex 0, but there is no vertex 0 (indices are 1-based; negative \
             indices count back from the last vertex)",
        ),
        // `v nan -nan nan`.
        (
            "test-nan.obj",
            12,
            3,
            "`v`: `nan` is not a finite number (NaN and infinity are not allowed)",
        ),
        // v9: `v 1.7976931348623157e+308 -1e+308 1e+307`, far beyond f32.
        (
            "numeric-edge-cases.obj",
            32,
            3,
            "`v`: `1.7976931348623157e+308` is too large for a 32-bit float",
        ),
    ];
    for (name, line, column, message) in cases {
        let got = obj_error(name);
        assert_eq!(
            (got.0.as_str(), got.1, got.2),
            (name, line, column),
            "{name}: {}",
            got.3
        );
        assert!(got.3.starts_with(message), "{name}: {}", got.3);
    }
}

#[test]
fn faces_pointing_at_undefined_normals_load_with_smooth_normals() {
    // `f 5/1/1 ...` in a file without `vn`, and `f 1//1 ...` whose `vn` lines are commented out:
    // the faces load without normals, and a warning names the line and column.
    for (name, at) in [
        (
            "catmark_torus_creases0.obj",
            ":62:7: `f` refers to normal 1, but no normals",
        ),
        (
            "smoothing-group-two-squares.obj",
            ":21:6: `f` refers to normal 1, but no normals",
        ),
    ] {
        let m = obj(name);
        assert!(
            !m.triangles.is_empty() && m.triangles.iter().all(|t| t.n.is_none()),
            "{name}"
        );
        assert!(
            m.warnings.iter().any(|w| w.contains(at)),
            "{name}: {:?}",
            &m.warnings[..m.warnings.len().min(3)]
        );
    }
}

#[test]
fn cube_and_its_variants() {
    let cube = obj("cube.obj");
    assert_eq!((cube.positions.len(), cube.triangles.len()), (8, 12));
    assert_eq!(cube.positions[6], glam::Vec3A::new(2.0, 0.0, 0.0));
    let names: Vec<_> = cube.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["white", "red", "green", "blue", "light"]);
    // front, back: white; right: red; top: white; left: green; bottom: white.
    let per_face: Vec<_> = cube
        .triangles
        .chunks(2)
        .map(|t| {
            cube.materials[t[0].material.unwrap() as usize]
                .name
                .as_str()
        })
        .collect();
    assert_eq!(
        per_face,
        ["white", "white", "red", "white", "green", "white"]
    );
    assert_eq!(cube.triangles[2].v, [7, 6, 5]); // `f 8 7 6 5`
    assert_eq!(cube.triangles[3].v, [7, 5, 4]);
    assert!(cube.warnings.is_empty(), "{:?}", cube.warnings);

    let bom = obj("cube_w_BOM.obj");
    assert_eq!(bom.positions, cube.positions);
    assert_eq!(bom.triangles, cube.triangles);
    assert_eq!(bom.materials.len(), 5);
    assert!(bom.warnings.is_empty(), "{:?}", bom.warnings);

    for variant in [
        "cube-vertex-w-component.obj",
        "cube-vertexcol.obj",
        "refl.obj",
    ] {
        let m = obj(variant);
        assert_eq!(m.positions, cube.positions, "{variant}");
        assert_eq!(m.triangles, cube.triangles, "{variant}");
    }
    let skin = obj("skin-weight.obj");
    assert_eq!(skin.triangles, cube.triangles);
    assert_eq!(
        skin.warnings.len(),
        7,
        "one per `vw` line: {:?}",
        skin.warnings
    );
}

#[test]
fn counts_of_the_other_loadable_files() {
    let counts = [
        ("issue-295-trianguation-failure.obj", 16, 28),
        ("issue-319-002.obj", 20, 5 + 6 + 3),
        ("issue-319-003.obj", 10, 8),
        ("issue-330.obj", 7, 3),
        ("issue-400-num-face-vertices.obj", 5, 4),
        ("texcoord-w-mixed.obj", 4, 2),
        ("issue-161-inconsistent-f.obj", 8, 12),
        ("no_material.obj", 76, 36),
        ("missing_material_file.obj", 76, 36),
        ("usemtl-issue-104.obj", 12, 6),
        ("usemtl-issue-68.obj", 218, 400),
        ("map-bump.obj", 218, 400),
        ("issue-356-leading-spaces-newmtl.obj", 0, 0),
        ("leading-decimal-dot-issue-201.obj", 3, 1),
        ("leading-zero-in-exponent-notation-issue-210.obj", 3, 1),
    ];
    for (name, positions, triangles) in counts {
        let m = obj(name);
        assert_eq!(
            (m.positions.len(), m.triangles.len()),
            (positions, triangles),
            "{name}"
        );
    }
    // `.8e-1 -.7e+2` and `.8e-001 -.7e+02` are the same numbers.
    let dot = obj("leading-decimal-dot-issue-201.obj");
    assert_eq!(dot.positions[0], glam::Vec3A::new(0.08, -70.0, -5.532511));
    assert_eq!(
        dot.positions,
        obj("leading-zero-in-exponent-notation-issue-210.obj").positions
    );
    // Mixed `v/vt` and `v` corners; no normals anywhere.
    assert!(obj("issue-161-inconsistent-f.obj")
        .triangles
        .iter()
        .all(|t| t.n.is_none()));
}

#[test]
fn numeric_edge_cases_except_the_f32_overflow() {
    // The file's v9 overflows f32 (an error, see `files_that_must_fail`); every other line
    // parses to the value it spells.
    let text = std::fs::read_to_string(edge("numeric-edge-cases.obj")).unwrap();
    let text = text.replace("v 1.7976931348623157e+308 -1e+308 1e+307", "v 9 9 9");
    let m = parse_obj("numeric-edge-cases.obj", &text, &mut |_| None).unwrap();
    let p = |i: usize| m.positions[i].to_array();
    assert_eq!(m.positions.len(), 16);
    assert_eq!(p(2), [0.5, -0.75, 0.001]);
    assert_eq!(p(3), [1.0, -2.0, 100.0]);
    assert_eq!(p(4), [150.0, -3.0e-4, 7e10]);
    assert_eq!(p(5), [2500.0, -0.01, 4e5]);
    assert_eq!(p(6), [1.0, 0.5, 100.0]);
    assert_eq!(p(7), [7.5, "-3.14".parse().unwrap(), 0.001]); // `-003.14`
    assert_eq!(p(8), [0.0, 0.0, 0.0]); // below f32's range: rounds to zero
    assert!(p(10).iter().all(|c| *c == 0.0 && c.is_sign_negative()));
    assert_eq!(p(11), [150.0, -3.0e7, 0.007]);
    assert_eq!(p(13), [1.0, 1.0, -1.0]);
    assert_eq!(
        p(14),
        [
            std::f32::consts::PI,
            std::f32::consts::E,
            std::f32::consts::SQRT_2
        ]
    );
    assert_eq!(m.normals[2].to_array(), [1e-5, -1e-5, 0.99999]);
    assert_eq!(m.triangles.len(), 2);
    assert_eq!(m.triangles[1].n, Some([1, 1, 1]));
}

#[test]
fn smoothing_groups_and_materials_by_face() {
    let groups = |name| {
        obj(name)
            .triangles
            .iter()
            .map(|t| t.smoothing_group)
            .collect::<Vec<_>>()
    };
    assert_eq!(
        groups("issue-138.obj"),
        [1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6]
    );
    // `s off` and `s 0` both turn smoothing off.
    assert_eq!(
        groups("issue-162-smoothing-group.obj"),
        [1, 1, 0, 0, 3, 3, 4, 4, 0, 0, 6, 6]
    );
    assert_eq!(groups("smoothing-normal.obj"), [1, 1, 1, 1, 0, 0]);

    let m = obj("issue-138.obj");
    assert_eq!(m.triangles[0].n, Some([0, 0, 0]));
    let mats: Vec<_> = m.triangles.iter().map(|t| t.material).collect();
    assert_eq!(mats[..2], [Some(0); 2]);
    assert!(mats[2..].iter().all(|&m| m == Some(1)));

    // `usemtl` then `o`: each object keeps its material.
    let m = obj("issue-235-usemtl-then-o.obj");
    assert_eq!(
        m.triangles.iter().map(|t| t.material).collect::<Vec<_>>(),
        [Some(0), Some(1)]
    );
    assert_eq!(m.triangles[1].v, [4, 5, 7]);
    assert_eq!(m.triangles[1].n, Some([1, 1, 1]));
}

#[test]
fn names_with_spaces_and_missing_libraries() {
    // `usemtl  1` and `newmtl  aaa`: names are trimmed.
    let m = obj("issue-246-usemtl-whitespace.obj");
    assert_eq!(m.materials[0].name, "1");
    assert_eq!(m.triangles[0].material, Some(0));
    assert_eq!(mtl("issue-356-leading-spaces-newmtl.mtl")[0].name, "aaa");
    let m = obj("issue-356-leading-spaces-newmtl.obj");
    assert_eq!(m.materials[0].ka, Some([1.0; 3]));
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);

    // Texture file names with spaces.
    let all = mtl("texture-filename-with-whitespace.mtl");
    assert_eq!(
        all[0].maps,
        [("map_Kd".to_string(), "texture 01.png".to_string())]
    );
    assert_eq!(
        all[1].maps,
        [("bump".to_string(), "-bm 2 bump 01.png".to_string())]
    );

    // Three names on one `mtllib` line, two of them missing.
    let m = obj("mtllib-multiple-files-issue-112.obj");
    assert_eq!(m.materials.len(), 1);
    assert_eq!(m.triangles[0].material, Some(0));
    assert_eq!(m.warnings.len(), 2, "{:?}", m.warnings);
    assert!(m.warnings[0].contains("-issue-112.obj:1: material library `invalid-file-aaa.mtl` not"));
    assert!(m.warnings[1].contains(":1: material library `invalid-file-bbb.mtl` not found"));

    // A library that is not there: warnings, and faces without material.
    let m = obj("issue-244-mtl-searchpaths.obj");
    assert!(m.warnings[0]
        .contains("issue-244-mtl-searchpaths.obj:2: material library `issue-244.mtl` not found"));
    assert!(m.triangles.iter().all(|t| t.material.is_none()));
    let m = obj("missing_material_file.obj");
    assert_eq!(
        m.warnings.len(),
        5,
        "one per unknown `usemtl` name: {:?}",
        m.warnings
    );
    assert!(m.warnings[0].contains("missing_material_file.obj:11: `usemtl white`"));
}

#[test]
fn lines_points_and_unknown_statements_are_skipped_with_warnings() {
    let m = obj("line-prim.obj");
    assert_eq!((m.positions.len(), m.triangles.len()), (8, 0));
    assert_eq!(m.warnings.len(), 2);
    assert!(m.warnings[0]
        .ends_with("line-prim.obj:15: `l` (line primitive) skipped: only faces are loaded"));
    let m = obj("points-prim.obj");
    assert_eq!(m.triangles.len(), 0);
    assert!(m.warnings[0]
        .ends_with("points-prim.obj:15: `p` (point primitive) skipped: only faces are loaded"));
}

#[test]
fn mtl_files() {
    // `d` wins over `Tr`, in either order.
    let all = mtl("tr-and-d-issue-43.mtl");
    for m in &all {
        assert_eq!((m.d, m.tr), (Some(0.75), Some(0.5)), "{}", m.name);
        assert_eq!(m.opacity(), 0.75);
    }
    assert_eq!((all[0].line, all[1].line), (1, 8));

    // Indented statements and `newmtl`.
    let all = mtl("issue-138.mtl");
    assert_eq!(all.len(), 2);
    assert_eq!(all[1].name, "test2");
    assert_eq!((all[1].line, all[1].kd), (13, Some([0.2, 0.5, 0.2])));
    assert_eq!(
        (all[0].ns, all[0].ni, all[0].illum),
        (Some(10.0), Some(1.5), Some(2))
    );
    assert_eq!(all[0].opacity(), 1.0);

    // `Kt` (an alias of `Tf`) and `Tf`.
    assert_eq!(mtl("issue-95.mtl")[0].tf, Some([0.1, 0.2, 0.3]));
    assert_eq!(mtl("issue-95-2.mtl")[0].tf, Some([0.1, 0.2, 0.3]));

    // Texture options, before and after the file name, kept verbatim.
    let all = mtl("texture-options-issue-85.mtl");
    assert_eq!(all.len(), 3);
    assert_eq!(all[0].maps.len(), 5);
    assert_eq!(
        all[1].maps[3],
        ("map_bump".into(), "-imfchan r bumpmap2.jpg -bm 1.5".into())
    );
    assert_eq!(
        all[2].maps[6],
        ("disp".into(), "-type cube_back displacement.jpg".into())
    );
    assert_eq!(
        mtl("map-bump.mtl")[0].maps,
        [("map_Bump".into(), "bump.jpg".into())]
    );
    assert_eq!(
        mtl("issue-248-texres-texopt.mtl")[0].maps[0].1,
        "-texres 512 input.jpg"
    );
    assert_eq!(
        mtl("refl.mtl")[0].maps,
        [("refl".into(), "reflection.tga".into())]
    );
    assert_eq!(mtl("issue-92.mtl")[0].maps[0].1, "tmp.png");
    let all = mtl("colorspace-issue-184.mtl");
    assert_eq!(all[0].maps[0].1, "-colorspace sRGB -o 0.1 diffuse.jpg");

    // PBR extensions.
    let m = &mtl("pbr-mat-ext.mtl")[0];
    assert_eq!(m.ke, Some([0.1; 3]));
    assert_eq!(
        m.maps,
        [
            ("map_Ke".into(), "emissive.tex".into()),
            ("norm".into(), "normalmap.tex".into())
        ]
    );
    let other: Vec<_> = m.other.iter().map(|(s, v)| format!("{s} {v}")).collect();
    assert_eq!(
        other,
        [
            "Pr 0.2",
            "Pm 0.3",
            "Ps 0.4",
            "Pc 0.5",
            "Pcr 0.6",
            "aniso 0.7",
            "anisor 0.8",
            "map_Pr roughness.tex",
            "map_Pm metallic.tex",
            "map_Ps sheen.tex"
        ]
    );
    // `norm` is a normal map: a map, with its options checked.
    assert_eq!(
        mtl("norm-texopt.mtl")[0].maps,
        [("norm".into(), "-bm 3 normalmap.jpg".into())]
    );
}

#[test]
fn one_value_colour_is_a_grey() {
    // No file of the suite has one; tobj crashes on it.
    let all = parse_mtl("grey.mtl", "newmtl grey\nKd 0.5\nKa 0\nKs 1e-1\n").unwrap();
    assert_eq!(all[0].kd, Some([0.5; 3]));
    assert_eq!(all[0].ka, Some([0.0; 3]));
    assert_eq!(all[0].ks, Some([0.1; 3]));
}

#[test]
fn real_models() {
    let counts = [
        ("stanford-bunny.obj", 35_947, 69_451),
        ("teapot.obj", 3_644, 6_320),
        ("spot.obj", 2_930, 5_856),
        ("cow.obj", 2_903, 5_804),
        ("suzanne.obj", 507, 968),
        ("cornell_box.obj", 76, 36),
    ];
    for (name, positions, triangles) in counts {
        let m = load_obj(&model(name)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            (m.positions.len(), m.triangles.len()),
            (positions, triangles),
            "{name}"
        );
        assert!(m.warnings.is_empty(), "{name}: {:?}", m.warnings);
        assert!(m.positions.iter().all(|p| p.is_finite()), "{name}");
    }
    let suzanne = load_obj(&model("suzanne.obj")).unwrap();
    assert_eq!(suzanne.normals.len(), 507);
    assert!(suzanne.triangles.iter().all(|t| t.n == Some(t.v)));

    let cornell = load_obj(&model("cornell_box.obj")).unwrap();
    let names: Vec<_> = cornell.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["white", "red", "green", "blue", "light"]);
    assert!(cornell.triangles.iter().all(|t| t.material.is_some()));
    let light = cornell
        .triangles
        .iter()
        .filter(|t| t.material == Some(4))
        .count();
    assert_eq!(light, 2);
    assert_eq!(cornell.materials[4].ka, Some([20.0; 3]));
}

const VALID_OBJ: &str =
    "\u{feff}# a cube\r\nmtllib cube.mtl\nv 0 2 2\nv 0 0 2\nv 2 0 2\nv 2 2 2 1\n\
v 0 2 0 0.5 0.5 0.5\nv 0 0 0\nv 2 0 0\nv 2 2 0\nvt 0 0\nvt 1 0 0\nvn 0 0 1\n\
g front cube\nusemtl white\ns 1\nf 1/1/1 2/2/1 3/2/1 4/1/1\nf -1 -2 -3\ns off\n\
usemtl red\nf 4//1 3//1 7//1 8//1\nf 5/1 1/2 4/1 \\\n 8/2\nl 1 2\np 3\no x\nfoo\n";
const VALID_MTL: &str = "newmtl white\nKd 1 1 1\nd 0.5\nmap_Kd -s 1 1 1 a b.png\n\
newmtl red\nKd 1 0 0\nKs xyz 0.5\nillum 2\nTf spectral x.rfl 1\n";

/// Every error names the file and a line that exists, and a column of at least 1.
fn check_error(e: &MeshError, texts: &[(&str, &str)]) {
    match e {
        MeshError::Parse {
            file, line, column, ..
        } => {
            let text = texts
                .iter()
                .find(|(name, _)| name == file)
                .map(|(_, t)| *t)
                .unwrap_or_else(|| panic!("error names an unknown file: {e}"));
            let lines = text.split('\n').count();
            assert!(*line >= 1 && *line <= lines, "line {line} of {lines}: {e}");
            assert!(*column >= 1, "{e}");
            assert!(e
                .to_string()
                .starts_with(&format!("{file}:{line}:{column}: ")));
        }
        MeshError::Io { .. } => panic!("parse_obj does no I/O: {e}"),
    }
}

fn mutate(text: &str, edits: &[(usize, u8, u8)]) -> String {
    const PIECES: &[&[u8]] = &[
        b" ",
        b"\n",
        b"\r\n",
        b"\\\n",
        b"/",
        b"//",
        b"-",
        b"0",
        b"1",
        b"9",
        b"-1",
        b"#",
        b".",
        b"e",
        b"nan",
        b"1e39",
        b"\xef\xbb\xbf",
        b"\xc3\xa9",
        b"f ",
        b"v ",
        b"vn ",
        b"vt ",
        b"s ",
        b"usemtl ",
        b"mtllib ",
        b"newmtl ",
        b"Kd ",
        b"illum ",
        b"d -halo ",
        b"\t",
        b"\0",
        b"\xff",
    ];
    let mut bytes = text.as_bytes().to_vec();
    for &(pos, op, piece) in edits {
        let at = pos % (bytes.len() + 1);
        let piece = PIECES[piece as usize % PIECES.len()];
        match op % 4 {
            0 => {
                bytes.splice(at..at, piece.iter().copied());
            }
            1 => {
                let end = (at + 1 + piece.len()).min(bytes.len());
                bytes.drain(at..end);
            }
            2 => {
                let end = (at + piece.len()).min(bytes.len());
                bytes.splice(at..end, piece.iter().copied());
            }
            _ => {
                // Duplicate a stretch (a line or so).
                let end = (at + 24).min(bytes.len());
                let copy = bytes[at..end].to_vec();
                bytes.splice(at..at, copy);
            }
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Err(e) = parse_obj("r.obj", &text, &mut |_| Some(("r.mtl".into(), text.to_string()))) {
            check_error(&e, &[("r.obj", &text), ("r.mtl", &text)]);
        }
        if let Err(e) = parse_mtl("r.mtl", &text) {
            check_error(&e, &[("r.mtl", &text)]);
        }
    }

    #[test]
    fn mutations_of_a_valid_obj_never_panic(
        obj_edits in proptest::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..8),
        mtl_edits in proptest::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 0..4),
    ) {
        let obj = mutate(VALID_OBJ, &obj_edits);
        let mtl = mutate(VALID_MTL, &mtl_edits);
        let result = parse_obj("m.obj", &obj, &mut |name| {
            (name == "cube.mtl").then(|| ("m.mtl".to_string(), mtl.clone()))
        });
        match result {
            Ok(model) => {
                let (v, n) = (model.positions.len() as u32, model.normals.len() as u32);
                for t in &model.triangles {
                    prop_assert!(t.v.iter().all(|&i| i < v));
                    prop_assert!(t.n.iter().flatten().all(|&i| i < n));
                    prop_assert!(t.material.iter().all(|&m| (m as usize) < model.materials.len()));
                }
            }
            Err(e) => check_error(&e, &[("m.obj", &obj), ("m.mtl", &mtl)]),
        }
    }
}

#[test]
fn the_valid_obj_of_the_property_test_is_valid() {
    let m = parse_obj("m.obj", VALID_OBJ, &mut |name| {
        (name == "cube.mtl").then(|| ("m.mtl".to_string(), VALID_MTL.to_string()))
    })
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        (m.positions.len(), m.normals.len(), m.triangles.len()),
        (8, 1, 7)
    );
    assert_eq!(m.triangles[0].n, Some([0, 0, 0]));
    assert_eq!(m.triangles[2].v, [7, 6, 5]);
    assert_eq!(m.triangles[5].v, [4, 0, 3]);
    assert_eq!(m.triangles[6].v, [4, 3, 7]);
    assert_eq!(m.warnings.len(), 3, "{:?}", m.warnings);
}

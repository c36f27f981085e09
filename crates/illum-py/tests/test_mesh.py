"""Meshes from NumPy arrays are scene objects like the meshes of OBJ files."""

import numpy as np
import pytest

import illum

SCENE = """
[image]
width = 96
height = 64

[camera]
eye = [0.3, 0.8, 4]
look_at = [0, 0, 0]
fov_y = 40

[[light]]
kind = "point"
position = [-3, 4, 5]

[material.plastic]
ka = 0.1
kd = 0.6
ks = 0.4
n = 20
color = [0.9, 0.6, 0.2]
"""

# An octahedron: six vertices, eight counter-clockwise faces.
POSITIONS = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]],
                     np.float32)
FACES = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
                  [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])


def obj_text(normals=None):
    lines = [f"v {x} {y} {z}" for x, y, z in POSITIONS]
    if normals is None:
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in FACES]
    else:
        lines += [f"vn {x} {y} {z}" for x, y, z in normals]
        lines += [f"f {a + 1}//{a + 1} {b + 1}//{b + 1} {c + 1}//{c + 1}" for a, b, c in FACES]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("normals", [None, POSITIONS / np.linalg.norm(POSITIONS, axis=1)[:, None]])
@pytest.mark.parametrize("interpolation", ["phong", "flat", "gouraud"])
def test_an_array_mesh_renders_as_the_same_obj_file(tmp_path, normals, interpolation):
    (tmp_path / "octa.obj").write_text(obj_text(normals))
    text = SCENE + f'\n[shading]\ninterpolation = "{interpolation}"\n'
    from_file = illum.Scene.from_toml(
        text + '\n[[object]]\nkind = "mesh"\npath = "octa.obj"\nmaterial = "plastic"\n',
        base=tmp_path)
    from_arrays = illum.Scene.from_toml(text)
    from_arrays.add(illum.Mesh(POSITIONS, FACES, normals), material="plastic")
    expected = illum.render(from_file)
    assert expected.max() > 0.3          # the octahedron is in view and lit
    np.testing.assert_array_equal(illum.render(from_arrays), expected)


def test_array_meshes_stay_through_set_and_take_the_default_material():
    scene = illum.Scene.from_toml(SCENE)
    scene.add(illum.Mesh(POSITIONS, FACES))
    assert scene.materials == ["plastic", "default"]
    before = illum.render(scene)
    scene.set("light.0.position", [3, 4, 5])
    after = illum.render(scene)
    assert after.max() > 0.3 and not np.array_equal(before, after)
    assert "[[object]]" not in scene.to_toml()       # arrays have no text
    e = illum.explain(scene, 48, 32)
    assert e["samples"][0]["hit"]["kind"] == "mesh"
    assert e["samples"][0]["hit"]["material"] == "default"


@pytest.mark.parametrize("args, message", [
    ((POSITIONS, [[0, 1, 6]]), "faces[0][2] is 6: expected an index of positions, 0 to 5"),
    ((POSITIONS, [[0, -1, 2]]), "faces[0][1] is -1"),
    ((POSITIONS[:, :2], FACES), "positions has shape [6, 2]: expected N×3"),
    ((POSITIONS, np.zeros((0, 3), int)), "faces is empty"),
    ((POSITIONS, FACES, POSITIONS[:4]), "normals has 4 rows and positions 6"),
    ((np.full((3, 3), np.nan), [[0, 1, 2]]), "positions[0] is [NaN, NaN, NaN]: expected finite"),
])
def test_bad_arrays_are_refused(args, message):
    with pytest.raises(ValueError) as e:
        illum.Mesh(*args)
    assert str(e.value).startswith(message), str(e.value)


def test_an_unknown_material_is_refused():
    scene = illum.Scene.from_toml(SCENE)
    with pytest.raises(ValueError, match=r'material = "gold", which no \[material.\*\] table '
                                         r"defines \(defined: plastic\)"):
        scene.add(illum.Mesh(POSITIONS, FACES), material="gold")

"""Errors as Python exceptions, with the command line's messages and locations."""

import json

import pytest

import illum

BAD = '[image]\nwidth = 64\n\n[[object]]\nkind = "sphere"\ncenter = [0, 0, 0]\nradius = -1\n'


def located(text, needle):
    """1-based (line, column) of the first `needle` in `text`, counted here."""
    at = text.index(needle)
    line = text.count("\n", 0, at) + 1
    column = at - (text.rfind("\n", 0, at) + 1) + 1
    return line, column


def test_a_bad_file_names_its_line_and_column(tmp_path, cli):
    path = tmp_path / "bad.toml"
    path.write_text(BAD)
    with pytest.raises(illum.SceneError) as e:
        illum.Scene.load(path)
    line, column = located(BAD, "-1")
    assert (e.value.line, e.value.column) == (line, column) == (7, 10)
    assert e.value.file == str(path)
    assert str(e.value) == f"{path}:7:10: `object[0].radius` is -1: expected a number > 0"
    assert e.value.message == "`object[0].radius` is -1: expected a number > 0"
    assert isinstance(e.value, ValueError)
    # The CLI's report, pointer and all.
    run = cli("render", path, "-o", tmp_path / "out.png")
    assert run.returncode == 2
    assert e.value.report.strip() == run.stderr.strip()


def test_text_is_named_as_given():
    with pytest.raises(illum.SceneError) as e:
        illum.Scene.from_toml("[image]\nwidht = 64\n", name="inline.toml")
    assert str(e.value).startswith("inline.toml:2:1: unknown key `widht`")
    assert (e.value.line, e.value.column) == (2, 1)


def test_set_has_the_checks_and_message_of_set(cli, tmp_path):
    scene = illum.Scene.phong_grid()
    with pytest.raises(illum.SceneError) as e:
        scene.set("material.ks0_n0.n", -1)
    run = cli("render", "--set", "material.ks0_n0.n=-1", "-o", tmp_path / "x.png")
    assert run.returncode == 2
    assert str(e.value) == ("--set material.ks0_n0.n=-1: `material.ks0_n0.n` is -1: "
                            "expected a number ≥ 0")
    assert e.value.report.strip() == run.stderr.strip()
    assert e.value.line is None
    # The scene is unchanged by a set that failed, and a good set takes.
    assert "n = 3\n" in scene.to_toml()
    scene.set("material.ks0_n0.n", 27)
    scene.set("light.0.position=[0, 20, 40]")
    assert "n = 27" in scene.to_toml() and "position = [0, 20, 40]" in scene.to_toml()
    with pytest.raises(illum.SceneError, match="the scene has no material `white`"):
        scene.set("material.white.n", 27)
    with pytest.raises(illum.SceneError, match="expected KEY=VALUE"):
        scene.set("shading.model")


def test_set_takes_numpy_values_and_tables():
    import numpy as np

    scene = illum.Scene.phong_grid()
    scene.set("light.0.position", np.array([1.0, 2.0, 3.0]))
    scene.set("material.ks0_n0.n", np.float32(12.5))
    scene.set("light.0.attenuation", {"d0": 1})
    scene.set("shading.model", "blinn-phong")
    text = scene.to_toml()
    assert "position = [1.0, 2.0, 3.0]" in text and "n = 12.5" in text
    assert "attenuation = { d0 = 1 }" in text or "[light.attenuation]" in text
    with pytest.raises(TypeError, match="cannot set a value of type object"):
        scene.set("material.ks0_n0.n", object())


def test_a_missing_file_is_an_os_error(tmp_path):
    with pytest.raises(FileNotFoundError) as e:
        illum.Scene.load(tmp_path / "nothing.toml")
    assert str(e.value).startswith(f"{tmp_path / 'nothing.toml'}: cannot read:")


def test_render_options_are_checked():
    scene = illum.Scene.phong_grid()
    with pytest.raises(ValueError, match=r"width = 0: expected 1 to 32768 pixels"):
        illum.render(scene, width=0)
    with pytest.raises(ValueError, match=r"samples = 17: expected 1 to 16"):
        illum.render(scene, samples=17)
    with pytest.raises(ValueError, match=r'backend = "gpu": expected "raytrace" or "raster"'):
        illum.render(scene, backend="gpu")
    with pytest.raises(ValueError, match="no pass is called `foo`: expected some of emission"):
        illum.render(scene, width=8, height=8, passes=["foo"])
    with pytest.raises(ValueError, match=r"pixel \(960, 0\) is outside the 960×540 image"):
        illum.explain(scene, 960, 0)
    with pytest.raises(ValueError, match="threads = 0"):
        illum.render(scene, width=8, height=8, threads=0)


def test_gl_errors_carry_the_message_of_illum_shade(cli):
    state = {"cases": [{"material": {"shininess": 200}, "vertices": [{"position": [0, 0, -1]}]}]}
    with pytest.raises(illum.GlError) as e:
        illum.gl.shade(state)
    assert str(e.value) == "case 0: material.shininess = 200 is outside [0, 128] (GL_INVALID_VALUE)"
    run = cli("shade", input=json.dumps(state))
    assert run.returncode == 2
    assert str(e.value).split(" (")[0] in " ".join(run.stderr.replace("│", " ").split())
    with pytest.raises(illum.GlError, match="line 1 column"):
        illum.gl.shade('{"cases": [')

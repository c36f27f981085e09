"""illum.gl.shade: the README's port check, worked out by hand, and `illum shade`'s output."""

import json
import math

import pytest

import illum

# The README's "Check your port against illum" state.
PORT = {
    "name": "red plastic, point light",
    "light_model": {"ambient": [0.2, 0.2, 0.2, 1], "local_viewer": True},
    "material": {"ambient": [0.2, 0, 0, 1], "diffuse": [0.8, 0, 0, 1],
                 "specular": [0.5, 0.5, 0.5, 1], "shininess": 32},
    "lights": [{"position": [0, 2, 0, 1], "linear_attenuation": 0.1}],
    "fog": {"mode": "linear", "start": 2, "end": 12, "color": [0.5, 0.5, 0.5, 1]},
    "vertices": [{"position": [0, 0, -4], "normal": [0, 1, 1]},
                 {"position": [1, -1, -6], "normal": [0, 0, 1]}],
}


def test_the_readme_vertex_by_hand():
    out = illum.gl.shade(PORT)
    assert out["name"] == "red plastic, point light"
    # The light at (0, 2, 0) is d = √20 from (0, 0, −4): att = 1/(1 + 0.1 d);
    # n = (0, 1, 1)/√2, L = (0, 2, 4)/√20, V = (0, 0, 4)/4 (local viewer), H = (L + V)/|L + V|.
    d = math.sqrt(20)
    att = 1 / (1 + 0.1 * d)
    n = [0, 1 / math.sqrt(2), 1 / math.sqrt(2)]
    l = [0, 2 / d, 4 / d]
    h = [l[0], l[1], l[2] + 1]
    h = [c / math.sqrt(sum(x * x for x in h)) for c in h]
    n_l = sum(a * b for a, b in zip(n, l))
    n_h = sum(a * b for a, b in zip(n, h))
    lit = 0.2 * 0.2 + att * (0.8 * n_l + 0.5 * n_h ** 32)
    f = (12 - 4) / (12 - 2)
    color = f * lit + (1 - f) * 0.5
    assert round(lit, 5) == 0.56637 and round(color, 5) == 0.5531   # the README's numbers
    v0 = out["vertices"][0]
    assert v0["lit"][0] == pytest.approx(lit, abs=2e-6)
    assert v0["color"][0] == pytest.approx(color, abs=2e-6)
    assert v0["lit"][3] == 1.0


def test_the_same_as_illum_shade(cli):
    run = cli("shade", input=json.dumps(PORT))
    assert run.returncode == 0, run.stderr
    assert {"cases": [illum.gl.shade(PORT)]} == json.loads(run.stdout)
    both = {"cases": [PORT, dict(PORT, name="again")]}
    assert illum.gl.shade(both) == json.loads(cli("shade", input=json.dumps(both)).stdout)
    assert illum.gl.shade(json.dumps(PORT)) == illum.gl.shade(PORT)


def test_the_extended_states_are_illum_shades(root, cli):
    # The whole schema (glColorMaterial, a modelview with GL_NORMALIZE or GL_RESCALE_NORMAL,
    # separate specular...) goes through the same reader: the committed cases the shader
    # tests use give, from Python, what `illum shade` prints.
    text = (root / "tests" / "fixtures" / "shader" / "cases-extended.json").read_text()
    assert "color_material" in text and "modelview" in text
    run = cli("shade", input=text)
    assert run.returncode == 0, run.stderr
    assert illum.gl.shade(text) == json.loads(run.stdout)

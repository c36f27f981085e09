"""The lecture's numbers, worked out here by hand (in float64) and found in what illum gives."""

import math

import numpy as np
import pytest

import illum

S45 = math.sqrt(0.5)


def middle_sphere_point():
    """Pixel (480, 270) of the built-in 960×540 Phong grid, by hand: the orthographic camera
    at z = 20 sees 8 units high, so the pixel centre (480.5, 270.5) is at x = (480.5/960 − ½)·8·
    960/540 and y = (½ − 270.5/540)·8; the ray along −z meets the middle sphere (centre 0,
    radius 1, k_s = 0.25, n = 10) at P = (x, y, √(1 − x² − y²)), where N = P and V = +z."""
    x = (480.5 / 960 - 0.5) * 8 * 960 / 540
    y = (0.5 - 270.5 / 540) * 8
    p = np.array([x, y, math.sqrt(1 - x * x - y * y)])
    light = np.array([-20.0, 20.0, 40.0])
    l = (light - p) / np.linalg.norm(light - p)
    n_dot_l = p @ l
    r = 2 * p * n_dot_l - l
    r_dot_v = r[2]
    i = 0.1 * 1.0 + 0.45 * n_dot_l + 0.25 * r_dot_v ** 10
    return n_dot_l, r_dot_v, i


def test_the_readme_pixel_by_hand():
    n_dot_l, r_dot_v, i = middle_sphere_point()
    # The README's numbers (illum's float32 ones, rounded) are these, to float32's accuracy:
    # R·V = 2(N·L)(N·V) − L·V loses a few bits to cancellation.
    assert n_dot_l == pytest.approx(0.80322, abs=5e-6)
    assert r_dot_v == pytest.approx(0.796935, abs=2e-6)
    assert i == pytest.approx(0.487281, abs=1e-6)


def test_render_gives_the_readme_pixel():
    _, _, i = middle_sphere_point()
    image = illum.render(illum.Scene.phong_grid())
    assert image.shape == (540, 960, 3) and image.dtype == np.float32
    # float32 arithmetic against the float64 hand value: a few units in the 7th place.
    np.testing.assert_allclose(image[270, 480], [i, i, i], atol=2e-6)
    assert illum.to_rgb8(image)[270, 480].tolist() == [124, 124, 124]  # round(255·0.487281)


def test_explain_gives_the_terms():
    n_dot_l, r_dot_v, i = middle_sphere_point()
    e = illum.explain(illum.Scene.phong_grid(), 480, 270)
    (sample,) = e["samples"]
    assert sample["hit"]["object"] == 7 and sample["hit"]["material"] == "ks1_n2"
    terms = sample["terms"]
    assert (terms["k_s"][0], terms["n"]) == (0.25, 10.0)
    (light,) = terms["lights"]
    assert light["n_dot_l"] == pytest.approx(n_dot_l, abs=1e-6)
    assert light["cos_spec"] == pytest.approx(r_dot_v, abs=2e-6)   # cancellation, as above
    assert light["spec"] == pytest.approx(r_dot_v ** 10, abs=2e-6)
    assert light["diffuse"][0] == pytest.approx(0.45 * n_dot_l, abs=1e-6)
    assert e["color"][0] == pytest.approx(i, abs=2e-6)
    assert e["bytes"] == [124, 124, 124]
    # The text form is what `illum explain` prints; it carries the same numbers.
    assert "N·L = 0.80322" in str(e) and "0.487281" in str(e)


@pytest.mark.parametrize("degrees, expected", [(0, 1.0), (60, 0.5), (90, 0.0), (120, 0.0)])
def test_lambert_is_the_cosine(degrees, expected):
    t = math.radians(degrees)
    out = illum.shade([0, 0, 1], [math.sin(t), 0, math.cos(t)], [0, 0, 1],
                      model="lambert", k_d=1.0)
    np.testing.assert_allclose(out, [expected] * 3, atol=1e-6)


def test_phong_r_dot_v():
    n, l = [0, 0, 1], [-S45, 0, S45]
    # V along the mirror direction R = (S45, 0, S45): R·V = 1, so (R·V)^27 = 1.
    on_r = illum.shade(n, l, [S45, 0, S45], model="phong", k_s=1.0, n=27)
    # V along N: R·V = cos 45°, and (cos 45°)² = 0.5.
    on_n = illum.shade(n, l, n, model="phong", k_s=1.0, n=2)
    np.testing.assert_allclose(on_r, [1.0] * 3, atol=1e-5)
    np.testing.assert_allclose(on_n, [0.5] * 3, atol=1e-6)


def test_blinn_n_dot_h_is_half_the_angle():
    n, l = [0, 0, 1], [-S45, 0, S45]
    # V along N: R is 45° from V, H = (L + V)/|L + V| is 22.5° from N.
    nh = illum.shade(n, l, n, model="blinn-phong", k_s=1.0, n=1)
    rv = illum.shade(n, l, n, model="phong", k_s=1.0, n=1)
    np.testing.assert_allclose(nh, [math.cos(math.radians(22.5))] * 3, atol=1e-6)
    np.testing.assert_allclose(rv, [math.cos(math.radians(45))] * 3, atol=1e-6)


def test_the_whole_equation_at_one_point():
    # N = V = z, L at 60°: N·L = 0.5, R·V = cos 60° = 0.5.
    # I = k_a I_a + I_p (k_d N·L + k_s (R·V)^n) = 0.1 + 0.45·0.5 + 0.5·0.5^27
    t = math.radians(60)
    out = illum.shade([0, 0, 1], [math.sin(t), 0, math.cos(t)], [0, 0, 1],
                      k_a=0.1, k_d=0.45, k_s=0.5, n=27)
    np.testing.assert_allclose(out, [0.1 + 0.45 * 0.5 + 0.5 * 0.5 ** 27] * 3, atol=1e-6)


def test_attenuation_and_colours():
    # d = 5 with 1/(d + d0), d0 = 5: f_att = 0.1; N·L = 0.8 (L = (0, 0.6, 0.8)).
    # I = k_a I_a O_d + f_att I_p k_d O_d N·L = 0.1·O_d + 0.1·0.5·0.8·O_d, O_d = (1, 0.5, 0).
    out = illum.shade([0, 0, 1], [0, 0.6, 0.8], [0, 0, 1], model="lambert", k_a=0.1, k_d=0.5,
                      O_d=[1, 0.5, 0], d=5, attenuation={"d0": 5})
    np.testing.assert_allclose(out, [0.14, 0.07, 0.0], atol=1e-6)
    # min(1, 1/(kc + kl d + kq d²)) = 1/(1 + 0.5·2 + 0.25·4) = 1/3 at d = 2.
    out = illum.shade([0, 0, 1], [0, 0, 1], [0, 0, 1], model="lambert", k_d=1.0, d=2,
                      attenuation={"kc": 1, "kl": 0.5, "kq": 0.25})
    np.testing.assert_allclose(out, [1 / 3] * 3, atol=1e-6)

"""illum.shade over arrays: the same numbers as the lecture's formula written point by point
(here, in float64) and as the library's one-point `shade`, with NumPy's broadcasting."""

import math

import numpy as np
import pytest

import illum


def unit(rng, shape):
    v = rng.normal(size=shape + (3,))
    return (v / np.linalg.norm(v, axis=-1, keepdims=True)).astype(np.float32)


def attenuation_factor(att, d):
    if att is None:
        return 1.0
    if "d0" in att:
        return 1.0 / max(d + att["d0"], 1e-6)
    q = max(att["kc"] + att["kl"] * d + att["kq"] * d * d, 1e-6)
    return min(1.0, 1.0 / q) if att.get("clamp", True) else 1.0 / q


def lecture(model, N, L, V, n, k_a, k_d, k_s, O_d, O_s, I_a, I_p, d, att):
    """The lecture's equation at one point, in float64, written from the formula."""
    N, L, V = (np.asarray(x, np.float64) for x in (N, L, V))
    L = L / np.linalg.norm(L)
    nl = N @ L
    if model == "phong":
        cos = 2 * nl * (N @ V) - L @ V                 # R·V with R = 2N(N·L) − L
    elif model in ("blinn-phong", "gl"):
        h = L + V
        cos = N @ (h / np.linalg.norm(h)) if np.linalg.norm(h) > 0 else 0.0   # N·H
    else:
        cos = 0.0
    spec = max(cos, 0.0) ** n if nl > 0 and model not in ("ambient", "lambert") else 0.0
    diffuse = max(nl, 0.0) if model != "ambient" else 0.0
    f = attenuation_factor(att, d)
    return (k_a * np.asarray(I_a) * O_d
            + f * np.asarray(I_p) * (k_d * O_d * diffuse + k_s * O_s * spec))


def tolerance(ref, n, scale):
    """float32 against float64: each cosine is off by a few units in the 7th place, and the
    power multiplies a relative error by n."""
    return 1e-6 + scale * 1e-7 * (np.asarray(n)[..., None] + 4) * np.abs(ref)


@pytest.mark.parametrize("model", ["phong", "blinn-phong", "lambert", "ambient", "gl"])
@pytest.mark.parametrize("att", [None, {"d0": 1.5}, {"kc": 0.5, "kl": 0.1, "kq": 0.02}])
def test_arrays_equal_the_formula_point_by_point(model, att):
    rng = np.random.default_rng(22)
    m = 2000
    N, L, V = unit(rng, (m,)), unit(rng, (m,)), unit(rng, (m,))
    n = rng.uniform(0, 200, m).astype(np.float32)
    n[:100] = np.round(n[:100])                     # whole exponents: repeated squaring
    k_a, k_d, k_s = (rng.uniform(0, 1, m).astype(np.float32) for _ in range(3))
    O_d = rng.uniform(0, 1, (m, 3)).astype(np.float32)
    O_s = np.float32(0.8)
    d = rng.uniform(0.5, 20, m).astype(np.float32)
    I_a, I_p = [0.3, 0.2, 0.1], 0.9
    kw = dict(model=model, n=n, k_a=k_a, k_d=k_d, k_s=k_s, O_d=O_d, O_s=O_s, I_a=I_a,
              I_p=I_p, d=d, attenuation=att)
    out = illum.shade(N, L, V, **kw)
    assert out.shape == (m, 3) and out.dtype == np.float32
    ref = np.array([
        lecture(model, N[i], L[i], V[i], float(n[i]), float(k_a[i]), float(k_d[i]),
                float(k_s[i]), O_d[i].astype(np.float64), float(O_s), I_a, I_p, float(d[i]),
                att)
        for i in range(m)
    ])
    err = np.abs(out - ref)
    assert (err <= tolerance(ref, n, 8)).all(), f"max error {err.max()}"
    # The library's one-point path, illum_shading::shade, point by point: the same formula
    # functions, so within the kernel's last-place differences (fused multiply-adds).
    scalar = illum._shade(N, L, V, model, n, k_a, k_d, k_s, O_d, O_s, I_a, I_p, d, att,
                          None, "scalar")
    assert (np.abs(out - scalar) <= tolerance(scalar, n, 4)).all()


def test_uniform_material_is_the_fast_path_with_the_same_numbers():
    rng = np.random.default_rng(7)
    N, L, V = unit(rng, (5000,)), unit(rng, (5000,)), unit(rng, (5000,))
    kw = dict(n=27, k_a=0.1, k_d=0.45, k_s=0.5)
    one = illum.shade(N, L, V, **kw)
    each = illum.shade(N, L, V, **{k: np.full(5000, v, np.float32) for k, v in kw.items()})
    np.testing.assert_array_equal(one, each)
    for i in (0, 17, 4999):
        ref = lecture("phong", N[i], L[i], V[i], 27, 0.1, 0.45, 0.5, 1.0, 1.0, 1.0, 1.0, 1.0,
                      None)
        assert (np.abs(one[i] - ref) <= tolerance(ref, 27, 8)).all()


def test_broadcasting_like_numpy():
    # The lecture's curves: (R·V)^n against the viewer's angle, one row per exponent.
    angles = np.radians(np.linspace(-90, 90, 37))
    V = np.stack([np.sin(angles), np.zeros_like(angles), np.cos(angles)], axis=-1)
    n = np.array([1, 5, 10, 27, 200])[:, None]
    L = [-math.sqrt(0.5), 0, math.sqrt(0.5)]
    out = illum.shade([0, 0, 1], L, V, model="phong", k_s=1, n=n)
    assert out.shape == (5, 37, 3)
    for r, exponent in enumerate([1, 5, 10, 27, 200]):
        for c, a in enumerate(angles):
            # R = (S45, 0, S45) is at +45°: R·V = cos(a − 45°).
            expect = max(math.cos(a - math.radians(45)), 0) ** exponent
            assert out[r, c, 0] == pytest.approx(expect, abs=1e-6 + 2e-7 * exponent)
    # Stride-0 and reversed views are read as NumPy reads them.
    Vr = V[::-1]
    np.testing.assert_array_equal(illum.shade([0, 0, 1], L, Vr, k_s=1, n=n),
                                  out[:, ::-1])


def test_inputs_any_float_type_and_lists():
    a = illum.shade([[0, 0, 1]], [[0.0, 0.6, 0.8]], [[0, 0, 1]], model="lambert", k_d=1)
    b = illum.shade(np.array([[0, 0, 1]], np.float64), np.array([[0, 0.6, 0.8]]),
                    np.array([[0, 0, 1]], np.float16), model="lambert", k_d=1)
    np.testing.assert_allclose(a, [[0.8, 0.8, 0.8]], atol=1e-6)
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("kw, message", [
    (dict(k_d=-0.5), "k_d is -0.5: expected a finite number ≥ 0"),
    (dict(k_s=np.array([0.5, np.nan])), "k_s[1] is NaN: expected a finite number ≥ 0"),
    (dict(model="cook-torrance"), "model = \"cook-torrance\": expected one of ambient, lambert, "
                                  "phong, blinn-phong, gl"),
    (dict(I_p=[1, 2]), "I_p has shape (2,): expected a number or [r, g, b]"),
    (dict(attenuation={"d1": 2}), "attenuation = {'d1': 2}: expected None or 'none'"),
    (dict(O_d=np.ones((3, 2))), "O_d has shape (3, 2): expected a number, [r, g, b] or …×3"),
])
def test_errors_say_what_was_expected(kw, message):
    N = np.tile([0.0, 0.0, 1.0], (2, 1))
    with pytest.raises(ValueError) as e:
        illum.shade(N, N, N, **kw)
    assert str(e.value).startswith(message), str(e.value)


def test_shapes_that_do_not_broadcast():
    with pytest.raises(ValueError, match="do not broadcast"):
        illum.shade(np.ones((4, 3)), np.ones((5, 3)), [0, 0, 1])
    with pytest.raises(ValueError, match=r"N has shape \(4, 2\): expected …×3"):
        illum.shade(np.ones((4, 2)), [0, 0, 1], [0, 0, 1])


def test_threads_give_the_same_bits():
    rng = np.random.default_rng(3)
    N, L, V = unit(rng, (20000,)), unit(rng, (20000,)), unit(rng, (20000,))
    kw = dict(n=rng.uniform(1, 100, 20000), k_d=0.5, k_s=0.5)
    np.testing.assert_array_equal(illum.shade(N, L, V, threads=1, **kw),
                                  illum.shade(N, L, V, threads=2, **kw))

"""Renders from Python are `illum render`'s: the same PNG bytes, the same pixels."""

import io
import json

import numpy as np
import pytest
from PIL import Image as PILImage

import illum

CASES = [
    # (scene file or None for the built-in scene, extra CLI arguments, render() keywords)
    (None, ["--width", "480", "--height", "270"], dict(width=480, height=270)),
    ("scenes/colored.toml", ["--width", "320", "--height", "180"], dict(width=320, height=180)),
    ("scenes/depth-cue.toml", ["--width", "360", "--height", "180"], dict(width=360, height=180)),
    ("scenes/glass-sphere.toml", ["--width", "240", "--height", "160", "--backend", "raster"],
     dict(width=240, height=160, backend="raster")),
    ("scenes/attenuation.toml", ["--width", "300", "--height", "100", "--set", "image.samples=2"],
     dict(width=300, height=100, samples=2)),
]


def scene_of(root, path):
    return illum.Scene.phong_grid() if path is None else illum.Scene.load(root / path)


@pytest.mark.parametrize("path, args, kw", CASES, ids=lambda c: str(c)[:30])
def test_the_bytes_of_illum_render(root, cli, tmp_path, path, args, kw):
    out = tmp_path / "cli.png"
    run = cli("render", *([root / path] if path else []), *args, "-o", out, "--quiet")
    assert run.returncode == 0, run.stderr
    image = illum.render(scene_of(root, path), **kw)
    assert isinstance(image, np.ndarray) and image.dtype == np.float32
    png = out.read_bytes()
    # The PNG Jupyter shows is the file illum render writes, byte for byte ...
    assert image._repr_png_() == png
    # ... and the 8-bit pixels of the array are the file's pixels.
    pixels = np.asarray(PILImage.open(io.BytesIO(png)).convert("RGB"))
    np.testing.assert_array_equal(illum.to_rgb8(image, "linear"), pixels)


def test_srgb_is_encoded_as_the_cli_encodes_it(root, cli, tmp_path):
    out = tmp_path / "srgb.png"
    run = cli("render", "--width", "200", "--height", "100", "--set", "image.encoding=srgb",
              "-o", out, "--quiet")
    assert run.returncode == 0, run.stderr
    scene = illum.Scene.phong_grid()
    scene.set("image.encoding", "srgb")
    image = illum.render(scene, width=200, height=100)
    assert scene.encoding == image.encoding == "srgb"
    assert illum.to_png(image) == out.read_bytes()
    # sRGB by hand at one pixel: 1.055·I^(1/2.4) − 0.055.
    i = float(image[50, 100, 0])
    assert illum.to_rgb8(image, "srgb")[50, 100, 0] == round(255 * (1.055 * i ** (1 / 2.4) - 0.055))


def test_the_image_is_the_films_memory():
    image = illum.render(illum.Scene.phong_grid(), width=64, height=36)
    # No copy: the array views the renderer's film (16 bytes a pixel: x, y, z, padding).
    assert image.strides == (64 * 16, 16, 4)
    assert not image.flags.owndata
    base = image
    while isinstance(base, np.ndarray):
        base = base.base
    assert type(base).__name__ == "FilmBuffer"
    packed = np.ascontiguousarray(image)
    np.testing.assert_array_equal(packed, image)
    assert illum.to_png(packed) == illum.to_png(image)


@pytest.mark.parametrize("path", ["scenes/depth-cue.toml", "scenes/glass-sphere.toml",
                                  "scenes/attenuation.toml"])
def test_passes_sum_to_the_beauty(root, path):
    scene = illum.Scene.load(root / path)
    beauty, passes = illum.render(scene, width=160, height=90, passes=illum.PASSES)
    assert set(passes) == set(illum.PASSES)
    np.testing.assert_array_equal(beauty, illum.render(scene, width=160, height=90))
    total = sum(passes[name].astype(np.float64) for name in illum.ADDITIVE_PASSES)
    np.testing.assert_allclose(total, beauty, rtol=1e-5, atol=1e-6)
    assert passes["s0"].min() >= 0 and passes["s0"].max() <= 1


def test_threads_do_not_change_a_pixel():
    scene = illum.Scene.phong_grid()
    one = illum.render(scene, width=200, height=120, threads=1)
    np.testing.assert_array_equal(one, illum.render(scene, width=200, height=120, threads=2))


def test_kept_hits_shade_what_a_render_gives():
    scene = illum.Scene.phong_grid()
    scene.set("image.width", 120)
    scene.set("image.height", 68)
    kept = illum.KeptHits(scene)
    assert len(kept) == 120 * 68
    changed = scene.copy()
    changed.set("material.ks2_n4.ks", 0.9)
    changed.set("shading.model", "blinn-phong")
    changed.set("light.0.position", [10, 10, 30])
    assert kept.fits(changed)
    np.testing.assert_array_equal(kept.shade(changed), illum.render(changed))
    assert not np.array_equal(kept.shade(changed), illum.render(scene))
    bigger = scene.copy()
    bigger.set("image.width", 121)
    assert not kept.fits(bigger)
    with pytest.raises(ValueError, match="find them again"):
        kept.shade(bigger)


def test_the_shading_only_copy_equals_set():
    scene = illum.Scene.phong_grid()
    sets = [("material.ks0_n0.kd", 0.9), ("light.0.intensity", 0.7),
            ("shading.viewer", "infinite"), ("depth_cue", {"front": 10, "back": 30})]
    quick = scene._shaded(sets)
    full = scene.copy()
    for k, v in sets:
        full.set(k, v)
    assert quick.to_toml() == full.to_toml()
    np.testing.assert_array_equal(illum.render(quick, width=96, height=54),
                                  illum.render(full, width=96, height=54))
    with pytest.raises(illum.SceneError, match=r"--set light.0.intensity=-1: "):
        scene._shaded([("light.0.intensity", -1)])


def test_set_on_a_mesh_scene_is_a_fresh_load(root):
    # The meshes a scene built are kept for the next `set` (and dropped when the geometry
    # changes): whatever was set before, the scene is the one its text loads.
    scene = illum.Scene.load(root / "scenes/teapot.toml")
    for x in (0.5, 1.0, 0.0):
        scene.set("object.0.transform.translate", [x, 0, 0])
    scene.set("material.plastic.ks", 0.2)
    shaded = scene._shaded([("light.1.intensity", 0.6)])
    fresh = illum.Scene.from_toml(scene.to_toml(), base=root / "scenes")
    fresh.set("light.1.intensity", 0.6)
    assert shaded.to_toml() == fresh.to_toml()
    kw = dict(width=120, height=90, samples=1)
    np.testing.assert_array_equal(illum.render(shaded, **kw), illum.render(fresh, **kw))


@pytest.mark.parametrize("path, pixel", [(None, (480, 270)), ("scenes/depth-cue.toml", (200, 180)),
                                         ("scenes/glass-sphere.toml", (300, 200))])
def test_explain_is_explain_json(root, cli, path, pixel):
    x, y = pixel
    args = ([root / path] if path else []) + ["--pixel", f"{x},{y}", "--json"]
    run = cli("explain", *args)
    assert run.returncode == 0, run.stderr
    assert dict(illum.explain(scene_of(root, path), x, y)) == json.loads(run.stdout)
    text = cli("explain", *args[:-1]).stdout
    assert str(illum.explain(scene_of(root, path), x, y)) == text


def test_to_toml_reads_back_as_the_same_scene(root):
    scene = illum.Scene.load(root / "scenes" / "colored.toml")
    scene.set("material.white.n", 64)
    again = illum.Scene.from_toml(scene.to_toml(), base=root / "scenes")
    np.testing.assert_array_equal(illum.render(again, width=160, height=90),
                                  illum.render(scene, width=160, height=90))

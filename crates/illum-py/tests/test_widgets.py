"""illum.widgets.lab: the sliders re-shade the picture through KeptHits, as render would."""

import io

import numpy as np
from PIL import Image as PILImage

import illum
import illum.widgets


def pixels(png):
    return np.asarray(PILImage.open(io.BytesIO(png)).convert("RGB"))


def test_the_sliders_shade_what_render_gives():
    scene = illum.Scene.phong_grid()
    lab = illum.widgets.lab(scene, width=240, height=135)
    c = lab.controls
    c["model"].value = "blinn-phong"
    c["material"].value = "ks2_n4"
    c["ks"].value = 0.9
    c["n"].value = 50.0
    c["color"].value = "#ff8000"
    c["light_x"].value = 5.0
    c["attenuation"].value = "d0"
    c["d0"].value = 2.0
    assert lab.state["material.ks2_n4.ks"] == 0.9 and "material.ks2_n3.ks" not in lab.state
    assert lab.state["light.0.attenuation"] == {"d0": 2.0}
    expected = scene.copy()
    for key, value in [("image.width", 240), ("image.height", 135), *lab.state.items()]:
        expected.set(key, value)
    assert lab.status.value == ""
    np.testing.assert_array_equal(pixels(lab.image.value), illum.to_rgb8(illum.render(expected)))
    assert lab.scene().to_toml() != scene.to_toml()
    assert scene.width == 960          # the scene given is not changed


def test_a_bad_value_is_shown_with_its_message_and_the_picture_kept():
    lab = illum.widgets.lab(illum.Scene.phong_grid(), width=96, height=54)
    before = lab.image.value
    lab.controls["attenuation"].value = "d0"
    lab.controls["d0"].value = -1.0
    assert "expected a finite number ≥ 0" in lab.status.value
    lab.controls["d0"].value = 1.0
    assert lab.status.value == "" and lab.image.value != before


def test_explain_in_the_panel():
    lab = illum.widgets.lab(illum.Scene.phong_grid())       # 512×288
    lab.controls["x"].value, lab.controls["y"].value = 256, 144
    lab.controls["explain"].click()
    assert "pixel (256, 144)" in lab.explanation.value and "N·L" in lab.explanation.value


def test_every_material_then_one_then_every_again():
    # The overrides apply in the order they were last made: k_s for every material, then one
    # material's, then every material's again, which replaces that one's too.
    scene = illum.Scene.phong_grid()
    lab = illum.widgets.lab(scene, width=96, height=54)
    c = lab.controls
    c["ks"].value = 0.3
    c["material"].value = "ks2_n4"
    c["ks"].value = 0.9
    assert list(lab.state) == ["material.*.ks", "material.ks2_n4.ks"]
    assert "ks = 0.9" in lab.scene().to_toml().split("[material.ks2_n4]")[1].split("[")[0]
    c["material"].value = "(every material)"
    c["ks"].value = 0.5
    assert list(lab.state) == ["material.ks2_n4.ks", "material.*.ks"]
    text = lab.scene().to_toml()
    assert text.count("ks = 0.5") == 15 and "ks = 0.9" not in text
    expected = scene.copy()
    for key, value in [("image.width", 96), ("image.height", 54), ("material.*.ks", 0.5)]:
        expected.set(key, value)
    np.testing.assert_array_equal(pixels(lab.image.value), illum.to_rgb8(illum.render(expected)))

"""The lighting lab in a notebook: ipywidgets sliders that re-shade a scene as they move.

Needs ipywidgets (``pip install illum[widgets]``)::

    import illum, illum.widgets
    illum.widgets.lab(illum.Scene.phong_grid())

The controls are those of ``illum lab``: the model, ``k_a``, ``k_d``, ``k_s``, ``n`` (on a log
scale, 1 to 1000), ``O_d`` and ``O_s`` for every material or one of them, ``I_a``, each light's
position, intensity and attenuation, and the viewer. What every pixel sees is found once
(:class:`illum.KeptHits`); each change is only shaded again, through the library's re-shade
API, so the picture follows the sliders. Every change is a ``scene.set`` — checked as a scene
file's value, with the same messages, which the panel shows — of a scene whose meshes are
built once. "explain" prints every term of the equation at the
pixel given, as ``illum explain`` does.
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Tuple

from . import KeptHits, Scene, SceneError, explain, to_png

__all__ = ["lab", "Lab"]

_MODELS = ["ambient", "lambert", "phong", "blinn-phong"]

_EQUATIONS = {
    "ambient": "I = k_a I_a O_d",
    "lambert": "I = k_a I_a O_d + f_att I_p k_d O_d max(N·L, 0)",
    "phong": "I = k_a I_a O_d + f_att I_p [k_d O_d max(N·L, 0) + k_s O_s max(R·V, 0)^n]",
    "blinn-phong": "I = k_a I_a O_d + f_att I_p [k_d O_d max(N·L, 0) + k_s O_s max(N·H, 0)^n]",
    "gl": "OpenGL 1.x: e + a·a_g + Σ att·spot·[a·a_l + d·d_l (n·L) + s·s_l (n·h)^n]",
}

_EVERY = "(every material)"


def _hex(rgb: List[float]) -> str:
    return "#" + "".join(f"{round(255 * min(max(c, 0.0), 1.0)):02x}" for c in rgb)


def _rgb(hex_color: str) -> List[float]:
    h = hex_color.lstrip("#")
    return [int(h[i:i + 2], 16) / 255 for i in (0, 2, 4)]


def lab(
    scene: Scene,
    *,
    width: Optional[int] = None,
    height: Optional[int] = None,
    threads: Optional[int] = None,
) -> "Lab":
    """A panel of the lab's controls and the picture of ``scene`` they shade.

    ``width`` and ``height`` set the picture's size (default: the scene's, at most 512 wide
    with its aspect kept). The scene itself is not changed; ``panel.scene()`` is the scene the
    controls describe, to render or save (``panel.scene().to_toml()``).
    """
    return Lab(scene, width=width, height=height, threads=threads)


def _import_widgets():
    try:
        import ipywidgets
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "illum.widgets needs ipywidgets: pip install 'illum[widgets]'"
        ) from e
    return ipywidgets


class Lab:
    """The panel :func:`lab` makes: ``panel.widget`` is the ipywidgets box (a Jupyter cell
    showing the panel shows it), ``panel.controls`` the controls by name, ``panel.image``
    the image widget and ``panel.state`` the overrides the controls have made, ``{key:
    value}`` in ``scene.set``'s keys, applied in order (``material.*.ks`` for every
    material)."""

    def __init__(self, scene: Scene, *, width=None, height=None, threads=None) -> None:
        W = _import_widgets()
        base = scene.copy()
        if width is None and height is None and scene.width > 512:
            width, height = 512, max(1, round(512 * scene.height / scene.width))
        if width is not None:
            base.set("image.width", int(width))
        if height is not None:
            base.set("image.height", int(height))
        self._base = base
        self._kept = KeptHits(base, threads=threads)
        self.state: Dict[str, Any] = {}
        self._syncing = False
        c = base._controls()
        self._start = c
        names = list(c["materials"])
        first: Dict[str, Any] = c["materials"][names[0]] if names else {
            "ka": 0.1, "kd": 0.45, "ks": 0.5, "n": 27.0, "color": [1, 1, 1],
            "specular_color": [1, 1, 1]}
        slider = dict(continuous_update=True, readout_format=".3f",
                      style={"description_width": "4em"})
        ctl: Dict[str, Any] = {
            "model": W.Dropdown(options=_MODELS + (["gl"] if c["model"] == "gl" else []),
                                value=c["model"], description="model"),
            "material": W.Dropdown(options=[_EVERY] + names, value=_EVERY,
                                   description="material"),
            "ka": W.FloatSlider(value=first["ka"], min=0, max=1, step=0.01,
                                description="k_a", **slider),
            "kd": W.FloatSlider(value=first["kd"], min=0, max=1, step=0.01,
                                description="k_d", **slider),
            "ks": W.FloatSlider(value=first["ks"], min=0, max=1, step=0.01,
                                description="k_s", **slider),
            "n": W.FloatLogSlider(value=max(first["n"], 1.0), base=10, min=0, max=3,
                                  step=0.01, description="n", **slider),
            "color": W.ColorPicker(value=_hex(first["color"]), description="O_d",
                                   concise=False),
            "specular_color": W.ColorPicker(value=_hex(first["specular_color"]),
                                            description="O_s", concise=False),
            "ambient": W.FloatSlider(value=c["ambient"][0], min=0, max=1, step=0.01,
                                     description="I_a", **slider),
            "viewer": W.Dropdown(options=["local", "infinite"], value=c["viewer"],
                                 description="viewer"),
        }
        lights = c["lights"]
        self._lights = lights
        if lights:
            l0 = lights[0]
            where = l0.get("position", l0.get("direction"))
            ctl["light"] = W.Dropdown(options=[(f"light {i}", i) for i in range(len(lights))],
                                      value=0, description="light")
            for k, axis in enumerate("xyz"):
                ctl[f"light_{axis}"] = W.FloatText(value=where[k], description=axis,
                                                   style={"description_width": "1em"},
                                                   layout={"width": "9em"})
            ctl["intensity"] = W.FloatSlider(value=l0["intensity"][0], min=0, max=2,
                                             step=0.01, description="I_p", **slider)
            ctl["attenuation"] = W.Dropdown(
                options=[("none", "none"), ("1/(d + d0)", "d0"),
                         ("min(1, 1/(kc + kl d + kq d²))", "clamped")],
                value="none", description="f_att")
            for name, v in (("d0", 1.0), ("kc", 1.0), ("kl", 0.0), ("kq", 0.0)):
                ctl[name] = W.FloatText(value=v, description=name,
                                     style={"description_width": "2em"},
                                     layout={"width": "9em"})
        ctl["x"] = W.BoundedIntText(value=base.width // 2, min=0, max=base.width - 1,
                                    description="x", layout={"width": "9em"},
                                    style={"description_width": "1em"})
        ctl["y"] = W.BoundedIntText(value=base.height // 2, min=0, max=base.height - 1,
                                    description="y", layout={"width": "9em"},
                                    style={"description_width": "1em"})
        ctl["explain"] = W.Button(description="explain pixel")
        self.controls = ctl
        self.image = W.Image(format="png")
        self.equation = W.HTML()
        self.status = W.HTML()
        self.explanation = W.HTML()

        for name in ("model", "ka", "kd", "ks", "n", "color", "specular_color", "ambient",
                     "viewer", "light_x", "light_y", "light_z", "intensity", "attenuation",
                     "d0", "kc", "kl", "kq"):
            if name in ctl:
                ctl[name].observe(lambda change, name=name: self._changed(name), names="value")
        ctl["material"].observe(lambda change: self._pick_material(), names="value")
        if "light" in ctl:
            ctl["light"].observe(lambda change: self._pick_light(), names="value")
        ctl["explain"].on_click(lambda button: self._explain())

        rows = [
            W.HBox([ctl["model"], ctl["viewer"], ctl["ambient"]]),
            W.HBox([ctl["material"], ctl["ka"], ctl["kd"]]),
            W.HBox([ctl["ks"], ctl["n"]]),
            W.HBox([ctl["color"], ctl["specular_color"]]),
        ]
        if "light" in ctl:
            rows.append(W.HBox([ctl["light"], ctl["light_x"], ctl["light_y"], ctl["light_z"],
                                ctl["intensity"]]))
            rows.append(W.HBox([ctl["attenuation"], ctl["d0"], ctl["kc"], ctl["kl"],
                                ctl["kq"]]))
        rows.append(W.HBox([ctl["x"], ctl["y"], ctl["explain"]]))
        self.widget = W.VBox([self.image, self.equation, self.status] + rows
                             + [self.explanation])
        self._draw()

    # What the controls mean as scene keys.

    def _materials(self) -> List[str]:
        chosen = self.controls["material"].value
        return list(self._start["materials"]) if chosen == _EVERY else [chosen]

    def _put(self, key: str, value: Any) -> None:
        """Set ``key`` last: the overrides apply in order, so a value for every material
        (``material.*.ks``) set after one material's replaces it."""
        self.state.pop(key, None)
        self.state[key] = value

    def _changed(self, name: str) -> None:
        if self._syncing:
            return
        c = self.controls
        chosen = c["material"].value
        target = "*" if chosen == _EVERY else chosen
        if name in ("ka", "kd", "ks", "n"):
            self._put(f"material.{target}.{name}", float(c[name].value))
        elif name in ("color", "specular_color"):
            self._put(f"material.{target}.{name}", _rgb(c[name].value))
        elif name == "model":
            self._put("shading.model", c["model"].value)
        elif name == "ambient":
            self._put("shading.ambient", float(c["ambient"].value))
        elif name == "viewer":
            self._put("shading.viewer", c["viewer"].value)
        elif name.startswith("light_") or name == "intensity":
            i = c["light"].value
            key = "position" if "position" in self._lights[i] else "direction"
            self._put(f"light.{i}.{key}", [float(c[f"light_{a}"].value) for a in "xyz"])
            self._put(f"light.{i}.intensity", float(c["intensity"].value))
        else:  # the attenuation and its coefficients
            i = c["light"].value
            kind = c["attenuation"].value
            if kind == "none":
                value: Any = "none"
            elif kind == "d0":
                value = {"d0": float(c["d0"].value)}
            else:
                value = {k: float(c[k].value) for k in ("kc", "kl", "kq")}
            self._put(f"light.{i}.attenuation", value)
        self._draw()

    def _pick_material(self) -> None:
        """Show the chosen material's values (the first one's for every material)."""
        names = self._materials()
        if not names:
            return
        m = self.scene()._controls()["materials"][names[0]]
        self._syncing = True
        try:
            for k in ("ka", "kd", "ks"):
                self.controls[k].value = m[k]
            self.controls["n"].value = max(m["n"], 1.0)
            self.controls["color"].value = _hex(m["color"])
            self.controls["specular_color"].value = _hex(m["specular_color"])
        finally:
            self._syncing = False

    def _pick_light(self) -> None:
        i = self.controls["light"].value
        light = self.scene()._controls()["lights"][i]
        where = light.get("position", light.get("direction"))
        self._syncing = True
        try:
            for k, a in enumerate("xyz"):
                self.controls[f"light_{a}"].value = where[k]
            self.controls["intensity"].value = light["intensity"][0]
        finally:
            self._syncing = False

    # The picture.

    def scene(self) -> Scene:
        """The scene the controls describe (a new one; the panel's own is not changed)."""
        return self._base._shaded(list(self.state.items()))

    def _draw(self) -> None:
        try:
            scene = self.scene()
        except (SceneError, ValueError, TypeError) as e:
            self.status.value = f"<pre style='color:#b00'>{_escape(str(e))}</pre>"
            return
        self.image.value = to_png(self._kept.shade(scene))
        self.status.value = ""
        c = self.controls
        m = c["model"].value
        self.equation.value = (
            f"<code>{_escape(_EQUATIONS.get(m, m))}</code><br><code>k_a = {c['ka'].value:.3g}, "
            f"k_d = {c['kd'].value:.3g}, k_s = {c['ks'].value:.3g}, n = {c['n'].value:.3g}, "
            f"I_a = {c['ambient'].value:.3g}</code>"
        )

    def _explain(self) -> None:
        try:
            text = str(explain(self.scene(), self.controls["x"].value, self.controls["y"].value))
        except (SceneError, ValueError) as e:
            text = str(e)
        self.explanation.value = f"<pre>{_escape(text)}</pre>"

    def _ipython_display_(self) -> None:  # pragma: no cover - needs a notebook front end
        from IPython.display import display

        display(self.widget)


def _escape(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")

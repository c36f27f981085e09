"""illum: the classic local illumination models, exact to the formula, from Python.

Ambient, Lambert, Phong and Blinn-Phong, distance attenuation, depth cueing and refraction,
computed by the Rust renderer ``illum`` (CPU only, no GL). In a notebook::

    import illum
    scene = illum.Scene.phong_grid()
    illum.render(scene)          # the lecture's Phong figure, shown as an image

* :class:`Scene` — a scene file (``Scene.load``, ``Scene.from_toml``, ``Scene.phong_grid``),
  changed with ``scene.set("material.white.n", 27)`` (the keys and checks of ``--set``);
* :func:`render` — a linear float32 H×W×3 :class:`Image` (a ``numpy.ndarray``), and with
  ``passes=`` every term of the equation as its own image;
* :func:`explain` — every term of the equation at one pixel, with its numbers;
* :func:`shade` — the equation over NumPy arrays of ``N``, ``L``, ``V``, by the renderer's
  own kernel, for plotting the lecture's curves without a scene;
* :class:`Mesh` — a triangle mesh from arrays, added to a scene with ``scene.add``;
* :class:`KeptHits` — what every pixel sees, found once and shaded again and again;
* :mod:`illum.gl` — OpenGL 1.x fixed-function lighting of GL state (``illum shade``);
* :mod:`illum.widgets` — the lab's sliders in a notebook (``pip install illum[widgets]``).

Errors in scenes raise :class:`SceneError` with the command line's message,
``file:line:col: message``. A render runs with the GIL released and stops on Ctrl-C
(``KeyboardInterrupt``).
"""

from __future__ import annotations

import json as _json
from typing import Any, Dict, Iterable, Mapping, Optional, Sequence, Tuple, Union, cast

import numpy as np

from . import _illum
from ._illum import GlError, KeptHits as _KeptHits, Mesh, Scene, SceneError

__all__ = [
    "Scene",
    "Mesh",
    "Image",
    "KeptHits",
    "SceneError",
    "GlError",
    "render",
    "explain",
    "Explanation",
    "shade",
    "to_rgb8",
    "to_png",
    "PASSES",
    "ADDITIVE_PASSES",
    "gl",
]

__version__ = _illum.__version__

#: Every pass :func:`render` can give, in order.
PASSES: Tuple[str, ...] = tuple(_illum.pass_names())

#: The passes that sum to the beauty image (in linear float).
ADDITIVE_PASSES: Tuple[str, ...] = (
    "emission",
    "ambient",
    "diffuse",
    "specular",
    "reflected",
    "transmitted",
    "depth-cue",
    "background",
)


class Image(np.ndarray):
    """A rendered image: a float32 H×W×3 ``numpy.ndarray`` of linear RGB, shown as a picture
    in Jupyter.

    It is an ordinary array in every other way. A render's image views the renderer's own
    film without a copy, so its pixels are 16 bytes apart (``np.ascontiguousarray`` makes a
    packed copy where one is needed). ``encoding`` ("linear" or "srgb", the scene's
    ``image.encoding``) is how it becomes 8-bit for display, as in the PNG ``illum render``
    writes.
    """

    encoding: str = "linear"

    def __array_finalize__(self, obj: Any) -> None:
        self.encoding = getattr(obj, "encoding", "linear")

    def _repr_png_(self) -> Optional[bytes]:
        """The PNG ``illum render`` would write, for Jupyter (None unless H×W×3)."""
        if self.ndim != 3 or self.shape[2] != 3 or self.shape[0] == 0 or self.shape[1] == 0:
            return None
        return to_png(self, self.encoding)


def _image(array: np.ndarray, encoding: str) -> Image:
    out = array.view(Image)
    out.encoding = encoding
    return out


def render(
    scene: Scene,
    *,
    width: Optional[int] = None,
    height: Optional[int] = None,
    samples: Optional[int] = None,
    backend: Optional[str] = None,
    passes: Iterable[str] = (),
    threads: Optional[int] = None,
) -> Union[Image, Tuple[Image, Dict[str, Image]]]:
    """Render ``scene``: a linear float32 H×W×3 :class:`Image`.

    ``width``, ``height``, ``samples`` (N×N sub-pixel samples) and ``backend``
    (``"raytrace"`` or ``"raster"``) override the scene's, as ``illum render --width …``
    does; None keeps the scene's. ``threads`` is the number of worker threads (None: every
    core). The pixels are those of ``illum render``: ``to_rgb8(image, scene.encoding)`` has
    the bytes of its PNG.

    With ``passes`` (names from :data:`PASSES`, as ``--passes`` takes them) the result is
    ``(beauty, {name: image})``; the passes of :data:`ADDITIVE_PASSES` sum to the beauty.

    The render runs with the GIL released. Ctrl-C (any signal whose handler raises) stops it:
    no new row is started, and ``KeyboardInterrupt`` is raised, saying how many rows were done.

    >>> scene = Scene.phong_grid()
    >>> image = render(scene, width=96, height=54)
    >>> image.shape, image.dtype
    ((54, 96, 3), dtype('float32'))
    """
    names = [passes] if isinstance(passes, str) else list(passes)
    out = _illum.render(
        scene,
        width=width,
        height=height,
        samples=samples,
        backend=backend,
        passes=names,
        threads=threads,
    )
    encoding = scene.encoding
    if not names:
        return _image(cast(np.ndarray, out), encoding)
    beauty, layers = cast(Tuple[np.ndarray, Dict[str, np.ndarray]], out)
    return _image(beauty, encoding), {k: _image(v, encoding) for k, v in layers.items()}


class KeptHits:
    """What every camera sample of a scene hits, found once, to shade the scene again with
    other materials, lights or shading settings at about half the cost of a render.

    ``KeptHits(scene).shade(changed)`` has the pixels of ``render(changed)`` for any
    ``changed`` scene that differs from ``scene`` in shading only (``fits`` tells: the same
    image size, samples and number of objects). This is what :func:`illum.widgets.lab`
    re-renders with (the library's ``illum::render::KeptHits``).

    >>> scene = Scene.phong_grid()
    >>> scene.set("image.width", 48); scene.set("image.height", 27)
    >>> kept = KeptHits(scene)
    >>> scene.set("shading.ambient", 0.5)
    >>> bool((kept.shade(scene) == render(scene)).all())
    True
    """

    def __init__(self, scene: Scene, *, threads: Optional[int] = None) -> None:
        self._kept = _KeptHits(scene, threads=threads)

    def fits(self, scene: Scene) -> bool:
        """Whether these hits can be shaded under ``scene``."""
        return self._kept.fits(scene)

    def shade(self, scene: Scene) -> Image:
        """Shade the kept hits under ``scene``: the image ``render(scene)`` gives.

        Raises ValueError if the hits do not fit ``scene``.
        """
        return _image(self._kept.shade(scene), scene.encoding)

    def __len__(self) -> int:
        return len(self._kept)


class Explanation(dict):
    """What :func:`explain` returns: the object of ``illum explain --json`` as a dict, and its
    text form (what ``illum explain`` prints) in ``text``."""

    text: str = ""

    def __str__(self) -> str:
        return self.text


def explain(
    scene: Scene,
    x: int,
    y: int,
    *,
    width: Optional[int] = None,
    height: Optional[int] = None,
) -> Explanation:
    """Every term of the lighting equation at pixel (``x``, ``y``), with its numbers.

    The fields of ``illum explain --pixel X,Y --json``: ``pixel``, ``samples`` (each with
    ``hit`` — object, material, P, N, V — and ``terms``: ``k_a``, ``k_d``, ``k_s``, ``n``, and
    per light ``l``, ``distance``, ``f_att``, ``n_dot_l``, ``mirror`` (R or H), ``cos_spec``
    (R·V or N·H), ``spec``, each term), ``color`` and ``bytes``. ``str()`` of the result is
    the text ``illum explain`` prints. Computed by the render's own code, so it always matches
    the image. ``width`` and ``height`` override the scene's, as for :func:`render`.

    >>> e = explain(Scene.phong_grid(), 480, 270)
    >>> light = e["samples"][0]["terms"]["lights"][0]
    >>> round(e["color"][0], 6), round(light["n_dot_l"], 5), round(light["cos_spec"], 6)
    (0.487281, 0.80322, 0.796935)
    """
    data, text = _illum.explain(scene, x, y, width=width, height=height)
    out = Explanation(_json.loads(data))
    out.text = text
    return out


def to_rgb8(image: np.ndarray, encoding: str = "linear") -> np.ndarray:
    """8-bit RGB (uint8 H×W×3) of a linear image, as the PNG has it: ``round(255 · clamp(I,
    0, 1))`` per channel, after the sRGB transfer function for ``encoding="srgb"``.

    >>> to_rgb8(np.array([[[0.5, 1.7, -0.2]]], np.float32)).tolist()
    [[[128, 255, 0]]]
    """
    a = np.asarray(image, dtype=np.float32)
    if a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"image has shape {a.shape}: expected H×W×3")
    return _illum.to_rgb8(a, encoding)


def to_png(image: np.ndarray, encoding: Optional[str] = None) -> bytes:
    """The PNG of an image, as ``illum render`` writes it (fast compression, an sRGB chunk for
    ``srgb``). A float image is encoded with ``encoding`` (default: the :class:`Image`'s own,
    else linear); a uint8 one is taken as already 8-bit."""
    a = np.asarray(image)
    if encoding is None:
        encoding = getattr(image, "encoding", "linear")
    if a.dtype != np.uint8:
        a = to_rgb8(a, encoding)
    return _illum.encode_png(np.ascontiguousarray(a), encoding)


_Array = Union[float, Sequence[Any], np.ndarray]


def _vectors(name: str, a: Any) -> np.ndarray:
    out = np.asarray(a, dtype=np.float32)
    if out.ndim == 0 or out.shape[-1] != 3:
        raise ValueError(f"{name} has shape {out.shape}: expected …×3 (vectors)")
    return out


def _intensity(name: str, a: Any) -> list:
    c = np.asarray(a, dtype=np.float32)
    if c.ndim == 0:
        return [float(c)] * 3
    if c.shape == (3,):
        return [float(x) for x in c]
    raise ValueError(
        f"{name} has shape {c.shape}: expected a number or [r, g, b] (one light, one value)"
    )


def _attenuation(a: Any) -> Tuple[str, float, float, float]:
    if a is None or (isinstance(a, str) and a == "none"):
        return ("none", 0.0, 0.0, 0.0)
    if isinstance(a, Mapping):
        keys = set(a)
        if keys == {"d0"}:
            return ("d0", float(a["d0"]), 0.0, 0.0)
        if keys in ({"kc", "kl", "kq"}, {"kc", "kl", "kq", "clamp"}):
            kind = "clamped" if a.get("clamp", True) else "opengl"
            return (kind, float(a["kc"]), float(a["kl"]), float(a["kq"]))
    raise ValueError(
        f"attenuation = {a!r}: expected None or 'none', {{'d0': D0}} for 1/(d + d0), "
        "{'kc': KC, 'kl': KL, 'kq': KQ} for min(1, 1/(kc + kl d + kq d²)), "
        "or with 'clamp': False for OpenGL's"
    )


def shade(
    N: _Array,
    L: _Array,
    V: _Array,
    *,
    model: str = "phong",
    n: _Array = 1.0,
    k_a: _Array = 0.0,
    k_d: _Array = 0.0,
    k_s: _Array = 0.0,
    O_d: _Array = 1.0,
    O_s: _Array = 1.0,
    I_a: _Array = 1.0,
    I_p: _Array = 1.0,
    d: _Array = 1.0,
    attenuation: Any = None,
    threads: Optional[int] = None,
) -> np.ndarray:
    """The lecture's lighting equation at every point of NumPy arrays, in its own symbols.

    ``I = k_a I_a O_d + f_att I_p (k_d O_d max(N·L, 0) + k_s O_s S)``, with ``S`` the
    specular factor of ``model``: ``max(R·V, 0)^n`` (``"phong"``, R = 2N(N·L) − L) or
    ``max(N·H, 0)^n`` (``"blinn-phong"``, H = (L + V)/|L + V|), 0 where N·L ≤ 0;
    ``"lambert"`` has no specular term, ``"ambient"`` no diffuse one either; ``"gl"`` is
    OpenGL's Blinn-Phong.

    * ``N``, ``L``, ``V``: unit vectors, arrays of shape …×3 (``L`` is normalised; ``N`` and
      ``V`` are used as given), broadcast against each other like NumPy;
    * ``n``, ``k_a``, ``k_d``, ``k_s``, ``d``: a number, or an array broadcast against the
      points (the shape of ``N`` without its last axis), so ``n=np.array([1, 10, 100])[:,
      None]`` gives one row of curves per exponent;
    * ``O_d``, ``O_s``: the object's diffuse and specular colours: a number (grey), ``[r, g,
      b]``, or an array of the points' shape × 3;
    * ``I_a``, ``I_p``: the ambient and the light's intensity, a number or ``[r, g, b]``;
    * ``d`` and ``attenuation``: the distance to the light and ``f_att``: None (1), ``{"d0":
      D0}`` for ``1/(d + d0)``, ``{"kc": .., "kl": .., "kq": ..}`` for ``min(1, 1/(kc + kl d
      + kq d²))`` (``"clamp": False`` for OpenGL's, unclamped).

    Returns a float32 array of the points' shape × 3 (RGB), not clamped. Computed by the
    renderer's batched kernel (``illum_shading::shade_batch``, eight points at a time),
    with ``threads`` worker threads (None: every core) and the GIL released.

    >>> N = [0, 0, 1]
    >>> L = [np.sin(np.radians(60)), 0, np.cos(np.radians(60))]
    >>> float(shade(N, L, N, model="lambert", k_d=1)[0])   # cos 60° = N·L = 0.5
    0.5
    """
    return _shade(N, L, V, model, n, k_a, k_d, k_s, O_d, O_s, I_a, I_p, d, attenuation,
                  threads, "batch")


def _shade(N, L, V, model, n, k_a, k_d, k_s, O_d, O_s, I_a, I_p, d, attenuation, threads,
           path):
    """:func:`shade` by the kernel (``path="batch"``) or by ``illum_shading::shade`` point by
    point (``"scalar"``: the library's one-point path, for comparison)."""
    N, L, V = _vectors("N", N), _vectors("L", L), _vectors("V", V)
    numbers = {k: np.asarray(x, dtype=np.float32)
               for k, x in (("n", n), ("k_a", k_a), ("k_d", k_d), ("k_s", k_s), ("d", d))}
    colors = {}
    for k, x in (("O_d", O_d), ("O_s", O_s)):
        c = np.asarray(x, dtype=np.float32)
        if c.ndim == 0:
            c = np.full(3, c, dtype=np.float32)
        elif c.shape[-1] != 3:
            raise ValueError(f"{k} has shape {c.shape}: expected a number, [r, g, b] or …×3")
        colors[k] = c
    shapes = [N.shape[:-1], L.shape[:-1], V.shape[:-1]]
    shapes += [a.shape for a in numbers.values()]
    shapes += [c.shape[:-1] for c in colors.values() if c.ndim > 1]
    try:
        shape = np.broadcast_shapes(*shapes)
    except ValueError:
        raise ValueError(
            "the shapes of N, L, V (without their last axis), the coefficients and the colours "
            f"do not broadcast: {', '.join(str(s) for s in shapes)}"
        ) from None
    full = shape + (3,)
    N, L, V = (np.broadcast_to(a, full) for a in (N, L, V))
    numbers = {k: a if a.ndim == 0 else np.broadcast_to(a, shape) for k, a in numbers.items()}
    colors = {k: c if c.ndim == 1 else np.broadcast_to(c, full) for k, c in colors.items()}
    return _illum.shade_arrays(
        N, L, V,
        numbers["k_a"], numbers["k_d"], numbers["k_s"], numbers["n"],
        colors["O_d"], colors["O_s"],
        _intensity("I_a", I_a), _intensity("I_p", I_p),
        numbers["d"], model, _attenuation(attenuation), threads, path,
    )


from . import gl  # noqa: E402  (a submodule, after the names it uses)

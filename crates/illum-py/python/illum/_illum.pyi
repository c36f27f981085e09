"""Type stubs of the native module ``illum._illum`` (built from ``crates/illum-py/src``).

The public names are re-exported by ``illum``; see its docstrings. The functions here take the
arguments already broadcast and converted by the Python layer.
"""

from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "SceneError", "GlError", "Scene", "Mesh", "KeptHits", "FilmBuffer", "render", "explain",
    "to_rgb8", "encode_png", "pass_names", "render_timed", "shade_arrays", "gl_shade_json",
    "__version__",
]

class SceneError(ValueError):
    """A scene that cannot be used. ``str(e)`` is the CLI's headline, ``file:line:col:
    message`` (or ``--set KEY=VALUE: message``)."""

    file: Optional[str]
    """The scene's name, as in the message (None for a ``set``)."""
    line: Optional[int]
    """1-based line (None for a ``set``)."""
    column: Optional[int]
    """1-based column, in characters (None for a ``set``)."""
    message: str
    """What is wrong and what was expected: the message after the location."""
    report: str
    """The CLI's whole report, with the pointer into the file."""

class GlError(ValueError):
    """GL state ``illum.gl.shade`` refuses, with ``illum shade``'s message."""

@final
class Mesh:
    """A triangle mesh from arrays: ``positions`` V×3, ``faces`` F×3 indices (counter-clockwise
    is the front), ``normals`` None (computed, angle-weighted) or V×3."""

    def __new__(
        cls,
        positions: npt.ArrayLike,
        faces: npt.ArrayLike,
        normals: Optional[npt.ArrayLike] = None,
    ) -> "Mesh": ...
    def __len__(self) -> int:
        """The number of triangles."""

@final
class Scene:
    """A scene file's text and the checked scene made from it, plus meshes added from arrays."""

    @staticmethod
    def load(path: Union[str, "PathLike[str]"]) -> "Scene":
        """Read and check a scene file (TOML)."""
    @staticmethod
    def from_toml(
        text: str, name: str = "<string>", base: Optional[Union[str, "PathLike[str]"]] = None
    ) -> "Scene":
        """Check a scene from TOML text; ``name`` names it in messages, ``base`` is the folder
        mesh paths are relative to."""
    @staticmethod
    def phong_grid() -> "Scene":
        """The built-in scene: the lecture's Phong figure (``illum render`` with no
        arguments)."""
    def set(self, key: str, value: Any = None) -> None:
        """Set the value at dotted key ``key`` with the checks and messages of ``--set``
        (``set("KEY=VALUE")`` as on the command line)."""
    def _shaded(self, sets: Sequence[Tuple[str, Any]]) -> "Scene":
        """A new scene: this one with every ``(key, value)`` of ``sets`` set in order, its
        meshes taken from those already built."""
    def add(self, mesh: Mesh, material: Optional[str] = None) -> None:
        """Add a mesh from arrays as an object of material ``material``."""
    def to_toml(self) -> str:
        """The scene file's text with every ``set`` applied."""
    def copy(self) -> "Scene":
        """An independent copy."""
    def __copy__(self) -> "Scene": ...
    def __deepcopy__(self, memo: Any) -> "Scene": ...
    def _controls(self) -> Dict[str, Any]:
        """The shading, lights and materials in scene-file words, for the lab's controls."""
    @property
    def name(self) -> str:
        """The scene's name in messages."""
    @property
    def width(self) -> int:
        """``image.width``."""
    @property
    def height(self) -> int:
        """``image.height``."""
    @property
    def samples(self) -> int:
        """``image.samples``."""
    @property
    def encoding(self) -> str:
        """``image.encoding``: "linear" or "srgb"."""
    @property
    def materials(self) -> List[str]:
        """The names of the scene's materials, in index order."""

@final
class KeptHits:
    """What every camera sample of a scene hits (``illum::render::KeptHits``)."""

    def __new__(cls, scene: Scene, *, threads: Optional[int] = None) -> "KeptHits": ...
    def fits(self, scene: Scene) -> bool: ...
    def shade(self, scene: Scene) -> np.ndarray: ...
    def __len__(self) -> int: ...

@final
class FilmBuffer:
    """The memory of a rendered film, the base object of the arrays that view it."""

def render(
    scene: Scene,
    width: Optional[int] = None,
    height: Optional[int] = None,
    samples: Optional[int] = None,
    backend: Optional[str] = None,
    passes: Sequence[str] = ...,
    threads: Optional[int] = None,
) -> Union[np.ndarray, Tuple[np.ndarray, Dict[str, np.ndarray]]]:
    """The film (H×W×3 float32, a view of the renderer's memory), or the beauty and the
    passes."""

def explain(
    scene: Scene, x: int, y: int, width: Optional[int] = None, height: Optional[int] = None
) -> Tuple[str, str]:
    """``illum explain --json``'s object as JSON text, and the text ``illum explain``
    prints."""

def to_rgb8(image: np.ndarray, encoding: str) -> np.ndarray:
    """8-bit RGB of a float32 H×W×3 image."""

def encode_png(rgb: np.ndarray, encoding: str) -> bytes:
    """The PNG of uint8 H×W×3 RGB, as ``illum render`` writes it."""

def pass_names() -> List[str]:
    """Every pass, in order."""

def shade_arrays(
    n: np.ndarray,
    l: np.ndarray,
    v: np.ndarray,
    k_a: np.ndarray,
    k_d: np.ndarray,
    k_s: np.ndarray,
    exponent: np.ndarray,
    o_d: np.ndarray,
    o_s: np.ndarray,
    i_a: Sequence[float],
    i_p: Sequence[float],
    d: np.ndarray,
    model: str,
    attenuation: Tuple[str, float, float, float],
    threads: Optional[int] = None,
    path: str = "batch",
) -> np.ndarray:
    """The lecture's equation at every point (arguments broadcast by ``illum.shade``)."""

def gl_shade_json(text: str) -> str:
    """``illum shade``'s output JSON for its input JSON."""

def render_timed(
    scene: Scene,
    width: Optional[int] = None,
    height: Optional[int] = None,
    threads: Optional[int] = None,
) -> Tuple[np.ndarray, float, float]:
    """``render`` timed inside: the film, the seconds of the library's render and of the
    hand-over to NumPy (for ``tools/bench/python_bench.py``)."""

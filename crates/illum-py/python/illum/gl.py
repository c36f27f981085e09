"""OpenGL 1.x fixed-function lighting, case by case: ``illum shade`` from Python.

A *case* is a GL lighting state in eye space — ``light_model``, ``material`` (and
``back_material``), up to eight ``lights``, ``fog`` — and the ``vertices`` to light with it, in
the JSON vocabulary of ``illum shade`` (the README's "Check your port against illum"). Every
key but ``vertices`` (and a vertex's ``position``) may be left out and takes GL's default.

>>> out = shade({"lights": [{}], "vertices": [{"position": [0, 0, -5]}]})
>>> [round(c, 6) for c in out["vertices"][0]["lit"]]   # 0.2·0.2 + 0.8·1 = 0.84
[0.84, 0.84, 0.84, 1.0]
"""

from __future__ import annotations

import json
from typing import Any, Dict, Mapping, Union

from . import _illum

__all__ = ["shade"]


def shade(state: Union[Mapping[str, Any], str]) -> Dict[str, Any]:
    """Light every vertex of GL state ``state``, as ``illum shade`` does.

    ``state`` is one case (a dict, or its JSON text) or ``{"cases": [...]}``. The result has
    the same form: for one case ``{"name": ..., "vertices": [{"lit": [r, g, b, a], "color":
    [r, g, b, a]}, ...]}``, else ``{"cases": [...]}`` of those. ``lit`` is the lit colour
    after the per-vertex clamp (what GL's feedback mode returns), ``color`` the final colour
    after the colour sum and fog.

    State GL refuses raises :class:`illum.GlError` with ``illum shade``'s message, e.g.
    ``case 0: material.shininess = 200 is outside [0, 128] (GL_INVALID_VALUE)``.
    """
    text = state if isinstance(state, str) else json.dumps(state)
    out = json.loads(_illum.gl_shade_json(text))
    # The text was read as GL state, so it is JSON.
    given = json.loads(text) if isinstance(state, str) else state
    return out if "cases" in given else out["cases"][0]

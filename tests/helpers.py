"""Helpers the tests share (tests import these, never each other or conftest)."""
from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "scenes"


def unchecked_rig(views, refs, zero_parallax, spacing, viewing_angle, view_size):
    """A Rig made without its limits (hrtgl/rig.py), e.g. views smaller than MIN_VIEW_SIDE,
    for a unit test of one stage at a size that can be followed by hand; the Renderer and
    resolve_rig never see such a rig."""
    from hrtgl.rig import Rig
    rig = object.__new__(Rig)
    for key, value in dict(views=views, refs=refs, zero_parallax=zero_parallax, spacing=spacing,
                           viewing_angle=viewing_angle, view_size=tuple(view_size)).items():
        object.__setattr__(rig, key, value)
    return rig

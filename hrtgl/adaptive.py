"""Adaptive reference count ("model no more than a scene needs"): the fewest references
whose HRT views meet a PSNR target against ECVIR on one calibration frame."""
from __future__ import annotations

from dataclasses import dataclass, field

from .errors import HrtglError

DEFAULT_MAX_REFS = 16


@dataclass(frozen=True)
class RefChoice:
    refs: int                 # the reference count chosen
    psnr: float               # its mean PSNR (dB) against ECVIR on the calibration frame
    met: bool                 # whether it meets the target (else: the best one tried)
    target: float
    frame: int
    tried: tuple = field(default=())   # ((refs, mean dB, worst-view dB), ...) in the order tried

    def describe(self) -> str:
        tried = ", ".join(f"{m}: {p:.2f}" for m, p, _ in self.tried)
        verdict = (f"{self.psnr:.2f} dB >= target {self.target:g} dB" if self.met else
                   f"target {self.target:g} dB not met by 1..{self.tried[-1][0]} references; "
                   f"using the best, {self.psnr:.2f} dB")
        return f"refs auto: {self.refs} reference{'s' if self.refs != 1 else ''} ({verdict}, frame {self.frame}; " \
               f"mean PSNR by count: {tried})"

    def as_dict(self) -> dict:
        return {"refs": self.refs, "psnr": self.psnr, "met": self.met, "target": self.target, "frame": self.frame,
                "tried": [list(t) for t in self.tried]}


def choose_refs(scene, display, target_psnr: float, *, frame: int = 0, fill: str = "linear", ctx=None,
                max_refs: int | None = None, **rig_overrides) -> RefChoice:
    """Try M = 1, 2, ... (up to ``max_refs``, default min(views, 16)) and return the first
    whose HRT views have a mean PSNR >= ``target_psnr`` against ECVIR's, or the best tried.
    ``rig_overrides`` as for the Renderer (``refs`` is ignored)."""
    from .metrics import psnr_per_view
    from .renderer import Renderer
    if not 0.0 < target_psnr <= 100.0:
        raise HrtglError(f"--target-psnr {target_psnr:g}: must be in (0, 100] dB")
    overrides = {k: v for k, v in rig_overrides.items() if k != "refs"}
    with Renderer(scene, display, fill=fill, ctx=ctx, refs=1, **overrides) as r:
        cap = min(r.rig.views, max_refs or DEFAULT_MAX_REFS)
        truth = r.views(frame, method="ecvir")
        tried = []
        for m in range(1, cap + 1):
            try:
                r.set_rig(refs=m)
            except HrtglError:
                break        # e.g. the key layout has no depth bits left for more references
            p = psnr_per_view(r.views(frame, method="hrt"), truth)
            tried.append((m, float(p.mean()), float(p.min())))
            if p.mean() >= target_psnr:
                return RefChoice(m, float(p.mean()), True, target_psnr, frame, tuple(tried))
    best = max(tried, key=lambda t: t[1])
    return RefChoice(best[0], best[1], False, target_psnr, frame, tuple(tried))

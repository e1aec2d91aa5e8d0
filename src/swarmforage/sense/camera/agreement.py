"""How well one camera's blobs agree with another's (the fast camera against the oracle).

Blobs are matched per view and per ``source`` (the object contributing most pixels); when a
source gives several blobs in one view (an object split by an occluder, a thin bar broken
into pieces), they are paired greedily by nearest position. A reference blob *agrees* when
it is matched, its position is within ``pixel_tol`` pixels (Euclidean) and its size within
``size_tol`` (relative).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .spec import BlobObservation


@dataclass
class Agreement:
    """Counts over all reference blobs (and the candidate's unmatched extras)."""

    reference: int = 0
    matched: int = 0
    position_ok: int = 0
    size_ok: int = 0
    agree: int = 0
    colour_ok: int = 0
    orientation_ok: int = 0
    extra: int = 0
    misses: list = field(default_factory=list)

    def rate(self, what: str) -> float:
        return getattr(self, what) / self.reference if self.reference else 1.0

    def summary(self) -> str:
        return (f"reference blobs {self.reference}: matched {self.rate('matched'):.2%}, "
                f"position<=1px {self.rate('position_ok'):.2%}, "
                f"size<=20% {self.rate('size_ok'):.2%}, all three {self.rate('agree'):.2%}, "
                f"colour {self.rate('colour_ok'):.2%}, "
                f"orientation (zero/non-zero) {self.rate('orientation_ok'):.2%}; "
                f"unmatched extra blobs {self.extra}")

    def counts(self) -> str:
        return (f"{self.matched}/{self.reference} matched, {self.agree}/{self.reference} "
                f"within 1 px and 20 %")


def compare(reference: BlobObservation, candidate: BlobObservation, res: int,
            pixel_tol: float = 1.0, size_tol: float = 0.2,
            select=None) -> Agreement:
    """Match ``candidate``'s blobs to ``reference``'s; see the module doc.

    ``select(b, n, k) -> bool`` restricts which reference blobs are counted (e.g. one
    category); unmatched candidate blobs (``extra``) are only counted without it.
    """
    out = Agreement()
    batch, robots, _ = reference.valid.shape
    for b in range(batch):
        for n in range(robots):
            ref = np.nonzero(reference.valid[b, n])[0]
            can = list(np.nonzero(candidate.valid[b, n])[0])
            for k in ref:
                if select is not None and not select(b, n, k):
                    continue
                out.reference += 1
                same = [c for c in can if candidate.source[b, n, c] == reference.source[b, n, k]]
                if not same:
                    out.misses.append((b, n, int(k), "unmatched"))
                    continue
                dist = [np.hypot(candidate.x[b, n, c] - reference.x[b, n, k],
                                 candidate.y[b, n, c] - reference.y[b, n, k]) * res for c in same]
                c = same[int(np.argmin(dist))]
                can.remove(c)
                out.matched += 1
                pos_ok = min(dist) <= pixel_tol
                rs, cs = reference.size[b, n, k], candidate.size[b, n, c]
                size_ok = abs(cs - rs) <= size_tol * rs
                out.position_ok += pos_ok
                out.size_ok += size_ok
                out.agree += pos_ok and size_ok
                out.colour_ok += candidate.colour[b, n, c] == reference.colour[b, n, k]
                out.orientation_ok += ((candidate.orientation[b, n, c] != 0)
                                       == (reference.orientation[b, n, k] != 0))
                if not (pos_ok and size_ok):
                    out.misses.append((b, n, int(k), f"dpos {min(dist):.2f}px size {rs * res * res:.0f}"
                                                     f"->{cs * res * res:.0f}"))
            if select is None:
                out.extra += len(can)
    return out

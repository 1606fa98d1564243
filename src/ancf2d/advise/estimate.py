"""What a refinement sequence says about its own error (``ancf2d advise``).

For a sequence u_0, ..., u_K (refinement ratio r) :func:`analyse_sequence` estimates the error
of every level: "converged" at the solver's noise floor, Richardson extrapolation where the
observed order is sane, stable and in the family's band, an upper bound where the differences
shrink fast enough, otherwise a comparison with the finest level (not trusted). The rules and
their reasons are in the package docstring (:mod:`ancf2d.advise`, "Error estimate of each
level"). :func:`relative_distance` is the error measure every estimate uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # numpy is imported where used, so that the command line starts at once
    import numpy as np

__all__ = ["MIN_LEVELS", "NOISE", "SequenceEstimate", "TIME_BAND", "analyse_sequence",
           "relative_distance"]

#: observed order bands of the time sequences (per halving of dt; per decade of rtol)
TIME_BAND = {"generalized-alpha": (1.0, 2.5), "central-difference": (1.0, 2.5),
             "rk45": (0.6, 1.6)}
SANE_ORDER = (0.5, 8.0)
ORDER_STABILITY = 0.3
MONOTONE_COSINE = 0.5
MIN_LEVELS = 4
#: relative size of differences at the solver's noise floor, by analysis type
NOISE = {"static": 1e-8, "relaxation": 1e-8, "dynamic": 1e-6}


def _size(u) -> float:
    """Largest displacement magnitude of a (samples, 2) array."""
    import numpy as np

    u = np.asarray(u, float).reshape(-1, 2)
    return float(np.max(np.hypot(u[:, 0], u[:, 1]), initial=0.0))


def relative_distance(u, reference) -> float:
    """The error measure: max over samples of |u - ref| over max over samples of |ref|."""
    import numpy as np

    scale = _size(reference)
    if scale == 0.0:
        return math.inf
    return _size(np.asarray(u, float) - np.asarray(reference, float)) / scale


def _cosine(a, b) -> float:
    import numpy as np

    a, b = np.ravel(a), np.ravel(b)
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    return float(a @ b) / (na * nb) if na > 0 and nb > 0 else 0.0


def _triple_order(u0, u1, u2, ratio):
    """Observed order of three levels (None where undefined) and the cosine of the steps."""
    import numpy as np

    d1, d2 = np.asarray(u1) - np.asarray(u0), np.asarray(u2) - np.asarray(u1)
    a, b = _size(d1), _size(d2)
    if a == 0.0 or b == 0.0:
        return None, _cosine(d1, d2)
    return math.log(a / b) / math.log(ratio), _cosine(d1, d2)


@dataclass
class SequenceEstimate:
    """What a refinement sequence says about its own error.

    Attributes
    ----------
    method : str
        ``"richardson"``, ``"converged"`` (differences at the noise floor), ``"finest"``
        (compared with the finest level: not trusted) or ``"none"`` (a single level).
    errors : list
        Estimated relative error of every level (``None`` where there is none).
    limit : ndarray or None
        The extrapolated (or finest) value.
    order : float or None
        Observed order of the finest triple.
    orders : list
        Observed order of every triple ending at each level (``None`` for the first two).
    trusted : bool
        Whether the estimates pass every check (see the package docstring).
    reasons : list of str
        Why not, or notes.
    """

    method: str
    errors: list
    limit: np.ndarray | None
    order: float | None
    orders: list
    trusted: bool
    reasons: list = field(default_factory=list)


def analyse_sequence(values, ratio=2.0, band=(1.0, 4.5), noise=1e-8):
    """Estimate the error of every level of a refinement sequence.

    Parameters
    ----------
    values : sequence of array_like
        u_0 ... u_K, each (samples, 2) (statics: one sample), coarse to fine.
    ratio : float
        Refinement ratio between levels (2 for h or dt halving, 10 for rtol / 10).
    band : (float, float)
        The family's order band for trust.
    noise : float
        Relative size of differences below which the sequence counts as converged.

    Returns
    -------
    SequenceEstimate
    """
    import numpy as np

    values = [np.asarray(v, float).reshape(-1, 2) for v in values]
    count = len(values)
    if count == 0:
        return SequenceEstimate("none", [], None, None, [], False, ["no level"])
    last = values[-1]
    scale = _size(last)
    orders = [None] * min(count, 2)
    cosines = [None] * min(count, 2)
    for k in range(2, count):
        p, cos = _triple_order(values[k - 2], values[k - 1], values[k], ratio)
        orders.append(p)
        cosines.append(cos)
    if count == 1 or scale == 0.0:
        reason = "one level: no estimate" if count == 1 else "the probe does not move"
        return SequenceEstimate("none", [None] * count, last, None, orders, False, [reason])
    diffs = [_size(values[k] - values[k - 1]) for k in range(1, count)]
    if count >= 3 and max(diffs[-2:]) <= noise * scale:
        errors = [relative_distance(v, last) + noise for v in values]
        return SequenceEstimate("converged", errors, last, orders[-1], orders, True,
                                [f"converged to the solver's precision ({noise:.0e})"])
    if count == 2:
        errors = [relative_distance(values[0], last), None]
        return SequenceEstimate("finest", errors, last, None, orders, False,
                                ["two levels: compared with the finest"])
    p, cos = orders[-1], cosines[-1]
    reasons = []
    accepted = True
    if p is None or not SANE_ORDER[0] <= p <= SANE_ORDER[1]:
        accepted = False
        shown = "undefined" if p is None else f"{p:.2f}"
        reasons.append(f"order {shown} outside {SANE_ORDER[0]:g}..{SANE_ORDER[1]:g} "
                       "(pre-asymptotic, locking, or a singular point such as a point "
                       "support: no converged value)")
    elif cos <= MONOTONE_COSINE:
        accepted = False
        reasons.append(f"not monotone (steps turn: cosine {cos:.2f})")
    if accepted:
        step = values[-1] - values[-2]
        limit = values[-1] + step / (ratio**p - 1.0)
        # below the finest level, add the finest level's estimate: the uncertainty of u_inf
        claim = relative_distance(values[-1], limit)
        errors = [relative_distance(v, limit) + claim for v in values[:-1]] + [claim]
        trusted = True
        if count < MIN_LEVELS:
            trusted = False
            reasons.append(f"{count} levels: the order's stability needs {MIN_LEVELS}")
        else:
            previous = orders[-2]
            if previous is None or not SANE_ORDER[0] <= previous <= SANE_ORDER[1]:
                trusted = False
                shown = "undefined" if previous is None else f"{previous:.2f}"
                reasons.append(f"order unstable: {shown} then {p:.2f}")
            elif abs(p - previous) > ORDER_STABILITY * max(p, previous):
                trusted = False
                reasons.append(f"order unstable: {previous:.2f} then {p:.2f}")
        if not band[0] <= p <= band[1]:
            trusted = False
            reasons.append(f"order {p:.2f} outside the family's band {band[0]:g}..{band[1]:g}")
        if trusted:
            return SequenceEstimate("richardson", errors, limit, p, orders, True, reasons)
    # A bound instead of an extrapolation: the last two triples both shrink at least at the
    # band's lowest order, so the tail beyond the finest level is at most |d_K| / (r^p_lo - 1).
    fast = [q is not None and q >= band[0] for q in orders[-2:]]
    if count >= MIN_LEVELS and all(fast):
        tail = diffs[-1] / (ratio ** band[0] - 1.0) / scale
        errors = [relative_distance(v, last) + tail for v in values]
        return SequenceEstimate("bounded", errors, last, p, orders, True, reasons + [
            f"bounded: the last differences shrink at order >= {band[0]:g}; estimate = "
            f"distance to the finest + |d_K|/(r^{band[0]:g} - 1)"])
    if accepted:
        return SequenceEstimate("richardson", errors, limit, p, orders, False, reasons)
    errors = [relative_distance(v, last) for v in values[:-1]] + [None]
    return SequenceEstimate("finest", errors, last, p, orders, False,
                            reasons + ["compared with the finest level: not trusted"])


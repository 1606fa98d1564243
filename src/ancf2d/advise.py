"""Model advice: the cheapest element family, mesh and time step that meet an accuracy target.

``ancf2d advise SCENE.toml --tol REL [--probe NAME] [--json] [--write OUT.toml] [--chart PNG]
[--max-dofs N] [--max-time S] [--elements LIST] [--set KEY=VALUE ...]``

Given a scene and a relative accuracy target for one probe, this module solves the scene with
several element families on refined meshes (and, for dynamics, refined time steps), estimates
the discretisation error of every model from the sequence itself, and returns the cheapest
model whose *trusted* estimated error is at most ``--tol``, with the estimate and its solver
time. The command line wires :func:`add_arguments` and :func:`run_advise`; :func:`advise` is
the Python entry point.

Error measure
-------------
Relative to the converged solution of the scene's own body model (plane stress for a
``rectangle``, the beam for a ``line``): statics ``|u - u_ref| / |u_ref|`` of the probe
displacement u = [ux, uy]; dynamics ``max_t |u(t) - u_ref(t)| / max_t |u_ref(t)|`` over the
output samples (``analysis.output_dt``; every run has the same sample times). The default probe
is the scene's first one.

Candidates
----------
* A ``rectangle`` scene: 2432, 2412 (quadrilaterals), 2332, 2312 (each quad split in two
  triangles), and **1222** when the strip is a slender beam, by this rule (the *strip rule*):

  - length / height >= 5 (``SLENDERNESS``);
  - every support is on the ``left`` or ``right`` end section or at a point of the centroid line
    y = H/2; ``clamp`` and ``pin`` on an end section (both hold every point of it) become a beam
    ``clamp`` at that end, ``y`` on an end section a beam ``y`` there; ``x`` on an end section
    (which also holds the section's rotation) has no beam equivalent and disqualifies;
    a point support (x, H/2) becomes the same fix at the axis point (x, 0);
  - every point force is on the centroid line, mapped to (x, 0), or at a corner of an end
    section; the corner forces of one end are summed to that end's axis point, provided their
    moment about it, sum of -(y - H/2) f_x, vanishes (the beam takes no point moments here);
  - tractions only on ``left`` / ``right``: the beam end traction has the same resultant
    (t b h); gravity as is;
  - every probe (x, y) becomes the beam probe (x, y - H/2): the section offset, carried by the
    section's normal.

  A strip that breaks a condition keeps the four plane families; the reason is reported.
* A ``line`` scene: 1222 only (the plane strip is a different body: the inverse mapping is not
  attempted).
* A ``file`` mesh is unsupported (:class:`~ancf2d.errors.InputError`): advise refines structured
  meshes and does not refine files.

Refinement
----------
* Plane families: meshes refined by two in **both** directions from a base mesh, so the
  sequence is self-similar and Richardson extrapolation applies: (nx0 2^k, ny0 2^k) with
  nx0 = the power of two >= L / (A H) (ny0 likewise for tall bodies), A the largest element
  aspect ratio at the base, ``BASE_ASPECT``: 8 for 2432 / 2332 (slopes: they bend without
  locking on long cells), 2 for 2412 / 2312. Refining along x only (ny = 1) would converge to
  the one-layer limit, which differs from plane stress near a clamp (about 3e-4 for the small
  cantilever) and so looks converged while it is not.
* 1222: n = 2 2^k elements.
* Dynamics: space and time are refined **separately**. First the time step on the candidate's
  base mesh: generalized-alpha and central difference halve ``dt`` (generalized-alpha starts
  from up to 8 dt, at most ``output_dt``; central difference from dt, its stability limit);
  rk45 divides ``rtol`` (and ``atol`` with it) by ten, from 100 rtol (at most 1e-3). The
  coarsest step whose trusted time error is at most ``TIME_SHARE`` tol (a tenth) is kept.
  Then the meshes are refined at that step. The estimate of a model is the sum
  e_space(mesh) + e_time(step). Why separately: refining both together halves dt with every
  mesh although the probe's time error is usually far below its space error (each level would
  cost 8 times the last instead of 4), and a joint sequence mixes two orders, which a
  three-level Richardson estimate cannot separate. The assumption is that the probe's time
  error depends little on the mesh (the probe follows the low modes). It is checked: the chosen
  model is rerun at the next finer step, and the time error measured on its own mesh replaces
  the base mesh's (the choice is repeated if it no longer qualifies). Two safeguards: when a
  finer mesh fails at the kept step (Newton), or the meshes stop converging at the size of the
  time error (finer meshes add stiff modes the step does not resolve), the mesh sequence is
  restarted at the next, more accurate step of the time sequence (``MAX_RESTARTS``). The base
  mesh's time error is conservative on finer meshes in the cases studied (locked coarse meshes
  ring at higher frequencies), which is why the share is small.

Error estimate of each level
----------------------------
For a sequence u_0, ..., u_K (refinement ratio r: 2 for meshes and dt, 10 for rtol) with
differences d_k = u_k - u_{k-1} (norm: the error measure's, max over samples), the observed
order of a triple is p = log_r(|d_{k-1}| / |d_k|), p that of the finest. In order:

* **converged**: the last two differences are at the solver's noise floor (``NOISE``: 1e-8
  statics, 1e-6 dynamics, relative): estimate = distance to the finest level + the floor.
* **richardson**: accepted when p lies in a sane range (0.5 ... 8, ``SANE_ORDER``) and the
  sequence is monotone (successive differences point the same way: cosine > 0.5);
  u_inf = u_K + d_K / (r^p - 1); the estimate of the finest level is |u_K - u_inf| / |u_inf|
  and that of a coarser level i is |u_i - u_inf| / |u_inf| plus the finest level's estimate
  (the uncertainty of u_inf itself).
  *Trusted* only with at least four levels (``MIN_LEVELS``), the order of the finest triple
  agreeing with the one before (|p - p'| <= 0.3 max(p, p'), ``ORDER_STABILITY``: one triple
  can be pre-asymptotic) and p in the family's band (``ORDER_BAND``: 1 ... 4.5 for 2432, 2332,
  1222; 1 ... 2.5 for 2412, 2312; time ``TIME_BAND``: 1 ... 2.5 per halving for
  generalized-alpha and central difference, 0.6 ... 1.6 per decade of rtol for rk45). The lower
  bound 1 lets the clamp's corner singularity through (its asymptotic order is
  2 lambda_1 = 1.52 for 2432) but not the slow apparent orders of a locking element or of a
  singular point.
* **bounded**: where Richardson is not trusted but the last two triples both shrink at least
  at the band's lowest order p_lo (superconvergent or non-monotone sequences): estimate =
  |u_i - u_K| / |u_K| + |d_K| / (r^p_lo - 1) / |u_K|, an upper bound if the differences keep
  shrinking that fast. Trusted.
* otherwise **finest**: the levels are compared with the finest one (none for the finest) and
  the estimate is **not trusted**.

The finest level of a plane family is never eligible itself (its estimate rests on the order
staying as observed, which nothing checks): a model is certified by a finer one. Observed
orders in plane elasticity fall with refinement toward the corner singularities' order, so
the finest level's estimate can be low by up to 2x, while the levels below it are within a few
per cent.

Locking honesty
---------------
2412 and 2312 in bending converge from a locked, far too stiff state. On the way their
apparent order first is negative (the differences grow), then small and changing, then it
settles near 2: the range, stability and band checks reject those triples, so a locked
sequence is not extrapolated (on 2412 cells as long as 2432's, aspect 5: orders -0.74, 0.42,
1.35: "order unstable"; 2312: -0.57, 0.60: "outside the band"). A sequence that converges
steadily to a *wrong* limit at a plausible order cannot be caught from itself, so the families
are also **compared with each other**. The claimed error of a family is the estimate of its
finest level (space plus time). A family is *confirmed* when another trusted family whose
claim is at most max(tol, its own claim) has an extrapolated limit within the sum of the two
claims; only confirmed levels are eligible (unless a single plane family is considered). The
reference is the confirmed family with the smallest claim, and a trusted family whose limit
differs from the reference's by more than the two claims together is not trusted ("limit
disagrees": its estimates would be wrong by more than they claim). A steadily converging but
locked or singular family therefore needs an independent family to agree before it is chosen.

1222 is a different model (a shear-rigid beam, no Poisson effect at a clamp): its own sequence
converges to the beam's limit, not to the plane solution. Its levels are therefore measured
against the confirmed reference's extrapolated limit: estimate = |u_i - u_ref| / |u_ref| + the
reference's claim. That includes the model error, so the beam is chosen only where the model
error is below the tolerance; without a confirmed plane reference it cannot be chosen.

Singular points: a point support that carries load (a pendulum's pin) or a point load makes the
plane-stress displacement singular (logarithmic); the probe's displacement relative to the
support then grows without bound under refinement, slowly (orders below 1). advise reports the
plane families as not converging and does not choose them: the scene has no mesh-converged
answer at that probe.

Choice and budget
-----------------
Runs are scheduled cheapest first (predicted from the last level of the sequence). A family
stops refining when one of its levels is eligible, when its next mesh exceeds ``--max-dofs``,
when the next run would overrun ``--max-time`` (total seconds of advice), after
``MAX_LEVELS`` levels, when a run fails, when the beam's own discretisation error is below a
tenth of tol (what is left is its model error), or when its next run would cost more than the
best eligible model so far while none of its cheaper levels can still become eligible (a plane
family is not stopped so while the reference is unconfirmed and a beam is the best). The
chosen model is the eligible level with the least solver time (``stats.wall_time_s``: runs
under 0.25 s are timed twice, and eligible levels within a factor of 3 of the fastest are
re-timed, best of three); if none qualifies, the level with the smallest estimate is reported
as the best found and :func:`run_advise` returns 3.

Output
------
A table of every candidate and level (element, mesh, step, DOF, estimated error, trust, wall
time, note), the chosen model, the work-precision chart (estimated error against solver time,
PNG; ``--chart FILE`` or next to ``--write``), the chosen scene as TOML (``--write``: the
validated scene with the chosen mesh and analysis, written atomically, accepted by
``ancf2d run``), and with ``--json`` only the JSON report on stdout::

    {"tol", "probe", "chosen": {"element", "mesh", "label", "analysis", "estimated_error",
     "wall_time_s", "dofs", "trusted", "kind"} or null, "candidates": [...], "best",
     "reference", "status", "notes", "analysis", "elapsed_s"}

Every candidate lists its levels with ``estimated_error``, ``trusted``, ``eligible``,
``in_decision`` (the chosen level and every cheaper trusted one: the levels the choice rests
on), ``wall_time_s`` and the last sample's displacement. A progress bar shows on stderr when it
is a terminal (never with ``--json``).
"""

from __future__ import annotations

import copy
import json
import math
import re
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import InputError, SolverError

if TYPE_CHECKING:  # numpy is imported where used, so that the command line starts at once
    import numpy as np

__all__ = [
    "EXIT_NO_CANDIDATE",
    "SequenceEstimate",
    "add_arguments",
    "advise",
    "analyse_sequence",
    "beam_mapping",
    "dumps_toml",
    "run_advise",
]

EXIT_NO_CANDIDATE = 3

PLANE_FAMILIES = ("2432", "2332", "2412", "2312")
BEAM = "1222"
FAMILIES = (*PLANE_FAMILIES, BEAM)
#: the strip rule: a rectangle at least this slender can be a 1222 beam
SLENDERNESS = 5.0
#: largest element aspect ratio of a plane family's base mesh
BASE_ASPECT = {"2432": 8.0, "2332": 8.0, "2412": 2.0, "2312": 2.0}
BEAM_BASE_ELEMENTS = 2
#: observed order bands of the space sequences (probe displacement)
ORDER_BAND = {"2432": (1.0, 4.5), "2332": (1.0, 4.5), "2412": (1.0, 2.5), "2312": (1.0, 2.5),
              "1222": (1.0, 4.5)}
#: observed order bands of the time sequences (per halving of dt; per decade of rtol)
TIME_BAND = {"generalized-alpha": (1.0, 2.5), "central-difference": (1.0, 2.5),
             "rk45": (0.6, 1.6)}
SANE_ORDER = (0.5, 8.0)
ORDER_STABILITY = 0.3
MONOTONE_COSINE = 0.5
MIN_LEVELS = 4
MAX_LEVELS = 8
#: times a mesh sequence restarts at a shorter step after a finer mesh failed
MAX_RESTARTS = 3
TIME_SHARE = 0.1
NOISE = {"static": 1e-8, "relaxation": 1e-8, "dynamic": 1e-6}
#: re-time levels whose solver time is within this factor of the fastest eligible one
RETIME_FACTOR = 3.0
RETIME_LIMIT_S = 1.0
#: runs faster than this (elapsed) are timed twice
REPEAT_BELOW_S = 0.25
#: a beam whose own error is below this share of tol stops refining (its model error is left)
BEAM_OWN_SHARE = 0.1
DEFAULT_MAX_DOFS = 50_000
DEFAULT_MAX_TIME = 600.0


# ------------------------------------------------------------------------------------------
# Error measure and sequence analysis
# ------------------------------------------------------------------------------------------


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
        Whether the estimates pass every check (see the module docstring).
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


# ------------------------------------------------------------------------------------------
# Candidates: families, meshes, steps, the strip rule
# ------------------------------------------------------------------------------------------


def _power_of_two_at_least(x: float) -> int:
    n = 1
    while n < x - 1e-9:
        n *= 2
    return n


def _dofs(element: str, mesh: dict) -> int:
    per_node = {"2432": 6, "2332": 6, "2412": 2, "2312": 2, "1222": 4}[element]
    if "rectangle" in mesh:
        r = mesh["rectangle"]
        return per_node * (r["nx"] + 1) * (r["ny"] + 1)
    return per_node * (mesh["line"]["n"] + 1)


def beam_mapping(raw: dict):
    """The 1222 scene of a slender strip, by the strip rule (module docstring).

    Parameters
    ----------
    raw : dict
        A validated scene (``Scene.raw``) with a ``mesh.rectangle``.

    Returns
    -------
    (dict or None, str)
        The beam scene's raw data (mesh ``line`` with n = 2) and a description of the mapping,
        or ``None`` and the reason why the strip does not qualify.
    """
    rect = raw["mesh"].get("rectangle")
    if rect is None:
        return None, "not a rectangle"
    length, height = rect["length"], rect["height"]
    if length / height < SLENDERNESS:
        return None, (f"length/height = {length / height:.3g} < {SLENDERNESS:g}: "
                      "not a slender strip")
    tol = 1e-9 * max(length, height)
    mid = 0.5 * height

    def end_of(x):
        if abs(x) <= tol:
            return 0.0
        if abs(x - length) <= tol:
            return length
        return None

    supports = []
    for i, support in enumerate(raw.get("support", [])):
        fix = support["fix"]
        if "on" in support:
            if support["on"] not in ("left", "right"):
                return None, f"support.{i} on {support['on']!r} is not an end section"
            if fix == "x":
                return None, (f"support.{i}: fix = \"x\" on an end section also holds its "
                              "rotation; no beam equivalent")
            supports.append({"on": support["on"], "fix": "clamp" if fix in ("clamp", "pin")
                             else fix})
        else:
            x, y = support["at"]
            if abs(y - mid) > tol:
                return None, f"support.{i} at {list(support['at'])} is off the centroid line"
            supports.append({"at": [x, 0.0], "fix": fix})
    loads = []
    ends = {}  # x of an end -> [fx, fy, moment]
    for i, load in enumerate(raw.get("load", [])):
        if "gravity" in load:
            loads.append({"gravity": list(load["gravity"])})
        elif "traction" in load:
            if load["on"] not in ("left", "right"):
                return None, (f"load.{i}: traction on {load['on']!r} (a beam takes tractions "
                              "only at its ends)")
            loads.append({"on": load["on"], "traction": list(load["traction"])})
        else:
            (x, y), (fx, fy) = load["at"], load["force"]
            if abs(y - mid) <= tol:
                loads.append({"at": [x, 0.0], "force": [fx, fy]})
                continue
            end = end_of(x)
            if end is None or not (abs(y) <= tol or abs(y - height) <= tol):
                return None, (f"load.{i} at {list(load['at'])} is neither on the centroid line "
                              "nor at a corner of an end section")
            total = ends.setdefault(end, [0.0, 0.0, 0.0])
            total[0] += fx
            total[1] += fy
            total[2] += -(y - mid) * fx
    for end, (fx, fy, moment) in sorted(ends.items()):
        if abs(moment) > 1e-9 * max(math.hypot(fx, fy), 1e-300) * height + 1e-300:
            return None, (f"the corner forces at x = {end:g} have a net moment {moment:.3g} N m "
                          "about the axis")
        loads.append({"at": [end, 0.0], "force": [fx, fy]})
    beam = copy.deepcopy(raw)
    beam["mesh"] = {"element": BEAM, "line": {"length": length, "n": BEAM_BASE_ELEMENTS,
                                              "height": height}}
    beam["support"] = supports
    beam["load"] = loads
    beam["probes"] = {name: [x, y - mid] for name, (x, y) in raw.get("probes", {}).items()}
    if raw.get("title"):
        beam["title"] = f"{raw['title']} (1222 beam)"
    return beam, (f"strip L/H = {length / height:.3g} as a beam on its axis y = H/2; corner "
                  "forces summed to the end, probes offset by y - H/2")


@dataclass(eq=False)
class Spec:
    """One model to run."""

    element: str
    phase: str                # "space" or "time"
    index: int                # position in its sequence
    raw: dict                 # the scene data
    mesh_label: str
    step_label: str
    step: float | None
    dofs: int

    @property
    def key(self):
        return json.dumps({"mesh": self.raw["mesh"], "analysis": self.raw["analysis"]},
                          sort_keys=True)


@dataclass(eq=False)
class Run:
    """A solved model: the probe's displacement (samples, 2) and its cost."""

    spec: Spec
    value: np.ndarray | None = None
    wall_time_s: float | None = None
    elapsed_s: float = 0.0
    failed: str | None = None
    timings: list = field(default_factory=list)


class Candidate:
    """An element family with its refinement sequences and their estimates."""

    def __init__(self, element, kind, base, mapping=None, aspect=None):
        self.element = element
        self.aspect = aspect if aspect is not None else BASE_ASPECT.get(element)
        self.kind = kind            # "plane" or "beam"
        self.base = base            # raw scene data of this family (mesh at level 0)
        self.mapping = mapping      # how the beam was derived, or None
        self.time_runs: list[Run] = []
        self.space_runs: list[Run] = []
        self.star = None            # index of the time level kept (dynamics)
        self.stopped = None         # sticky reason (failure, budget)
        self.status = ""
        self.time_est = None
        self.space_est = None
        self.errors: list = []
        self.time_error = 0.0
        self.trusted = False
        self.flags: list[str] = []
        self.claim = None
        self.limit = None
        self.limit_difference = None
        self.is_reference = False
        self.confirmed = False
        self.notes: list[str] = []  # kept across analyses
        self.restarts = 0
        self.suspect_restarts = 0
        self.abandoned: list[Run] = []  # space runs at a step that a finer mesh could not take
        self.verified = {}          # space index -> measured time error on that mesh

    # -- meshes and steps ---------------------------------------------------------------------
    def mesh(self, k):
        mesh = self.base["mesh"]
        if self.kind == "beam":
            line = dict(mesh["line"], n=BEAM_BASE_ELEMENTS * 2**k)
            return {"element": self.element, "line": line}, f"n={line['n']}"
        r = mesh["rectangle"]
        nx0 = _power_of_two_at_least(r["length"] / (self.aspect * r["height"]))
        ny0 = _power_of_two_at_least(r["height"] / (self.aspect * r["length"]))
        rect = dict(r, nx=nx0 * 2**k, ny=ny0 * 2**k)
        return {"element": self.element, "rectangle": rect}, f"{rect['nx']}x{rect['ny']}"

    def time_step(self, j):
        """Analysis section and label of time level j (dynamics)."""
        a = dict(self.base["analysis"])
        integrator = a["integrator"]
        if integrator == "rk45":
            rtol0 = min(1e-3, 100.0 * a["rtol"])
            rtol = rtol0 * 10.0**-j
            a["atol"] = a["atol"] * rtol / a["rtol"]
            a["rtol"] = rtol
            return a, f"rtol={rtol:.0e}", rtol
        dt = a["dt"]
        if integrator == "generalized-alpha":
            m = 0
            while m < 3 and 2.0 * dt * 2**m <= a["output_dt"] * (1 + 1e-12):
                m += 1
            dt = dt * 2**m
        dt = dt / 2**j
        a["dt"] = dt
        return a, f"dt={dt:.3g}", dt

    @property
    def time_ratio(self):
        return 10.0 if self.base["analysis"].get("integrator") == "rk45" else 2.0

    def spec(self, phase, k, j=None):
        raw = copy.deepcopy(self.base)
        raw["mesh"], mesh_label = self.mesh(k)
        step_label, step = "", None
        if j is not None:
            raw["analysis"], step_label, step = self.time_step(j)
        return Spec(self.element, phase, k if phase == "space" else j, raw, mesh_label,
                    step_label, step, _dofs(self.element, raw["mesh"]))

    # -- sequences ----------------------------------------------------------------------------
    def time_sequence(self):
        """(offset, runs): the consecutive successful time runs (failures only at the start)."""
        runs, offset = [], 0
        for index, run in enumerate(self.time_runs):
            if run.failed:
                if runs:
                    break
                offset = index + 1
                continue
            runs.append(run)
        return offset, runs

    def space_sequence(self):
        runs = []
        for run in self.space_runs:
            if run.failed:
                break
            runs.append(run)
        return runs


# ------------------------------------------------------------------------------------------
# Running one model
# ------------------------------------------------------------------------------------------


def solve_probe(scene, probe):
    """Solve a validated scene; return (probe displacement (samples, 2), DOF, solver time)."""
    import numpy as np

    from .problem import problem_from_scene

    result = problem_from_scene(scene).solve()
    value = np.atleast_2d(result.probes[probe].displacement)
    return value, result.dofs, result.stats["wall_time_s"]


# ------------------------------------------------------------------------------------------
# The advisor
# ------------------------------------------------------------------------------------------


class Advisor:
    """Search for the cheapest trusted model; see the module docstring.

    Parameters
    ----------
    scene : ancf2d.scene.Scene
    tol : float
        Relative accuracy target, 0 < tol < 1.
    probe : str, optional
        Probe name (default: the scene's first).
    elements : iterable of str, optional
        Restrict the families.
    max_dofs : int
    max_time : float
        Total seconds of advice (runs are not started beyond it).
    progress : callable, optional
        ``progress(elapsed_s, label)`` after each run.
    solver : callable, optional
        ``solver(scene, probe) -> (value, dofs, wall_time_s)``; default :func:`solve_probe`.
    """

    def __init__(self, scene, tol, probe=None, elements=None, max_dofs=DEFAULT_MAX_DOFS,
                 max_time=DEFAULT_MAX_TIME, progress=None, solver=None, base_aspect=None):
        if not (isinstance(tol, (int, float)) and 0.0 < tol < 1.0):
            raise InputError(f"--tol {tol!r}: must satisfy 0 < tol < 1")
        if max_dofs < 1:
            raise InputError(f"--max-dofs {max_dofs!r}: must be >= 1")
        if not max_time > 0:
            raise InputError(f"--max-time {max_time!r}: must be > 0")
        self.scene, self.tol = scene, float(tol)
        self.max_dofs, self.max_time = int(max_dofs), float(max_time)
        self.progress, self.solver = progress, solver or solve_probe
        if not scene.probes:
            raise InputError("advise needs a probe: the scene has no [probes]; add one, "
                             "e.g. tip = [x, y]")
        if probe is None:
            probe = next(iter(scene.probes))
        elif probe not in scene.probes:
            raise InputError(f"--probe {probe!r}: no such probe (the scene has: "
                             f"{', '.join(scene.probes)})")
        self.probe = probe
        if scene.mesh.file is not None:
            raise InputError("mesh.file: advise refines structured meshes (mesh.rectangle or "
                             "mesh.line) and does not support mesh files; refine the file's "
                             "mesh yourself and compare")
        self.kind = "beam" if scene.mesh.line is not None else "plane"
        self.dynamic = scene.analysis.type == "dynamic"
        self.noise = NOISE[scene.analysis.type]
        if elements is not None:
            elements = [str(e).strip() for e in elements]
            unknown = [e for e in elements if e not in FAMILIES]
            if unknown or not elements:
                raise InputError(f"--elements {','.join(elements)}: unknown element "
                                 f"{', '.join(unknown) or '(none given)'} (choose from "
                                 f"{', '.join(FAMILIES)})")
        self.base_aspect = {**BASE_ASPECT, **(base_aspect or {})}
        self.notes: list[str] = []
        self.candidates = self._candidates(set(elements) if elements else None)
        if not self.candidates:
            raise InputError(f"--elements {','.join(elements)}: none of these families fits "
                             f"the scene ({'; '.join(self.notes)})")
        self.cache: dict[str, Run] = {}
        self.start = None
        self.reference = None
        self.reference_confirmed = False
        self.best = None

    # -- set-up -------------------------------------------------------------------------------
    def _candidates(self, wanted):
        raw = self.scene.raw
        candidates = []
        if self.kind == "beam":
            if wanted is None or BEAM in wanted:
                candidates.append(Candidate(BEAM, "beam", copy.deepcopy(raw)))
            for e in sorted((wanted or set()) - {BEAM}):
                self.notes.append(f"{e}: a line scene is advised as a beam only")
            return candidates
        for element in PLANE_FAMILIES:
            if wanted is None or element in wanted:
                base = copy.deepcopy(raw)
                base["mesh"] = dict(base["mesh"], element=element)
                candidates.append(Candidate(element, "plane", base,
                                            aspect=self.base_aspect[element]))
        if wanted is None or BEAM in wanted:
            beam, how = beam_mapping(raw)
            if beam is None:
                self.notes.append(f"1222 not a candidate: {how}")
            else:
                candidates.append(Candidate(BEAM, "beam", beam, mapping=how))
        return candidates

    def elapsed(self):
        return time.perf_counter() - self.start if self.start is not None else 0.0

    # -- runs -----------------------------------------------------------------------------------
    def _execute(self, spec):
        from .scene import validate_scene

        if spec.key in self.cache:
            return self.cache[spec.key]
        run = Run(spec)
        begin = time.perf_counter()
        try:
            scene = validate_scene(spec.raw, self.scene.path)
            run.value, dofs, run.wall_time_s = self.solver(scene, self.probe)
            spec.dofs = int(dofs)
            run.timings.append(run.wall_time_s)
            run.elapsed_s = time.perf_counter() - begin
            if run.elapsed_s < REPEAT_BELOW_S:  # cheap: time it twice, keep the best
                run.timings.append(self.solver(scene, self.probe)[2])
                run.wall_time_s = min(run.timings)
        except SolverError as error:
            run.failed = str(error)
            run.elapsed_s = time.perf_counter() - begin
        self.cache[spec.key] = run
        if self.progress is not None:
            self.progress(self.elapsed(), f"{spec.element} {spec.mesh_label} {spec.step_label}")
        return run

    def _predict(self, candidate, spec):
        """(predicted solver time, predicted elapsed time) of a spec, from its sequence."""
        runs = [r for r in (candidate.space_runs if spec.phase == "space"
                            else candidate.time_runs) if not r.failed]
        if spec.phase == "space" and not runs and candidate.time_runs:
            runs = [r for r in candidate.time_runs if not r.failed]
        if not runs:
            return 0.0, 0.0
        last = runs[-1]
        if spec.phase == "space":
            factor = (spec.dofs / max(last.spec.dofs, 1)) ** 1.2
        else:
            factor = 1.6 if candidate.time_ratio == 10.0 else 2.0
        return (last.wall_time_s or 0.0) * factor, last.elapsed_s * factor

    # -- analysis -------------------------------------------------------------------------------
    def analyse(self):
        """Estimate every level, pick the reference, cross-check, measure the beam."""
        for c in self.candidates:
            c.flags = list(c.notes)
            c.time_error = 0.0
            time_trusted = True
            if self.dynamic:
                offset, runs = c.time_sequence()
                band = TIME_BAND[c.base["analysis"]["integrator"]]
                c.time_est = analyse_sequence([r.value for r in runs], c.time_ratio, band,
                                              self.noise)
                if c.star is not None:
                    c.time_error = c.time_est.errors[c.star - offset]
                    time_trusted = c.time_est.trusted
                else:
                    time_trusted = False
                if not c.time_est.trusted and runs:
                    c.flags += [f"time: {r}" for r in c.time_est.reasons]
            runs = c.space_sequence()
            band = ORDER_BAND[c.element]
            c.space_est = analyse_sequence([r.value for r in runs], 2.0, band, self.noise)
            errors = []
            for index, e in enumerate(c.space_est.errors):
                if e is None:
                    errors.append(None)
                    continue
                errors.append(e + c.verified.get(index, c.time_error))
            c.errors = errors
            c.trusted = c.space_est.trusted and time_trusted
            c.flags += list(c.space_est.reasons) if not c.space_est.trusted else []
            c.limit = c.space_est.limit if c.space_est.method in ("richardson", "converged",
                                                                  "bounded") else None
            c.claim = errors[-1] if errors and errors[-1] is not None else None
            c.limit_difference = None
            c.is_reference = False
        own = [c for c in self.candidates
               if c.kind == self.kind and c.trusted and c.limit is not None
               and c.claim is not None]

        def agree(a, b):
            return relative_distance(a.limit, b.limit) <= a.claim + b.claim

        def confirms(other, c):
            return other is not c and agree(c, other) and other.claim <= max(self.tol, c.claim)

        confirmed = [c for c in own if any(confirms(o, c) for o in own)]
        pool = confirmed or own
        ref = min(pool, key=lambda c: c.claim) if pool else None
        self.reference = ref
        single = sum(1 for c in self.candidates if c.kind == self.kind) < 2
        for c in self.candidates:
            c.confirmed = c.kind == self.kind and (single or c in confirmed)
        self.reference_confirmed = ref is not None and ref.confirmed
        if ref is not None:
            ref.is_reference = True
            for c in own:
                if c is ref:
                    continue
                c.limit_difference = relative_distance(c.limit, ref.limit)
                if not agree(c, ref):
                    c.trusted = False
                    c.flags.append(f"limit disagrees with {ref.element}'s by "
                                   f"{c.limit_difference:.2e} > claimed {c.claim:.2e} + "
                                   f"{ref.claim:.2e} (locking or pre-asymptotic): not trusted")
        for c in self.candidates:
            if c.kind == self.kind:
                continue
            runs = c.space_sequence()
            if ref is None or not self.reference_confirmed:
                c.trusted = False
                if runs:
                    c.flags.append(f"no confirmed {self.kind} reference (two families that "
                                   "agree) to measure the beam's model error against")
                continue
            c.errors = [relative_distance(r.value, ref.limit) + ref.claim for r in runs]
            c.trusted = c.confirmed = bool(runs)
            c.claim = c.errors[-1] if runs else None
            base = c.limit if c.limit is not None else (runs[-1].value if runs else None)
            if base is not None:
                c.limit_difference = relative_distance(base, ref.limit)
                c.flags.append(f"measured against {ref.element}'s limit (includes the model "
                               f"error, about {c.limit_difference:.1e})")
        for c in own:
            if c.trusted and not c.confirmed:
                c.flags.append("not confirmed: no other family's limit agrees within the "
                               "claimed errors (at most tol)")
        self.best = self._choose()

    def eligible(self):
        """(candidate, space index, run, estimate) of every level that may be chosen."""
        out = []
        for c in self.candidates:
            if not (c.trusted and c.confirmed):
                continue
            space = c.space_sequence()
            # a level of the scene's own model is certified by a finer one: the finest level's
            # estimate rests on the order staying as observed, which nothing checks
            last = len(space) - 1 if c.kind == self.kind and c.space_est.method != "converged" \
                else len(space)
            for index, (run, e) in enumerate(zip(space, c.errors, strict=False)):
                if e is not None and e <= self.tol and index < last:
                    out.append((c, index, run, e))
        return out

    def _choose(self):
        levels = self.eligible()
        if not levels:
            return None
        return min(levels, key=lambda x: (x[2].wall_time_s, x[2].spec.dofs))

    # -- scheduling -------------------------------------------------------------------------------
    def _has_hope(self, c, runs):
        """Whether a level of ``c`` cheaper than the best could still become eligible."""
        if self.best is None:
            return True
        best_wall = self.best[2].wall_time_s
        space = c.space_sequence()
        for index, run in enumerate(runs):
            if run.failed or run.wall_time_s >= best_wall:
                continue
            if not any(run is s for s in space):
                return True  # a time level: the candidate's cheapest models are still open
            e = c.errors[index] if index < len(c.errors) else None
            if e is None or (e <= self.tol and not c.trusted):
                return True
        return False

    def _next(self, c):
        """The next model of candidate ``c`` to run, or None (``c.status`` says why)."""
        if c.stopped:
            c.status = c.stopped
            return None
        if any(e[0] is c for e in self.eligible()):
            c.status = "meets the tolerance"
            return None
        if self.dynamic and c.star is None:
            offset, runs = c.time_sequence()
            est = c.time_est
            if est is not None and est.trusted:
                fits = [i for i, e in enumerate(est.errors)
                        if e is not None and e <= TIME_SHARE * self.tol]
                if fits:
                    c.star = offset + fits[0]
                    self.analyse()
                    return self._next(c)
            j = len(c.time_runs)
            if j >= MAX_LEVELS:
                c.stopped = c.status = "time step not certified within the levels allowed"
                return None
            spec = c.spec("time", 0, j)
            return self._admit(c, spec, c.time_runs)
        space = c.space_sequence()
        if self._step_suspect(c, space):
            # the meshes stopped converging at a size the step's own error could explain:
            # finer meshes add stiff modes the step does not resolve; try the next step
            c.restarts += 1
            c.suspect_restarts += 1
            c.notes.append(f"meshes at {space[-1].spec.step_label} stopped converging at the "
                           "size of the time error; restarted at the next step")
            c.abandoned += c.space_runs
            c.space_runs = []
            c.star += 1
            self.analyse()
            return self._next(c)
        if c.space_runs and c.space_runs[-1].failed:
            failed = c.space_runs[-1]
            offset, runs = c.time_sequence()
            if self.dynamic and c.restarts < MAX_RESTARTS and c.star + 1 < offset + len(runs):
                # the kept step is too long for a finer mesh: take the next (certified, more
                # accurate) step and restart the mesh sequence with it
                c.restarts += 1
                c.notes.append(f"{failed.spec.mesh_label} failed at {failed.spec.step_label}; "
                               f"meshes restarted at the next step")
                c.abandoned += c.space_runs
                c.space_runs = []
                c.star += 1
                self.analyse()
                return self._next(c)
            c.stopped = c.status = f"run failed: {failed.failed}"
            return None
        if c.kind != self.kind and space:
            own = c.space_est
            own_error = own.errors[-1] if own is not None and own.errors else None
            if own_error is not None and own_error <= BEAM_OWN_SHARE * self.tol \
                    and own.method != "finest":
                c.status = "beam converged: its model error is what is left"
                return None
        k = len(c.space_runs)
        if k >= MAX_LEVELS:
            c.status = f"{MAX_LEVELS} levels"
            return None
        spec = c.spec("space", k, c.star if self.dynamic else None)
        if spec.dofs > self.max_dofs:
            c.status = f"next mesh ({spec.dofs} DOF) exceeds --max-dofs {self.max_dofs}"
            return None
        return self._admit(c, spec, c.space_runs)

    def _step_suspect(self, c, space):
        """Whether an untrusted mesh sequence may be spoiled by the kept time step."""
        if not self.dynamic or c.kind != self.kind or len(space) < MIN_LEVELS \
                or c.space_est is None or c.space_est.trusted or c.restarts >= MAX_RESTARTS \
                or c.suspect_restarts >= 1:
            return False
        offset, runs = c.time_sequence()
        if c.star + 1 >= offset + len(runs):
            return False
        last = relative_distance(space[-1].value, space[-2].value)
        return last <= 3.0 * c.time_error

    def _admit(self, c, spec, runs):
        wall, _ = self._predict(c, spec)
        needed = c.kind == self.kind and not self.reference_confirmed \
            and any(x.kind != self.kind for x in self.candidates)
        if self.best is not None and self.best[0] is not c and wall > self.best[2].wall_time_s \
                and not needed and not self._has_hope(c, runs):
            c.status = "stopped: further levels cost more than the best model so far"
            return None
        return spec

    def search(self):
        """Run models cheapest first until every candidate has stopped."""
        self.start = time.perf_counter() if self.start is None else self.start
        self._warm_up()
        self.analyse()
        while True:
            pending = []
            for order, c in enumerate(self.candidates):
                spec = self._next(c)
                if spec is not None:
                    pending.append((self._predict(c, spec), order, c, spec))
            if not pending:
                break
            (wall, elapsed), _, c, spec = min(pending, key=lambda x: (x[0][0], x[1]))
            if self.elapsed() + elapsed > self.max_time:
                c.stopped = c.status = f"--max-time {self.max_time:g} s reached"
                continue
            run = self._execute(spec)
            (c.time_runs if spec.phase == "time" else c.space_runs).append(run)
            self.analyse()
        for _ in range(8):
            self._retime()
            self.analyse()
            if not self._verify_best():
                break
        return self.best

    def _warm_up(self):
        """Run a tiny model of every family once (imports, compiled kernels), untimed."""
        from .scene import validate_scene

        for c in self.candidates:
            spec = c.spec("time", 0, 0) if self.dynamic else c.spec("space", 0)
            raw = spec.raw
            if self.dynamic:
                a = raw["analysis"]
                a["t_end"] = min(a["t_end"], 3 * a["dt"])
                a["output_dt"] = min(a["output_dt"], a["t_end"])
            try:
                self.solver(validate_scene(raw, self.scene.path), self.probe)
            except SolverError:
                pass

    def _verify_best(self):
        """Dynamics: measure the best model's time error on its own mesh (one finer step).

        Returns whether a run was made (then the choice may change).
        """
        if not self.dynamic or self.best is None:
            return False
        c, index, run, _ = self.best
        if c.kind != self.kind or index in c.verified:
            return False
        if self.elapsed() + 2 * run.elapsed_s > self.max_time:
            c.notes.append("time error not checked on the chosen mesh (--max-time)")
            return False
        finer = self._execute(c.spec("space", index, c.star + 1))
        if finer.failed:
            c.verified[index] = math.inf
        else:
            low, high = TIME_BAND[c.base["analysis"]["integrator"]]
            p = min(max(c.time_est.order or high, low), high)
            r = c.time_ratio
            c.verified[index] = relative_distance(run.value, finer.value) * r**p / (r**p - 1.0)
        return True

    def _retime(self):
        """Re-time the fastest eligible levels (best of three) to damp timing noise."""
        levels = self.eligible()
        if not levels:
            return
        fastest = min(x[2].wall_time_s for x in levels)
        for _c, _index, run, _e in levels:
            if run.wall_time_s > RETIME_FACTOR * fastest or run.wall_time_s > RETIME_LIMIT_S:
                continue
            from .scene import validate_scene

            while len(run.timings) < 3 and self.elapsed() + run.elapsed_s <= self.max_time:
                scene = validate_scene(run.spec.raw, self.scene.path)
                _, _, wall = self.solver(scene, self.probe)
                run.timings.append(wall)
                run.wall_time_s = min(run.timings)

    # -- report -----------------------------------------------------------------------------------
    def chosen_scene(self, level=None):
        """Raw data of the chosen (or given) level's scene, title noting the advice."""
        level = level or self.best
        if level is None:
            return None
        c, _index, run, e = level
        raw = copy.deepcopy(run.spec.raw)
        title = raw.get("title", "")
        note = (f"ancf2d advise: {c.element} {run.spec.mesh_label}"
                f"{' ' + run.spec.step_label if run.spec.step_label else ''}, "
                f"est. error {e:.1e}")
        raw["title"] = f"{title} [{note}]" if title else f"[{note}]"
        return raw

    def best_effort(self):
        """The level with the smallest trusted estimate (or any estimate) when none qualifies."""
        trusted, other = [], []
        for c in self.candidates:
            for index, (run, e) in enumerate(zip(c.space_sequence(), c.errors, strict=False)):
                if e is not None:
                    (trusted if c.trusted else other).append((c, index, run, e))
        pool = trusted or other
        return min(pool, key=lambda x: x[3]) if pool else None

    def report(self):
        """The JSON-serialisable report."""
        def model(level, chosen=False):
            if level is None:
                return None
            c, index, run, e = level
            raw = run.spec.raw
            mesh = {k: v for k, v in raw["mesh"].items() if k != "element"}
            return {"element": c.element, "mesh": mesh, "label": run.spec.mesh_label,
                    "analysis": raw["analysis"], "estimated_error": e,
                    "wall_time_s": run.wall_time_s, "dofs": run.spec.dofs,
                    "trusted": c.trusted, "kind": c.kind}

        chosen = self.best
        candidates = []
        eligible = {(id(x[0]), x[1]) for x in self.eligible()}
        limit = chosen[2].wall_time_s if chosen else -math.inf
        for c in self.candidates:
            levels = []
            for run in c.abandoned:
                level = self._level_dict(run, None, False, False)
                level.update(in_decision=False, chosen=False, abandoned=True)
                levels.append(level)
            space = c.space_sequence()
            for index, run in enumerate(c.space_runs):
                e = c.errors[index] if index < len(c.errors) and run in space else None
                trusted = c.trusted and c.confirmed and e is not None
                entry = self._level_dict(run, e, trusted, (id(c), index) in eligible)
                # the levels the choice rests on: the chosen one and every cheaper estimate
                entry["in_decision"] = trusted and run.wall_time_s <= limit
                entry["chosen"] = chosen is not None and chosen[2] is run
                levels.append(entry)
            entry = {"element": c.element, "kind": c.kind, "mapping": c.mapping,
                     "trusted": c.trusted, "reference": c.is_reference, "status": c.status,
                     "flags": c.flags,
                     "method": c.space_est.method if c.space_est else None,
                     "order": c.space_est.order if c.space_est else None,
                     "orders": c.space_est.orders if c.space_est else [],
                     "limit_difference": c.limit_difference, "levels": levels}
            if self.dynamic:
                offset, runs = c.time_sequence()
                est = c.time_est
                time_levels = []
                for j, run in enumerate(c.time_runs):
                    e = None
                    if est is not None and not run.failed and 0 <= j - offset < len(est.errors):
                        e = est.errors[j - offset]
                    level = self._level_dict(run, e, bool(est and est.trusted), False)
                    level["in_decision"] = level["chosen"] = False
                    time_levels.append(level)
                entry["time"] = {"levels": time_levels, "order": est.order if est else None,
                                 "trusted": bool(est and est.trusted),
                                 "chosen_step": None if c.star is None
                                 else c.time_runs[c.star].spec.step,
                                 "time_error": c.time_error,
                                 "checked_on_mesh": {str(k): v for k, v in c.verified.items()}}
            candidates.append(entry)
        reference = None
        if self.reference is not None:
            ref = self.reference
            last = ref.limit[-1]
            reference = {"element": ref.element, "claimed_error": ref.claim,
                         "limit_displacement": [float(last[0]), float(last[1])]}
        status = "ok" if chosen else "no candidate meets the tolerance within the budget"
        return {"tol": self.tol, "probe": self.probe, "chosen": model(chosen),
                "candidates": candidates, "best": model(chosen or self.best_effort()),
                "reference": reference, "status": status, "notes": self.notes,
                "analysis": self.scene.analysis.type, "elapsed_s": self.elapsed()}

    @staticmethod
    def _level_dict(run, e, trusted, eligible):
        last = run.value[-1] if run.value is not None else None
        return {"mesh": {k: v for k, v in run.spec.raw["mesh"].items() if k != "element"},
                "label": run.spec.mesh_label, "step": run.spec.step,
                "step_label": run.spec.step_label, "dofs": run.spec.dofs,
                "estimated_error": e, "trusted": bool(trusted), "eligible": bool(eligible),
                "wall_time_s": run.wall_time_s, "elapsed_s": run.elapsed_s,
                "displacement": None if last is None else [float(last[0]), float(last[1])],
                "failed": run.failed}


def advise(scene, tol, probe=None, elements=None, max_dofs=DEFAULT_MAX_DOFS,
           max_time=DEFAULT_MAX_TIME, progress=None, solver=None, base_aspect=None):
    """Run the advice on a validated scene; return the :class:`Advisor` (searched).

    ``advisor.report()`` is the JSON report, ``advisor.best`` the chosen level
    ``(candidate, index, run, estimate)`` or None, ``advisor.candidates`` the families with
    their runs (``run.value``: the probe displacement, (samples, 2)).
    """
    advisor = Advisor(scene, tol, probe=probe, elements=elements, max_dofs=max_dofs,
                      max_time=max_time, progress=progress, solver=solver,
                      base_aspect=base_aspect)
    advisor.search()
    return advisor


# ------------------------------------------------------------------------------------------
# TOML writing, table, chart
# ------------------------------------------------------------------------------------------

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_key(key):
    return key if _BARE_KEY.match(key) else json.dumps(key, ensure_ascii=False)


def _toml_value(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"cannot write {value!r} to TOML")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}"
                                for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def _is_table_array(value):
    return isinstance(value, list) and value and all(isinstance(v, dict) for v in value)


def _toml_table(lines, path, table):
    scalars = {k: v for k, v in table.items()
               if not (isinstance(v, dict) and any(isinstance(x, (dict, list)) for x in
                                                   v.values()))
               and not _is_table_array(v)}
    for key, value in scalars.items():
        lines.append(f"{_toml_key(key)} = {_toml_value(value)}")
    for key, value in table.items():
        if key in scalars:
            continue
        name = f"{path}.{_toml_key(key)}" if path else _toml_key(key)
        if _is_table_array(value):
            for entry in value:
                lines += ["", f"[[{name}]]"]
                _toml_table(lines, name, entry)
        else:
            lines += ["", f"[{name}]"]
            _toml_table(lines, name, value)


def dumps_toml(data, comment=""):
    """TOML text of plain scene data (dicts, lists, str, int, float, bool).

    Top-level tables become ``[table]`` sections, lists of tables ``[[array]]`` entries, small
    tables of plain values (``mesh.rectangle``) inline tables; ``comment`` lines start the file.
    """
    lines = [f"# {line}" if line else "#" for line in comment.splitlines()]
    top = {k: v for k, v in data.items() if not isinstance(v, dict) and not _is_table_array(v)}
    for key, value in top.items():
        lines.append(f"{_toml_key(key)} = {_toml_value(value)}")
    for key, value in data.items():
        if key in top:
            continue
        if _is_table_array(value):
            for entry in value:
                lines += ["", f"[[{_toml_key(key)}]]"]
                _toml_table(lines, _toml_key(key), entry)
        else:
            lines += ["", f"[{_toml_key(key)}]"]
            _toml_table(lines, _toml_key(key), value)
    return "\n".join(lines).lstrip("\n") + "\n"


def _write_atomic(path, write):
    """Write through a temporary file in the target folder and a rename (see io.atomic)."""
    from .io.atomic import write_with

    write_with(path, write)


def write_scene(path, raw, comment=""):
    """Write a scene's raw data as TOML (atomically)."""
    text = dumps_toml(raw, comment)

    def write(temporary):
        with open(temporary, "w", encoding="utf-8") as stream:
            stream.write(text)

    _write_atomic(path, write)


def format_table(report):
    """The report as text: every candidate and level, the choice."""
    lines = [f"advise: probe {report['probe']!r}, tol {report['tol']:g}, "
             f"{report['analysis']} analysis ({report['elapsed_s']:.1f} s of runs)"]
    header = (f"{'element':<8} {'mesh':<9} {'step':<12} {'DOF':>7} {'est. error':>11} "
              f"{'trust':<6} {'wall s':>9}  note")
    lines += [header, "-" * len(header)]
    chosen = report["chosen"]
    for c in report["candidates"]:
        rows = []
        for level in (c.get("time") or {}).get("levels", []):
            rows.append((level, "time study"))
        rows += [(level, "") for level in c["levels"]]
        for level, note in rows:
            e = level["estimated_error"]
            err = "—" if e is None else f"{e:.2e}"
            trust = "yes" if level["trusted"] else "no"
            wall = "—" if level["wall_time_s"] is None else f"{level['wall_time_s']:.4f}"
            mark = ""
            if level["chosen"]:
                mark = "<== chosen"
            elif level["eligible"]:
                mark = "meets tol"
            if level.get("abandoned") and not level["failed"]:
                mark = "abandoned: meshes restarted at a shorter step"
            if level["failed"]:
                mark = f"failed: {level['failed']}"
            text = " ".join(x for x in (note, mark) if x)
            lines.append(f"{c['element']:<8} {level['label']:<9} "
                         f"{level['step_label'] or '—':<12} {level['dofs']:>7} {err:>11} "
                         f"{trust:<6} {wall:>9}  {text}")
        info = [c["status"]] + c["flags"]
        if c["reference"]:
            info.insert(0, "reference")
        if c["mapping"]:
            info.append(c["mapping"])
        order = f", order {c['order']:.2f}" if c["order"] is not None else ""
        lines.append(f"  {c['element']}: {c['method']}{order}; " + "; ".join(x for x in info if x))
    for note in report["notes"]:
        lines.append(f"  {note}")
    if chosen:
        step = f", {_step_text(chosen)}" if report["analysis"] == "dynamic" else ""
        lines.append(f"chosen: {chosen['element']} {chosen['label']}{step}, {chosen['dofs']} "
                     f"DOF, estimated error {chosen['estimated_error']:.2e} <= "
                     f"{report['tol']:g}, solver time {chosen['wall_time_s']:.4f} s")
    else:
        best = report["best"]
        lines.append(f"no candidate meets tol {report['tol']:g} within the budget")
        if best:
            lines.append(f"best found: {best['element']} {best['label']}, estimated error "
                         f"{best['estimated_error']:.2e}"
                         f"{'' if best['trusted'] else ' (not trusted)'}, solver time "
                         f"{best['wall_time_s']:.4f} s")
    return "\n".join(lines)


def _step_text(chosen):
    a = chosen["analysis"]
    return f"rtol={a['rtol']:.0e}" if a["integrator"] == "rk45" else f"dt={a['dt']:.3g}"


def plot_chart(report, path):
    """Work-precision chart: estimated error against solver time, one line per family."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    markers = {"2432": "o", "2332": "^", "2412": "s", "2312": "v", "1222": "D"}
    fig, ax = plt.subplots(figsize=(7, 5))
    for index, c in enumerate(report["candidates"]):
        points = [(lv["wall_time_s"], lv["estimated_error"], lv["trusted"])
                  for lv in c["levels"] if lv["estimated_error"] is not None
                  and lv["wall_time_s"] is not None]
        if not points:
            continue
        times = [max(p[0], 1e-6) for p in points]
        errors = [max(p[1], 1e-16) for p in points]
        color = f"C{index}"
        ax.loglog(times, errors, "-", color=color, alpha=0.6)
        for t, e, p in zip(times, errors, points, strict=True):
            ax.loglog([t], [e], markers.get(c["element"], "x"), color=color,
                      markerfacecolor=color if p[2] else "none")
        label = c["element"] + ("" if c["trusted"] else " (not trusted)")
        ax.plot([], [], markers.get(c["element"], "x") + "-", color=color, label=label)
    ax.axhline(report["tol"], color="k", linestyle="--", linewidth=1, label="tol")
    chosen = report["chosen"]
    if chosen:
        ax.loglog([max(chosen["wall_time_s"], 1e-6)], [max(chosen["estimated_error"], 1e-16)],
                  "*", color="k", markersize=16, markerfacecolor="gold",
                  label=f"chosen: {chosen['element']} {chosen['label']}")
    ax.set_xlabel("solver wall time (s)")
    ax.set_ylabel("estimated relative error of the probe")
    ax.set_title(f"ancf2d advise: probe {report['probe']}, tol {report['tol']:g} "
                 "(hollow: not trusted)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()

    def write(temporary):
        fig.savefig(temporary, dpi=120, format="png")

    try:
        _write_atomic(path, write)
    finally:
        plt.close(fig)


# ------------------------------------------------------------------------------------------
# Command line
# ------------------------------------------------------------------------------------------


def _elements_list(text):
    return [part for part in text.split(",") if part.strip()]


def add_arguments(parser):
    """Add the ``advise`` options to an argparse (sub)parser."""
    parser.add_argument("scene", help="scene file (TOML)")
    parser.add_argument("--tol", type=float, required=True, metavar="REL",
                        help="relative accuracy target of the probe displacement, 0 < REL < 1")
    parser.add_argument("--probe", metavar="NAME", help="probe to advise on (default: the first)")
    parser.add_argument("--json", action="store_true", help="print only the JSON report")
    parser.add_argument("--write", metavar="OUT.toml",
                        help="write the chosen scene here (and the chart next to it)")
    parser.add_argument("--chart", metavar="FILE.png", help="write the work-precision chart here")
    parser.add_argument("--max-dofs", type=int, default=DEFAULT_MAX_DOFS, metavar="N",
                        help=f"largest model to try (default {DEFAULT_MAX_DOFS})")
    parser.add_argument("--max-time", type=float, default=DEFAULT_MAX_TIME, metavar="S",
                        help=f"total seconds of runs (default {DEFAULT_MAX_TIME:g})")
    parser.add_argument("--elements", type=_elements_list, metavar="LIST",
                        help="comma-separated families to consider, e.g. 2432,1222")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a scene key before advising (repeatable)")
    return parser


def run_advise(args, stdout=None):
    """Do the advice for parsed arguments; return the exit status (0, or 3 if none qualifies).

    Raises :class:`~ancf2d.errors.InputError` for bad input.
    """
    from .io.atomic import Outputs, check_file_target, writing
    from .progress import ProgressBar
    from .scene import load_scene

    stdout = stdout or sys.stdout
    scene = load_scene(args.scene, args.set)
    chart = args.chart
    if chart is None and args.write:
        chart = str(Path(args.write).with_suffix(".png"))
    if args.write is not None:  # checked before the runs, not after them
        check_file_target(args.write, "--write")
    if chart is not None:
        check_file_target(chart, "--chart")
    bar = ProgressBar(args.max_time, label="advise", enabled=False if args.json else None)

    def progress(elapsed, label):
        bar.label = f"advise {label:<24}"
        bar(elapsed)

    try:
        advisor = advise(scene, args.tol, probe=args.probe, elements=args.elements,
                         max_dofs=args.max_dofs, max_time=args.max_time, progress=progress)
    finally:
        bar.close()
    report = advisor.report()
    with Outputs():  # the scene and the chart are renamed together at the end, or neither
        if args.write and advisor.best is not None:
            raw = advisor.chosen_scene()
            chosen = report["chosen"]
            comment = (f"written by ancf2d advise from {scene.path}\n"
                       f"probe {report['probe']}, tol {report['tol']:g}: estimated error "
                       f"{chosen['estimated_error']:.3e}, solver time "
                       f"{chosen['wall_time_s']:.4g} s")
            with writing("--write", args.write):
                write_scene(args.write, raw, comment)
            report["written"] = str(args.write)
        if chart:
            with writing("--chart", chart):
                plot_chart(report, chart)
            report["chart"] = str(chart)
    if args.json:
        json.dump(report, stdout, indent=2)
        stdout.write("\n")
    else:
        stdout.write(format_table(report) + "\n")
        if args.write and advisor.best is None:
            stdout.write(f"nothing written to {args.write}: no model qualifies\n")
    return 0 if advisor.best is not None else EXIT_NO_CANDIDATE


def main(argv=None):
    """Stand-alone entry point (``python -m ancf2d.advise``) until the CLI wires it."""
    import argparse

    parser = add_arguments(argparse.ArgumentParser(prog="ancf2d advise",
                                                   description=__doc__.splitlines()[0]))
    args = parser.parse_args(argv)
    try:
        return run_advise(args)
    except InputError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

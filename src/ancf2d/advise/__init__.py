"""Model advice: the cheapest element family, mesh and time step that meet an accuracy target.

``ancf2d advise SCENE.toml --tol REL [--probe NAME] [--json] [--write OUT.toml] [--chart PNG]
[--max-dofs N] [--max-time S] [--elements LIST] [--set KEY=VALUE ...] [--workers N |
--scheduler ADDRESS]`` (with a dask engine each round's candidate runs go out together:
:meth:`.search.Advisor._submit`)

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

Modules
-------
:mod:`.estimate` (the error estimate of a sequence), :mod:`.strip` (the strip rule),
:mod:`.candidates` (families, meshes, steps, one run), :mod:`.search` (the advisor),
:mod:`.budget` (its budgets and thresholds), :mod:`.report` (JSON report, table, chart, TOML),
:mod:`.cli` (the command line). The names below are re-exported here; those that need the
solvers (:func:`advise`, :class:`Advisor`, :func:`solve_probe`, the registry views) are
imported on first use, so that the command line starts at once.
"""

from __future__ import annotations

import importlib

from .budget import DEFAULT_MAX_DOFS, DEFAULT_MAX_TIME
from .cli import EXIT_NO_CANDIDATE, add_arguments, run_advise
from .estimate import NOISE, TIME_BAND, SequenceEstimate, analyse_sequence, relative_distance
from .report import build_report, dumps_toml, format_table, plot_chart, write_scene
from .strip import SLENDERNESS, beam_mapping

__all__ = [
    "BASE_ASPECT",
    "DEFAULT_MAX_DOFS",
    "DEFAULT_MAX_TIME",
    "EXIT_NO_CANDIDATE",
    "FAMILIES",
    "NOISE",
    "ORDER_BAND",
    "SLENDERNESS",
    "TIME_BAND",
    "Advisor",
    "Level",
    "SequenceEstimate",
    "add_arguments",
    "advise",
    "analyse_sequence",
    "beam_mapping",
    "build_report",
    "dumps_toml",
    "format_table",
    "plot_chart",
    "relative_distance",
    "run_advise",
    "solve_probe",
    "write_scene",
]

#: names imported on first use, by module (they import the element registry and the solvers)
_LAZY = {
    "Advisor": "search", "advise": "search",
    "BASE_ASPECT": "candidates", "BEAM": "candidates", "Candidate": "candidates",
    "FAMILIES": "candidates", "Level": "candidates", "ORDER_BAND": "candidates",
    "PLANE_FAMILIES": "candidates", "Run": "candidates", "Spec": "candidates",
    "solve_probe": "candidates",
}


def __getattr__(name):
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted({*globals(), *_LAZY})

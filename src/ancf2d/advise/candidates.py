"""The candidate models of ``ancf2d advise``: element families, their meshes and time steps.

A :class:`Candidate` is one element family with its refinement sequences (package docstring,
"Refinement"): plane meshes refined by two in both directions from a base mesh of cells of
aspect at most the family's ``base_aspect`` (the element registry), the beam by n = 2 2^k,
time steps halved (or ``rtol`` divided by ten). A :class:`Spec` is one model to run, a
:class:`Run` the solved model, a :class:`Level` one estimated level of a candidate's mesh
sequence. :func:`solve_probe` runs one model (through :func:`ancf2d.problem.problem_from_scene`).
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

from ..elements.registry import ELEMENTS, families, get_element
from .strip import BEAM_BASE_ELEMENTS

if TYPE_CHECKING:
    import numpy as np

__all__ = ["BASE_ASPECT", "BEAM", "Candidate", "FAMILIES", "Level", "ORDER_BAND",
           "PLANE_FAMILIES", "Run", "Spec", "solve_probe"]

# Views of the element registry, by code (the registry is the one home of these facts).
PLANE_FAMILIES = families("plane")
(BEAM,) = families("beam")
FAMILIES = (*PLANE_FAMILIES, BEAM)
#: largest element aspect ratio of a plane family's base mesh
BASE_ASPECT = {code: ELEMENTS[code].base_aspect for code in PLANE_FAMILIES}
#: observed order bands of the space sequences (probe displacement)
ORDER_BAND = {code: family.order_band for code, family in ELEMENTS.items()}


def _power_of_two_at_least(x: float) -> int:
    n = 1
    while n < x - 1e-9:
        n *= 2
    return n


def _dofs(element: str, mesh: dict) -> int:
    per_node = get_element(element).nodal_coordinates
    if "rectangle" in mesh:
        r = mesh["rectangle"]
        return per_node * (r["nx"] + 1) * (r["ny"] + 1)
    return per_node * (mesh["line"]["n"] + 1)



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


class Level(NamedTuple):
    """One level of a candidate's mesh sequence with its estimated relative error."""

    candidate: Candidate
    index: int          # position in the candidate's space sequence
    run: Run
    estimate: float


class Candidate:
    """An element family with its refinement sequences and their estimates."""

    def __init__(self, element, kind, base, mapping=None, aspect=None):
        self.element = element
        self.aspect = aspect if aspect is not None else get_element(element).base_aspect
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


def solve_probe(scene, probe):
    """Solve a validated scene; return (probe displacement (samples, 2), DOF, solver time)."""
    import numpy as np

    from ..problem import problem_from_scene

    result = problem_from_scene(scene).solve()
    value = np.atleast_2d(result.probes[probe].displacement)
    return value, result.dofs, result.stats["wall_time_s"]

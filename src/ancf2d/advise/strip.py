"""The strip rule: when a plane strip (``mesh.rectangle``) may be advised as a thin beam.

:func:`beam_mapping` maps a slender strip's scene to the scene of the registry's beam family
(1222) on the strip's centroid line; the conditions and the mapping of supports, loads and
probes are listed in the package docstring (:mod:`ancf2d.advise`, "Candidates").
"""

from __future__ import annotations

import copy
import math

__all__ = ["BEAM_BASE_ELEMENTS", "SLENDERNESS", "beam_mapping"]

#: the strip rule: a rectangle at least this slender can be a beam
SLENDERNESS = 5.0
#: elements of the coarsest beam mesh
BEAM_BASE_ELEMENTS = 2


def beam_code() -> str:
    """The code of the registry's beam family (the one family of kind ``"beam"``)."""
    from ..elements.registry import families

    (code,) = families("beam")
    return code


def beam_mapping(raw: dict):
    """The beam scene of a slender strip, by the strip rule (package docstring, "Candidates").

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
    beam["mesh"] = {"element": beam_code(), "line": {"length": length, "n": BEAM_BASE_ELEMENTS,
                                              "height": height}}
    beam["support"] = supports
    beam["load"] = loads
    beam["probes"] = {name: [x, y - mid] for name, (x, y) in raw.get("probes", {}).items()}
    if raw.get("title"):
        beam["title"] = f"{raw['title']} ({beam['mesh']['element']} beam)"
    return beam, (f"strip L/H = {length / height:.3g} as a beam on its axis y = H/2; corner "
                  "forces summed to the end, probes offset by y - H/2")

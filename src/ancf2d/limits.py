"""Upper bounds on what one run may ask for, and the memory estimate checked before work.

Every count a scene gives (cells, load steps, Newton iterations, time steps, output samples,
pseudo-time steps) has an upper bound here, checked by scene validation before anything is
built, so that a typo (``nx = 9223372036854775808``, ``dt = 5e-324``) is an input error in a
few milliseconds rather than a run that ends in ``MemoryError``, the OOM killer, or never.
The bounds are far above what the library is used for (the paper's largest model has a few
thousand coordinates); a run that needs more is beyond a pure-Python time loop anyway.

:func:`memory_shortfall` compares an estimate with the memory this process can still get (the
smallest of the free memory, the cgroup's limit and ``RLIMIT_AS``) and says how much the run
would need; :func:`require_memory`, for the scene layer, raises it as an
:class:`~ancf2d.errors.InputError`.
"""

from __future__ import annotations

import resource

from .errors import InputError

#: Cells of one mesh.
MAX_CELLS = 1_000_000
#: Elements along one side of a structured mesh (``nx``, ``ny``, ``n``).
MAX_DIVISIONS = 1_000_000
#: Load increments (and arc-length steps) of a static analysis.
MAX_LOAD_STEPS = 100_000
#: Buckling modes asked for.
MAX_MODES = 1_000
#: Newton iterations per load step or time step.
MAX_ITERATIONS = 10_000
#: Time steps of a transient run (t_end / dt).
MAX_TIME_STEPS = 10_000_000
#: Output samples of a transient run (t_end / output_dt).
MAX_SAMPLES = 1_000_000
#: Pseudo-time steps of a relaxation run, and steps per period.
MAX_PSEUDO_STEPS = 10_000_000
MAX_STEPS_PER_PERIOD = 100_000
#: Shortest and longest relaxation period, s (its square and inverse square stay finite).
MIN_PERIOD, MAX_PERIOD = 1e-15, 1e15
#: Size of a scene file, bytes.
MAX_SCENE_BYTES = 16 * 2**20
#: Size of a mesh file, bytes.
MAX_MESH_BYTES = 1024 * 2**20
#: Nesting of tables and arrays in a scene (the schema needs 4).
MAX_NESTING = 16
#: Largest coordinate magnitude in a mesh file, m (products of two stay finite).
MAX_COORDINATE = 1e100

_GIB = 2.0**30


def _meminfo_available() -> float | None:
    try:
        with open("/proc/meminfo") as stream:
            for line in stream:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    return None


def _cgroup_available() -> float | None:
    for limit_file, usage_file in (("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
                                   ("/sys/fs/cgroup/memory/memory.limit_in_bytes",
                                    "/sys/fs/cgroup/memory/memory.usage_in_bytes")):
        try:
            with open(limit_file) as stream:
                text = stream.read().strip()
            if text == "max":
                return None
            limit = float(text)
            with open(usage_file) as stream:
                usage = float(stream.read().strip())
        except (OSError, ValueError):
            continue
        if limit >= 2.0**60:  # cgroup v1 "no limit"
            return None
        return max(limit - usage, 0.0)
    return None


def _address_space_available() -> float | None:
    try:
        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    except (OSError, ValueError):  # pragma: no cover
        return None
    if soft == resource.RLIM_INFINITY:
        return None
    used = 0.0
    try:
        with open("/proc/self/status") as stream:
            for line in stream:
                if line.startswith("VmSize:"):
                    used = float(line.split()[1]) * 1024.0
    except OSError:
        pass
    return max(float(soft) - used, 0.0)


def available_memory() -> float | None:
    """Bytes this process can still allocate (best estimate), or ``None`` if unknown."""
    known = [v for v in (_meminfo_available(), _cgroup_available(), _address_space_available())
             if v is not None]
    return min(known) if known else None


def format_bytes(nbytes: float) -> str:
    """``nbytes`` for a person: ``"6.1 GiB"``, ``"350 MiB"``."""
    if nbytes >= _GIB:
        return f"{nbytes / _GIB:.3g} GiB"
    return f"{nbytes / 2**20:.3g} MiB"


def memory_shortfall(nbytes: float) -> str | None:
    """``"would need about 6.1 GiB of memory, 350 MiB available"`` if ``nbytes`` exceed the
    memory this process can get, else ``None`` (also when that memory is unknown).

    The layers below the scene raise their own error with it (an
    :class:`~ancf2d.errors.ArgumentError` naming their argument); the scene layer calls
    :func:`require_memory`.
    """
    available = available_memory()
    if available is None or nbytes <= available:
        return None
    return (f"would need about {format_bytes(nbytes)} of memory, {format_bytes(available)} "
            "available")


def require_memory(nbytes: float, what: str, advice: str = "") -> None:
    """Raise :class:`~ancf2d.errors.InputError` if ``nbytes`` exceed the memory this process can
    get.

    For the scene layer (scene validation, :mod:`ancf2d.problem`), whose ``what`` names the
    scene key; below it, see :func:`memory_shortfall`.

    Parameters
    ----------
    nbytes : float
        Estimated bytes the next piece of work needs.
    what : str
        What needs them, for the message (``"mesh.rectangle: 2432 on 2000 x 2 cells"``).
    advice : str
        What to do instead, appended after a semicolon.
    """
    shortfall = memory_shortfall(nbytes)
    if shortfall is not None:
        tail = f"; {advice}" if advice else ""
        raise InputError(f"{what}: {shortfall}{tail}")


def model_bytes(cells: int, cell_coordinates: int, coordinates: int, samples: int = 1) -> float:
    """Estimated peak bytes of a model: assembly, the sparse factorisation, stored samples.

    Parameters
    ----------
    cells : int
        Number of elements.
    cell_coordinates : int
        Nodal coordinates of one element (24 for a 2432 quadrilateral).
    coordinates : int
        Nodal coordinates of the model.
    samples : int
        Stored states (output samples of a transient run; 1 for statics).
    """
    local = float(cells) * cell_coordinates**2
    # COO assembly (value + two indices) and the CSC matrix, with the LU fill of a 2-D mesh
    # taken as a few times the matrix; quadrature data per cell; stored states
    return 200.0 * local + 20e3 * cells + 16.0 * coordinates * (samples + 20)


def dense_bytes(rows: int, columns: int, copies: float = 3.0) -> float:
    """Bytes of ``copies`` dense float64 ``rows`` x ``columns`` matrices."""
    return copies * 8.0 * float(rows) * float(columns)

"""Small mesh builders shared by the element, kernel and constraint tests.

Every builder returns a scikit-fem mesh with counter-clockwise cells (unless asked otherwise)
and, for the strips, the named boundaries ``left``, ``right``, ``bottom``, ``top``.
"""

from types import SimpleNamespace

import numpy as np
import pytest
import skfem


def _strip_boundaries(length, height):
    return {"left": lambda x: np.isclose(x[0], 0.0),
            "right": lambda x: np.isclose(x[0], length),
            "bottom": lambda x: np.isclose(x[1], 0.0),
            "top": lambda x: np.isclose(x[1], height)}


def _grid(length, height, nx, ny, distort):
    """Points of an (nx+1) x (ny+1) grid, numbered row by row; interior nodes moved."""
    x, y = np.meshgrid(np.linspace(0.0, length, nx + 1), np.linspace(0.0, height, ny + 1))
    if distort:
        rng = np.random.default_rng(1234)
        hx, hy = length / nx, height / ny
        inner = (slice(1, -1), slice(1, -1))
        x[inner] += distort * hx * rng.uniform(-1.0, 1.0, x[inner].shape)
        y[inner] += distort * hy * rng.uniform(-1.0, 1.0, y[inner].shape)
        # move the mid-side nodes of the long sides along the side, keeping the edges straight
        x[0, 1:-1] += distort * hx * rng.uniform(-1.0, 1.0, nx - 1)
        x[-1, 1:-1] += distort * hx * rng.uniform(-1.0, 1.0, nx - 1)
        y[1:-1, 0] += distort * hy * rng.uniform(-1.0, 1.0, ny - 1)
        y[1:-1, -1] += distort * hy * rng.uniform(-1.0, 1.0, ny - 1)
    p = np.vstack([x.ravel(), y.ravel()])
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    n00 = (j * (nx + 1) + i).ravel()
    return p, n00, n00 + 1, n00 + nx + 2, n00 + nx + 1


def quad_strip(length=2.0, height=1.0, nx=2, ny=2, distort=0.0):
    """Quadrilaterals on [0, L] x [0, H]; ``distort`` > 0 moves nodes (cells stay convex)."""
    p, a, b, c, d = _grid(length, height, nx, ny, distort)
    mesh = skfem.MeshQuad1(p, np.vstack([a, b, c, d]))
    return mesh.with_boundaries(_strip_boundaries(length, height))


def tri_strip(length=2.0, height=1.0, nx=2, ny=2, distort=0.0):
    """Triangles on [0, L] x [0, H], diagonals alternating, optionally distorted (scalene)."""
    p, a, b, c, d = _grid(length, height, nx, ny, distort)
    flip = (np.arange(a.size) % 2).astype(bool)
    lower = np.where(flip, np.vstack([a, b, d]), np.vstack([a, b, c]))
    upper = np.where(flip, np.vstack([b, c, d]), np.vstack([a, c, d]))
    mesh = skfem.MeshTri1(p, np.hstack([lower, upper]), sort_t=False)
    return mesh.with_boundaries(_strip_boundaries(length, height))


def line(length=1.0, n=4, graded=False):
    """A MeshLine1 along x from 0 to L with boundaries ``left`` and ``right`` (node facets)."""
    x = np.linspace(0.0, 1.0, n + 1)
    if graded:
        x = x**1.5
    mesh = skfem.MeshLine1.init_tensor(length * x)
    return mesh.with_boundaries({"left": np.array([0]), "right": np.array([n])})


def signed_areas(mesh):
    x, y = mesh.p[0][mesh.t], mesh.p[1][mesh.t]
    return 0.5 * np.sum(x * np.roll(y, -1, axis=0) - np.roll(x, -1, axis=0) * y, axis=0)


@pytest.fixture(scope="session")
def meshes():
    """The builders, as ``meshes.quad_strip(...)`` etc."""
    return SimpleNamespace(quad_strip=quad_strip, tri_strip=tri_strip, line=line,
                           signed_areas=signed_areas)


def pytest_addoption(parser):
    parser.addoption("--fuzz-long", action="store_true", default=False,
                     help="run the fuzz suite (test_fuzz.py) with many more examples and the "
                          "slow fault cases (GIF on a full disk)")
    parser.addoption("--fuzz-examples", type=int, default=400, metavar="N",
                     help="examples per fuzz test under --fuzz-long (default 400)")


@pytest.fixture(scope="session")
def fuzz_long(request):
    """Whether ``--fuzz-long`` was given."""
    return request.config.getoption("--fuzz-long")


def pytest_configure(config):
    try:
        from hypothesis import settings
    except ImportError:  # pragma: no cover - the test extra installs it
        return
    # examples per fuzz test (test_fuzz.py scales these per test): a few seconds by default
    settings.register_profile("ancf2d-ci", max_examples=20)
    settings.register_profile("ancf2d-long", max_examples=config.getoption("--fuzz-examples"))
    settings.load_profile("ancf2d-long" if config.getoption("--fuzz-long") else "ancf2d-ci")


def pytest_terminal_summary(terminalreporter):
    import sys

    fuzz = sys.modules.get("test_fuzz")
    if fuzz is None or not fuzz.COUNTS:
        return
    terminalreporter.section("fuzz counts")
    for name, counts in fuzz.COUNTS.items():
        detail = ", ".join(f"{key} {value}" for key, value in sorted(counts.items())
                           if key != "runs")
        terminalreporter.write_line(f"{name}: {counts['runs']} runs ({detail})")

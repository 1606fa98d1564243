"""Time the elastic force and tangent per element, and one Newton iteration.

For 2432 and 2332 on strips of about 1e2, 1e3 and 1e4 elements (a 10:1 strip, clamped at the
left), at a random deformed state. Prints microseconds per element for the force and for the
force + tangent (assembled into the CSR matrix), and the wall time of one full Newton iteration
(force, tangent, reduction by the constraints, sparse LU solve).

Usage: ``python benchmarks/kernel_timing.py [--repeat N]``
"""

import argparse
import time

import numpy as np

from ancf2d.constraints import Constraints, boundary_rows, eliminate
from ancf2d.elements import get_element
from ancf2d.mesh import create_rectangle
from ancf2d.model import Material, Model
from ancf2d.solvers.static import StaticProblem

SIZES = {100: (20, 5), 1000: (100, 10), 10000: (500, 20)}


def best_of(function, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def measure(code, nx, ny, repeat):
    family = get_element(code)
    mesh = create_rectangle(0.5 * nx / ny * 0.1, 0.05, nx, ny,
                            cells="quad" if family.cell == "quad" else "tri")
    model = Model(mesh, family, Material(2e6, 0.3, 0.01, 7800))
    nel = mesh.t.shape[1]
    rng = np.random.default_rng(0)
    u = 1e-3 * rng.standard_normal(model.n)
    force = best_of(lambda: model.kernel.force(u), repeat)
    tangent = best_of(lambda: model.kernel.force_and_tangent(u), repeat)
    constraints = Constraints(model.n)
    constraints.add(boundary_rows(model, "left", "clamp"), "left")
    elimination = eliminate(constraints.matrix, np.zeros(len(constraints)), model.n)
    load = model.point_force([mesh.p[0].max(), 0.0], [0.0, -1e-3])
    problem = StaticProblem(model, elimination, load, load_steps=1, max_iterations=1)

    def one_iteration():
        problem._newton(np.zeros(elimination.T.shape[1]), 1.0)

    newton = best_of(one_iteration, max(1, repeat // 2))
    return nel, model.n, force, tangent, newton


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    print(f"{'element':>7} {'cells':>6} {'DOF':>7} {'force us/el':>12} {'tangent us/el':>14} "
          f"{'tangent s':>10} {'Newton it. s':>13}")
    for code in ("2432", "2332"):
        for nx, ny in SIZES.values():
            if get_element(code).cell == "tri":
                nx //= 2  # two triangles per quad
            nel, dofs, force, tangent, newton = measure(code, nx, ny, args.repeat)
            print(f"{code:>7} {nel:>6} {dofs:>7} {1e6 * force / nel:12.2f} "
                  f"{1e6 * tangent / nel:14.2f} {tangent:10.4f} {newton:13.4f}")


if __name__ == "__main__":
    main()

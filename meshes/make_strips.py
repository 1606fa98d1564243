"""Write the benchmark strip meshes of the paper with Gmsh.

Usage::

    python meshes/make_strips.py [--out DIR] [--msh-version {4.1,2.2}]

The files go to ``DIR`` (default: the folder of this script, ``meshes/``). See
``meshes/README.md`` for what each file is.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ancf2d.mesh import generate_strip

CANTILEVER = {"length": 0.5, "height": 0.05}
PENDULUM = {"length": 0.5, "height": 0.1}

#: file name -> keyword arguments of generate_strip
STRIPS = {
    "cantilever_quads_8x1.msh": dict(**CANTILEVER, nx=8, ny=1, cells="quad"),
    "cantilever_tri_8x2.msh": dict(**CANTILEVER, nx=8, ny=2, cells="tri"),
    "cantilever_tri_unstructured.msh": dict(
        **CANTILEVER, nx=8, ny=1, cells="tri", structured=False, mesh_size=0.0125
    ),
    "cantilever_quads_unstructured.msh": dict(
        **CANTILEVER, nx=8, ny=1, cells="quad", structured=False, mesh_size=0.0125
    ),
    "pendulum_quads_2x1.msh": dict(**PENDULUM, nx=2, ny=1, cells="quad"),
}


def main(argv: list[str] | None = None) -> int:
    """Write all strips of ``STRIPS``; return the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out",
        type=Path,
        default=Path(__file__).resolve().parent,
        help="output folder (default: the meshes/ folder of the repository)",
    )
    parser.add_argument(
        "--msh-version",
        type=float,
        choices=(4.1, 2.2),
        default=4.1,
        help="MSH file format version (default 4.1)",
    )
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for name, kwargs in STRIPS.items():
        path = generate_strip(args.out / name, msh_version=args.msh_version, **kwargs)
        print(f"wrote {path} ({path.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Run every study and gather its figures in one folder.

Each study writes its tables (JSON, Markdown) and figures (PNG) into ``OUT/<study>/``; this
script also copies every figure into ``OUT/figures/``, the one folder where all pictures of the
paper's results are found:

=====================================  =========================================
figure                                 study
=====================================  =========================================
``fig4_elastica.png``                  ``table2_elastica.py`` (Fig. 4)
``fig5_pendulum_positions.png``        ``pendulum.py`` (Fig. 5)
``fig6_pendulum_damped.png``           ``pendulum.py`` (Fig. 6), also undamped
``fig7_ellipsograph_positions.png``    ``ellipsograph.py`` (Fig. 7)
``fig8_ellipsograph_ux.png``           ``ellipsograph.py`` (Figs. 8-9)
``locking.png``                        ``locking.py``
``work_precision.png``                 ``work_precision.py`` (statics)
``work_precision_dynamics.png``        ``work_precision_dynamics.py``
``stability_cd.png``, ``..._cost.png`` ``stability.py``
``stability_statics.png``              ``stability_statics.py``
``load_deflection.png``                ``load_deflection.py`` (a sweep)
=====================================  =========================================

Usage: ``python studies/run_all.py [--quick] [--out DIR] [--only NAME ...] [--workers N |
--scheduler ADDRESS]`` (default ``results/``). The full run takes several minutes on two cores;
``--quick`` a few minutes (the advise study, which draws no figure, about 40 s of them).
Studies built on :func:`ancf2d.sweep` (their ``run`` takes a ``client``) share one dask client:
a LocalCluster of ``--workers`` processes started when the first of them runs, or the existing
cluster at ``--scheduler``.
"""

import argparse
import importlib.util
import inspect
import shutil
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
STUDIES = ("table1_small_cantilever", "table2_elastica", "locking", "work_precision",
           "pendulum", "ellipsograph", "stability", "work_precision_dynamics",
           "stability_statics", "load_deflection", "advise")


def load_study(name):
    """Import a study script as a module."""
    spec = importlib.util.spec_from_file_location(name, HERE / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run_all(out=Path("results"), quick=False, only=None, client=None, workers=None):
    """Run the studies; returns {study: seconds} and fills ``out/figures``.

    Sweep studies run on ``client`` (a :class:`distributed.Client`); without one, a
    LocalCluster of ``workers`` processes is started for them when the first one runs.
    """
    out = Path(out)
    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    seconds = {}
    cluster = None
    try:
        for name in only or STUDIES:
            start = time.perf_counter()
            folder = out / name
            study = load_study(name)
            options = {}
            if "client" in inspect.signature(study.run).parameters:
                if client is None:
                    from distributed import Client

                    from ancf2d.sweeps import local_cluster

                    cluster = local_cluster(workers)
                    client = Client(cluster)
                options["client"] = client
            study.run(quick=quick, out=folder, **options)
            for picture in sorted(folder.glob("*.png")):
                shutil.copy2(picture, figures / picture.name)
            seconds[name] = time.perf_counter() - start
            print(f"{name}: {seconds[name]:.1f} s", file=sys.stderr)
    finally:
        if cluster is not None:
            client.close()
            cluster.close()
    return seconds


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the studies' quick modes")
    parser.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    parser.add_argument("--only", nargs="+", choices=STUDIES, help="run only these studies")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="local worker processes of the sweep "
                                                   "studies (default: one per core)")
    where.add_argument("--scheduler", help="run the sweep studies on this dask scheduler")
    args = parser.parse_args(argv)
    client = None
    if args.scheduler:
        from ancf2d.sweeps import connect

        client = connect(args.scheduler)
    run_all(args.out, args.quick, args.only, client=client, workers=args.workers)


if __name__ == "__main__":
    main()

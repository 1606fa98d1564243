"""Parameter sweeps on dask.distributed: many cases of one or several scenes, warm workers,
resumable.

``ancf2d sweep FILE [FILE ...] [--vary KEY=V1,V2,...] [--zip] [--set KEY=VALUE ...]``
``[--out DIR] [--json] [--workers N | --scheduler ADDRESS] [--dashboard]``, where each FILE is
a scene file (``--vary`` says what varies) or a *sweep file*::

    scene = "cantilever.toml"         # the base scene (or a list), relative to the sweep file
    zip = false                       # optional: zip the lists instead of their product
    [vary]                            # dotted scene keys -> lists of values
    "mesh.rectangle.nx" = [1, 2, 4, 8]
    "mesh.element" = ["2432", "2332"]

or, for base scenes that vary different keys, ``[[sweep]]`` parts (``scene``, ``vary``,
``zip`` each; the top-level ``[vary]`` and ``zip`` apply to every part). All FILEs and parts
are one sweep: one cluster, one table. In Python: :func:`sweep` (``ancf2d.sweep``).

The modules, in the order a sweep uses them:

* :mod:`~ancf2d.sweeps.cases`: what varies (``--vary``, sweep files), the cases (every one
  validated before anything runs: a bad key or value is an InputError naming the case, exit
  status 2) and their content hashes;
* :mod:`~ancf2d.sweeps.engine`: the dask client (a LocalCluster of worker processes on
  127.0.0.1, or ``--scheduler``) and sending the cases out, biggest first;
* :mod:`~ancf2d.sweeps.worker`: what runs on a worker (the warm-up plugin, one case through
  ``ancf2d.solve``, the quick exit of the sweep's own workers);
* :mod:`~ancf2d.sweeps.store`: the ``--out`` folder (a results file per case named by its
  hash, written as it arrives: resuming), :mod:`~ancf2d.sweeps.table`: the table (CSV, JSON,
  text, DataFrame);
* :mod:`~ancf2d.sweeps.api`: :func:`sweep`; :mod:`~ancf2d.sweeps.cli`: ``ancf2d sweep``.

Only the client touches ``--out``: workers need no shared file system. Importing this package
does not import distributed (the engine and the worker import it when they run).
"""

from ..errors import InputError
from .api import run, sweep
from .cases import (
    STATUS_INPUT,
    STATUS_OK,
    STATUS_SOLVER,
    Case,
    SweepSpec,
    case_hash,
    expand,
    notes,
    parse_vary,
    plan,
    read_sweep_spec,
    read_sweep_specs,
)
from .cli import add_arguments, positive_int, run_sweep
from .engine import client_for, connect, default_workers, execute, local_cluster
from .store import TABLE_FILE, check_out_dir
from .table import as_table, csv_text, format_table, table_rows

__all__ = [
    "STATUS_INPUT",
    "STATUS_OK",
    "STATUS_SOLVER",
    "TABLE_FILE",
    "Case",
    "InputError",
    "SweepSpec",
    "add_arguments",
    "as_table",
    "case_hash",
    "check_out_dir",
    "client_for",
    "connect",
    "csv_text",
    "default_workers",
    "execute",
    "expand",
    "format_table",
    "local_cluster",
    "notes",
    "parse_vary",
    "plan",
    "positive_int",
    "read_sweep_spec",
    "read_sweep_specs",
    "run",
    "run_sweep",
    "sweep",
    "table_rows",
]

"""The command line every study shares: ``python studies/NAME.py [--quick] [--out DIR]``."""

import argparse
import sys
from pathlib import Path


def study_main(doc, run, markdown, argv=None):
    """Parse ``--quick``/``--out``, run the study and print its Markdown table.

    ``doc``: the study's module docstring (its first line is the description); ``run(quick,
    out)`` returns the results that ``markdown(results)`` formats.
    """
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="coarse meshes only (for tests)")
    parser.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    args = parser.parse_args(argv)
    results = run(quick=args.quick, out=args.out)
    sys.stdout.write(markdown(results))

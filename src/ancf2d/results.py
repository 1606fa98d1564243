"""Writing results without leaving half files.

The results JSON itself is made by :meth:`ancf2d.result.Result.to_json`.
"""

import json


def write_json_atomic(path, data, tidy=True):
    """Write ``data`` as strict JSON (no NaN/Infinity) to ``path``, atomically.

    Through :mod:`ancf2d.io.atomic`: a temporary file in the same folder and a rename (staged
    with the other outputs inside an open :class:`~ancf2d.io.atomic.Outputs` set);
    ``tidy=False`` leaves stale temporaries in the folder (see
    :meth:`~ancf2d.io.atomic.Outputs.file`).

    Raises
    ------
    ValueError
        ``data`` holds a non-finite float (nothing is written).
    """
    from .io.atomic import write_text_atomic

    write_text_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n", tidy)

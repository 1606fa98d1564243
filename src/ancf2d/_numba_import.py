"""numba, imported without PyYAML until numba's configuration needs it.

numba's configuration module imports ``yaml`` (PyYAML, ~10 ms and its C extension) at import,
only to read a ``.numba_config.yaml`` in the current folder, which it looks for at import and
again before each compilation. Where no such file is in the current folder when numba is first
imported (here), yaml is kept out of that import, and numba's configuration gets a stand-in
that imports yaml at its first use: a config file that appears later (before a compilation)
is read as numba reads it. Where the file exists, yaml is missing, or numba or yaml is already
imported, numba is imported as it is. Should a later numba's configuration no longer look like
this (``_HAVE_YAML``, ``_config_fname``), it is left as it imported itself without yaml: a
config file written later is then not read (numba warns that it lacks yaml). While numba is
imported here, an import of yaml in another thread would fail.
"""

import importlib.util
import os
import sys

_CONFIG_FILE = ".numba_config.yaml"  # numba.core.config._config_fname


class _DeferredYaml:
    """Stands in for the ``yaml`` module in numba's configuration: imports it when used."""

    def __getattr__(self, name):
        import yaml

        return getattr(yaml, name)


def _import_numba():
    if "numba" in sys.modules or "yaml" in sys.modules or os.path.exists(_CONFIG_FILE):
        import numba

        return numba
    try:
        has_yaml = importlib.util.find_spec("yaml") is not None
    except (ImportError, ValueError):
        has_yaml = False
    if not has_yaml:
        import numba

        return numba
    sys.modules["yaml"] = None  # "import yaml" raises ImportError meanwhile
    try:
        import numba
    finally:
        if sys.modules.get("yaml", 0) is None:
            del sys.modules["yaml"]
    config = numba.core.config
    if (getattr(config, "_HAVE_YAML", None) is False and "yaml" not in vars(config)
            and getattr(config, "_config_fname", None) == _CONFIG_FILE):
        config.yaml, config._HAVE_YAML = _DeferredYaml(), True
    return numba


numba = _import_numba()

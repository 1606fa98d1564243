"""ancf2d: planar finite elements in the absolute nodal coordinate formulation (ANCF).

Built on scikit-fem. The elements carry their dncm codes as public names:
2312, 2412, 2332, 2432 (plane bodies) and 1222 (the planar ANCF thin beam).
"""

__version__ = "0.1.0"

from .sweeps import sweep  # noqa: E402, F401  (light: dask is imported when a sweep runs)

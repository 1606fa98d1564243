"""Files and pictures of solved states: ParaView ``.vtu``/``.pvd`` and off-screen renderings.

* :mod:`ancf2d.output.vtk`: subdivided curved cells with displacement, strain and stress
  (:class:`Subdivision`, :func:`write_vtk`); needs only meshio.
* :mod:`ancf2d.output.render`: PNG pictures, filmstrips and GIF/MP4 animations through pyvista,
  off-screen (imported on use: pyvista and imageio load only when a picture is asked for);
  drawn with :mod:`ancf2d.output.picture` (colours, view, texts, length scale) and
  :mod:`ancf2d.output.markers` (supports and loads).

Both take a :class:`~ancf2d.model.Model` and a coordinate displacement u (static, relaxation)
or a trajectory (anything with ``t`` and ``displacement`` lists, e.g.
:class:`ancf2d.solvers.dynamic.Trajectory`), independent of how they were obtained.
"""

from .vtk import FIELDS, Subdivision, write_vtk, write_vtu

__all__ = ["FIELDS", "Subdivision", "write_vtk", "write_vtu"]

"""The check that a static answer has no element turned inside out.

The St. Venant-Kirchhoff law keeps a finite energy at det F = 0 and beyond: under strong
compression (p = 1000 on a strip of 2432 or 2332, a long clamped 2412 strip) Newton can find an
equilibrium in which elements are inverted (smallest det F about -1). It balances the forces,
but it is not a physical answer, so a static solver reports it as a failure unless the scene
says ``analysis.allow_inverted = true``; ``min_jacobian`` is reported in the stats either way.
"""

from ..errors import SolverError


def check_inversion(model, displacement, stats, allow_inverted, what="static equilibrium",
                    smallest=None):
    """Record ``stats.min_jacobian`` of a converged state and refuse an inverted one.

    Parameters
    ----------
    model : ancf2d.model.Model
    displacement : ndarray
        The converged displacement u of all coordinates.
    stats : StaticStats or RelaxationStats
        Gets ``min_jacobian`` (smallest det F, or the beam's stretch |r'|).
    allow_inverted : bool
        Accept det F <= 0 (``analysis.allow_inverted``).
    what : str
        The state, for the message.
    smallest : float, optional
        Its smallest det F (stretch), where the solver already computed it
        (:meth:`ancf2d.model.Model.min_jacobian` of ``displacement``).

    Raises
    ------
    SolverError
        When det F <= 0 somewhere and ``allow_inverted`` is false; the displacement is kept.
    """
    stats.min_jacobian = model.min_jacobian(displacement) if smallest is None else smallest
    if stats.min_jacobian <= 0.0 and not allow_inverted:
        measure = "stretch |r'|" if model.is_beam else "det F"
        raise SolverError(
            f"the {what} found has elements turned inside out (smallest {measure} = "
            f"{stats.min_jacobian:.3g} <= 0), which the St. Venant-Kirchhoff law allows under "
            f"strong compression but is not a physical answer; set analysis.allow_inverted = "
            f"true to accept it",
            load_factor=1.0, displacement=displacement)

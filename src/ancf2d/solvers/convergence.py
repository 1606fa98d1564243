"""Convergence tests shared by the Newton iterations of the static and dynamic solvers.

A Newton residual cannot be driven below the round-off of the quantities it is formed from.
Two floors matter here:

* the sum of the magnitudes of the force contributions (``kernel.force_and_magnitude``),
  which bounds the cancellation in the assembled force; and
* the round-off of the coordinates themselves. Strains are differences of coordinates over
  an element, so an error ε‖u‖ in the coordinates becomes an error ε‖u‖/h_e in the
  displacement gradient, amplified further by the stiffness. In slender or finely meshed
  bodies undergoing large rotations this floor lies well above the first one, and the
  residual stalls while the state no longer changes.

The second floor cannot be priced without a tangent norm; it is recognised instead by its
effect: the Newton correction has shrunk to the round-off of the coordinates (the Newton core,
:mod:`ancf2d.solvers.newton`), or, in dynamic relaxation, the motion has (a pseudo-time step
that no longer changes the coordinates beyond their round-off).
"""

import numpy as np

from .._jit import njit

COORDINATE_ROUNDOFF = 1e3 * np.finfo(float).eps


@njit(cache=True)
def vector_norm(x):
    """Euclidean norm, scaled by the largest entry so that tiny vectors (a load of 1e-170 N,
    whose squares underflow to zero) and huge ones keep their norm; NaN and inf propagate.
    Compiled, for the compiled Newton loops, and callable from Python."""
    big = 0.0
    for i in range(x.shape[0]):
        a = abs(x[i])
        if a > big:
            big = a
        elif a != a:
            return a
    if big == 0.0 or big == np.inf:
        return big
    s = 0.0
    for i in range(x.shape[0]):
        r = x[i] / big
        s += r * r
    return big * np.sqrt(s)


@njit(cache=True)
def is_at_roundoff(correction_norm, residual_norm, z, extent, tolerance):
    """True when the last Newton correction is at the coordinates' round-off,
    1e3 ε (‖z‖ + L) with z the updated coordinates (m) and L the body's size (m), and the
    relative residual is below √tolerance: nothing is left to improve in double precision."""
    return (residual_norm <= np.sqrt(tolerance)
            and correction_norm <= COORDINATE_ROUNDOFF * (vector_norm(z) + extent))

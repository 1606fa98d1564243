"""Compiled sparse products shared by the solver loops (callable from numba code).

The elimination of the supports is u = T z + g with T an n x m CSR matrix (``t_indptr``,
``t_indices``, ``t_data``) and g the offset; the reduced tangent is gathered from the kernel's
CSR data by the reduction operator of :class:`ancf2d.linalg.ReducedPattern`, itself a CSR
matrix applied to that data (:func:`reduce_tangent`; where T is a selection the element loop
has added the tangent straight into the storage, and there is no operator). These are the only
copies of those loops: the static Newton, the arc-length corrector, generalized-α, the central
difference and the kernel's reduced force call them. Each keeps the summation order of a plain
row loop, so results are reproducible to the last bit.
"""

from .._jit import njit


@njit(cache=True, inline="always")
def csr_row(indptr, indices, data, x, i):
    """Row ``i`` of a CSR matrix times ``x``: Σ_p data[p] x[indices[p]]."""
    s = 0.0
    for p in range(indptr[i], indptr[i + 1]):
        s += data[p] * x[indices[p]]
    return s


@njit(cache=True, inline="always")
def csr_matvec(indptr, indices, data, x, out):
    """``out = A x`` for a CSR matrix A with ``out.shape[0]`` rows."""
    for i in range(out.shape[0]):
        out[i] = csr_row(indptr, indices, data, x, i)


@njit(cache=True, inline="always")
def reduce_tangent(linear, tangent, storage):
    """The reduced tangent's ``storage`` from the element loop's ``tangent`` (``linear``: a
    :class:`~ancf2d.compiled.abi.LinearSystem`): the reduction operator's product, or nothing
    where the operator is empty, T a selection, the element loop having added its entries
    straight into the storage (``tangent`` is ``storage``: ``Kernel.element_arrays(into=...)``).
    """
    if linear.op_indptr.shape[0] != 0:
        csr_matvec(linear.op_indptr, linear.op_indices, linear.op_data, tangent, storage)


@njit(cache=True, inline="always")
def expand(t_indptr, t_indices, t_data, offset, z, out):
    """``out = T z + g``: the coordinates' displacement u from the free coordinates z."""
    for i in range(out.shape[0]):
        s = offset[i]
        for p in range(t_indptr[i], t_indptr[i + 1]):
            s += t_data[p] * z[t_indices[p]]
        out[i] = s


@njit(cache=True, inline="always")
def reduce(t_indptr, t_indices, t_data, vector, out):
    """``out = Tᵀ vector``: a force on all coordinates reduced to the free ones."""
    out[:] = 0.0
    for i in range(vector.shape[0]):
        for p in range(t_indptr[i], t_indptr[i + 1]):
            out[t_indices[p]] += t_data[p] * vector[i]

"""Small compiled building blocks shared by the compiled solver loops.

* :mod:`ancf2d.compiled.sparse`: the sparse products every loop needs: u = T z + g, Tᵀ v, and
  CSR matrix-vector products (the reduced mass, the reduction operator of the tangent).
"""

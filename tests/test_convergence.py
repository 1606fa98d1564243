"""Convergence of 2432 and 1222 on the cantilever of Tables 1-2, small and large deflection.

The models are those of ``studies/table2_elastica.py`` (L = 0.5, h = 0.05, b = 0.01, E = 2 MPa,
ν = 0.3, clamped at x = 0, dead tip load P = p EI/L²; plane elements: two corner forces, probe
at the free end's centroid; 1222: one force and the probe at (L, 0)). Errors are plotted
against the element size, i.e. against 1/n for meshes refined by two; a slope is
log2(e_n / e_2n).

What we found (and what the asserted bands are built around)
-------------------------------------------------------------
**2432, both directions refined** (nx, ny) = (8k, k), cells 1.25 : 1, small load p = 0.03.
The clamp holds every point of the edge x = 0, so the two corners where it meets the free
edges are clamped-free right angles. Williams' eigen-equation for such a corner,
κ² + 1 + 2κ cos(λπ) = 4λ² (κ = (3 - ν)/(1 + ν) in plane stress), has the root λ₁ = 0.7583
(displacements ~ r^λ₁, stresses ~ r^(λ₁-1)), the next ones 1.719 ± 0.448i. For a conforming
element (2432 on rectangles) the error of a functional such as the tip deflection then
converges like h^(2λ₁) = h^1.52 on uniform meshes, and no smoother than that: the singularity,
not the element's polynomial degree, sets the rate. Observed slopes, against the converged
value below: 1.68, 1.39, 1.36, 1.40, 1.42 from (16, 2) to (512, 64). The slope dips below 1.52
and creeps back towards it because a smooth h² term of the opposite sign has not died out:
v(h) = v∞ + a h^1.517 + b h² fits the four finest meshes to 1e-10 m (3e-8 relative). The
corner point loads and the probe do not matter: a parabolic end traction gives the same
increments to 1 %.

The converged value is v∞ = 0.005029176 m ± 3e-9 m: the mean of Richardson with the
observed order on (128, 16), (256, 32), (512, 64) (order 1.39, 0.0050291779 m) and of the fit
with the theoretical exponents (0.0050291736 m); computed once (the finest mesh has 200 070 DOF
and takes minutes), hard-coded here. (The linear solution is 1.0001014 times larger: the
geometric nonlinearity at p = 0.03.)

**2432 with ny = 1**, nx = 1 … 256 (Table 1): the error falls like O(Δx), slopes 0.82, 1.05,
1.11, 1.16 for nx = 1 … 16 (6.5, 3.7, 1.8, 0.83, 0.37 %). The clamp stops the Poisson
contraction of the wall section, a boundary layer about one height long in which the strip
is nearly in plane strain (stiffer by up to 1/(1-ν²)); an element longer than h spreads that
stiffening over its whole length, so the excess stiffness is proportional to the length of the
first element. Once Δx < h (nx > 10) the slope rises towards the corner rate, but with one
element across the thickness the sequence converges to a semi-discrete limit that is itself
0.046 % stiff (nx = 64, 128, 256: 0.095, 0.065, 0.053 %): refining along alone does not
converge. With ny = 4 the same happens at a lower level (nx = 256: 0.0125 %). Only the joint
refinement has an asymptotic rate.

**1222 against the extensible elastica** (Reissner with β_s = 0, the model the element
discretises exactly: EA ε² + EI κ², ε = |r'| - 1, κ per undeformed length). At p = 0.03 the
linear part of the response is a cubic, which the cubic Hermite beam reproduces exactly (nodal
values of a Hermite beam are exact in linear beam theory), so the error is only the
discretisation error of the small nonlinear correction: 1.5e-6, 4.6e-8, 1.1e-9, 2.0e-11 (δ_V/L)
for n = 1, 2, 4, 8, slopes 5.0, 5.4, 5.7 (then 5.9, 6.0 up to n = 32, at the references'
1e-12 accuracy). At p = 10, where the linear part no longer dominates, the slopes are 4.3, 5.0,
4.6, 4.3 for n = 2 … 32: the h⁴ of the cubic element's displacements.

**Large deflection, p = 10.** 2432 with ny = 2: δ_V is 0.098 % (n = 8) and 0.22 % (n = 16)
above the Reissner beam (converged continuum 0.33 % above); δ_H is 1.4-1.6 % above (converged
1.7 %): the continuum is more flexible than the beam because its fibres at the clamp are
strained by ±κh/2 ≈ ±22 %, where plane-stress St. Venant-Kirchhoff is far from linear
(its bending stiffness drops by about 0.3 (κh)² ≈ 6 % there), while Reissner's laws are linear.
1222 with n = 16 is within 2e-6 (δ_V) and 4e-6 (δ_H) of the extensible elastica.
"""

import math
from pathlib import Path

import pytest
from _studies import load_study

from ancf2d.references import elastica_reissner

STUDIES = Path(__file__).resolve().parents[1] / "studies"
CONVERGED_P003 = 0.005029176  # m, see the module docstring (± 3e-9 m)


@pytest.fixture(scope="module")
def study():
    return load_study("table2_elastica")


def slopes(errors):
    """log2 of the ratios of successive errors (meshes refined by two)."""
    return [math.log2(a / b) for a, b in zip(errors, errors[1:], strict=False)]


def test_2432_refined_in_both_directions_converges_at_the_corner_rate(study):
    levels = ((16, 2), (32, 4), (64, 8), (128, 16))
    values = [study.tip("2432", 0.03, nx=nx, ny=ny)["delta_V"] for nx, ny in levels]
    errors = [CONVERGED_P003 - v for v in values]
    assert all(e > 0 for e in errors)  # monotone from below (a conforming displacement method)
    observed = slopes(errors)
    # 1.68 (pre-asymptotic), then 1.39, 1.36; the clamped-free corners give 2 λ₁ = 1.52
    assert 1.5 < observed[0] < 1.9
    for slope in observed[1:]:
        assert 1.25 < slope < 1.55
    assert errors[-1] / CONVERGED_P003 < 1e-4  # (128, 16): 8.1e-5 relative


def test_2432_with_one_element_across_is_first_order_and_saturates(study):
    ns = (1, 2, 4, 8, 16, 64)
    values = {n: study.tip("2432", 0.03, nx=n, ny=1)["delta_V"] for n in ns}
    errors = [(CONVERGED_P003 - values[n]) / CONVERGED_P003 for n in ns[:-1]]
    # Table 1's 6.5, 3.7, 1.8, 0.82, 0.36 %: the clamp's boundary layer, O(Δx)
    assert errors[0] == pytest.approx(0.065, abs=0.002)
    for slope in slopes(errors):
        assert 0.75 < slope < 1.3
    # one element across: the limit nx -> inf is itself 0.046 % stiff (nx = 64: 0.095 %)
    saturated = (CONVERGED_P003 - values[64]) / CONVERGED_P003
    assert 4e-4 < saturated < 1.2e-3


def test_1222_converges_to_the_extensible_elastica_small_load(study):
    p = 0.03
    exact = elastica_reissner(p, study.BEAM["beta_a"], 0.0).delta_V_over_L
    errors = [abs(study.tip("1222", p, n=n)["delta_V"] / study.L - exact) for n in (1, 2, 4, 8)]
    observed = slopes(errors)  # 5.0, 5.4, 5.7: the linear (cubic) part is exact
    assert 4.7 < observed[0] < 5.3
    for slope in observed[1:]:
        assert 5.1 < slope < 6.2
    assert errors[-1] < 1e-10


def test_1222_large_load_rate_and_accuracy(study):
    p = 10.0
    exact = elastica_reissner(p, study.BEAM["beta_a"], 0.0)
    tips = {n: study.tip("1222", p, n=n) for n in (4, 8, 16)}
    errors = [abs(tips[n]["delta_V"] / study.L - exact.delta_V_over_L) for n in (4, 8, 16)]
    for slope in slopes(errors):  # 5.0, 4.6 (then 4.3): h⁴ of the cubic beam
        assert 4.0 < slope < 5.4
    # n = 16 is within 1e-5 of the extensible elastica (actual: 1.7e-6 and 3.4e-6)
    assert tips[16]["delta_V"] / study.L == pytest.approx(exact.delta_V_over_L, rel=1e-5)
    assert tips[16]["delta_H"] / study.L == pytest.approx(exact.delta_H_over_L, rel=1e-5)


@pytest.mark.parametrize("nx, expected", [(8, 0.098), (16, 0.22)])
def test_2432_large_load_within_one_percent_of_reissner(study, nx, expected):
    p = 10.0
    beam = study.BEAM
    reissner = elastica_reissner(p, beam["beta_a"], beam["beta_s"])
    tip = study.tip("2432", p, nx=nx, ny=2)
    excess_pct = 100 * (tip["delta_V"] / study.L / reissner.delta_V_over_L - 1.0)
    assert abs(excess_pct) < 1.0
    assert excess_pct == pytest.approx(expected, abs=0.01)  # the actual difference, in %
    # δ_H: the continuum shortens 1.4-1.6 % more than the Reissner beam (see above)
    excess_h_pct = 100 * (tip["delta_H"] / study.L / reissner.delta_H_over_L - 1.0)
    assert 1.2 < excess_h_pct < 1.8

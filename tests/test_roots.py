"""The pure-Python bracketed root finder used on the FMU run-time path."""

import math

import pytest

from contact_fmu._roots import bracketed_root

EPS = 2.220446049250313e-16
# f, bracket, exact root, relative tolerance = what the rounding of f(x) allows near the root
CASES = [
    (lambda x: x ** 3 - 2.0, (0.0, 3.0), 2.0 ** (1.0 / 3.0), 2 * EPS),
    (lambda x: math.exp(x) - 1e-10, (-40.0, 1.0), math.log(1e-10), 2 * EPS),
    # f = ln x + 50 is rounded to ~50 eps absolute, i.e. x to ~50 eps relative
    (lambda x: math.log(x) + 50.0, (1e-300, 1.0), math.exp(-50.0), 50 * EPS),
    (lambda x: x - 1e-200, (0.0, 1.0), 1e-200, 2 * EPS),
    # a triple root is fixed by the function values only to ~eps**(1/3)
    (lambda x: (x - 1.0) ** 3, (0.0, 5.0), 1.0, 1e-5),
    (lambda x: math.cos(x) - x, (1.0, 0.0), 0.7390851332151607, 2 * EPS),  # reversed bracket
]


@pytest.mark.parametrize("f, bracket, root, rtol", CASES)
def test_full_precision_roots(f, bracket, root, rtol):
    x = bracketed_root(f, *bracket)
    assert abs(x - root) <= rtol * abs(root)


def test_zero_at_an_end_is_returned_exactly():
    assert bracketed_root(lambda x: x - 2.0, 2.0, 5.0) == 2.0
    assert bracketed_root(lambda x: x - 5.0, 2.0, 5.0) == 5.0


def test_no_sign_change_is_a_value_error():
    with pytest.raises(ValueError, match="no sign change"):
        bracketed_root(lambda x: x * x + 1.0, -1.0, 1.0)


def test_evaluation_budget_is_bounded():
    calls = []

    def f(x):
        calls.append(x)
        return math.tan(x) - x

    x = bracketed_root(f, 4.0, 4.6)
    assert abs(x - 4.493409457909064) < 1e-15
    assert len(calls) < 60


def test_known_end_values_are_not_recomputed():
    calls = []

    def f(x):
        calls.append(x)
        return x ** 3 - 2.0

    x0 = bracketed_root(f, 0.0, 3.0)
    n0 = len(calls)
    calls.clear()
    x1 = bracketed_root(f, 0.0, 3.0, f_lo=-2.0, f_hi=25.0)
    assert x1 == x0 and len(calls) == n0 - 2 and 0.0 not in calls and 3.0 not in calls


def test_smooth_simple_roots_take_few_evaluations():
    """Brent's interpolation converges superlinearly on smooth simple roots without stepping
    the far bracket end (the previous interpolation/bisection alternation took 19–29 here)."""
    import random

    rng = random.Random(1)
    worst = 0
    for _ in range(200):
        c = rng.uniform(0.5, 2.0)
        lo, hi = c - rng.uniform(0.01, 5.0), c + rng.uniform(0.01, 5.0)
        for f in (lambda x: (x - c) * (1 + (x - c) ** 2) + 0.3 * (x - c) ** 2,
                  lambda x: math.expm1(5 * (x - c))):
            calls = []
            x = bracketed_root(lambda t: calls.append(t) or f(t), lo, hi)
            assert abs(x - c) <= 2 * EPS * c
            worst = max(worst, len(calls))
    assert worst <= 20, worst


def test_critical_point_roots_take_few_evaluations():
    from contact_fmu import theory

    for w in (1e-6, 0.05, 1.0, 100.0, 1e5):
        for f, bracket in ((lambda a: theory.branch(a, w).dP, theory._bracket_sign),
                           (lambda a: theory.branch(a, w).ddelta, theory._bracket_sign)):
            lo, hi, flo, fhi = bracket(f, theory._guess(w))
            calls = []
            bracketed_root(lambda a: calls.append(a) or f(a), lo, hi, f_lo=flo, f_hi=fhi)
            assert len(calls) <= 12, (w, len(calls))

"""The native core (contact_fmu/native/kernel.c) at subnormal and near-subnormal inputs,
bit for bit with the Python law: the branch of Kernel.eval below ã = 2^-511 (where ã² is
subnormal; tests/test_law_subnormal.py) is written alike in both, and so are its outputs."""

from __future__ import annotations

import pytest

from test_law_subnormal import CONTROLS, PARAMS, TINY, X_HAT, make
from test_native_machine import run_both


@pytest.fixture(scope="module")
def core(native_core):
    return native_core                  # built once per session (tests/conftest.py)


@pytest.mark.parametrize("p", PARAMS, ids=lambda p: f"R{p[0]:g}-s{p[2]:g}-W{p[3]:g}")
@pytest.mark.parametrize("control,k_hat", CONTROLS, ids=lambda v: str(v))
def test_tiny_inputs_are_python_bit_for_bit(core, p, control, k_hat):
    """A walk up through the inputs of test_law_subnormal (in input scales, and the SI
    5e-324, 1e-323, 1e-320 of the fuzz finding), back down and, W > 0, mirrored below the
    touch: every output and event by bits, both jkr_fast_path settings."""
    law = make(p, control, k_hat)
    scale = 1.0 / law._in_scale
    xs = sorted({X * scale for X in X_HAT} | {TINY, 2 * TINY, 1e-320})
    walk = xs + xs[::-1] + ([-x for x in xs] if p[3] > 0.0 else [])
    R, mu, sigma, W, nu = p
    for jkr in (True, False):
        d = dict(R=R, mu=mu, sigma=sigma, W=W, nu=nu, control=control, jkr_fast_path=jkr)
        if k_hat is not None:
            d["k_support"] = law.support_stiffness
        run_both(core, d, walk)

"""Tests of the β-table evaluator (contact_fmu.tables) and its generator.

Reference values come from the accurate solver (contact_fmu.hertz.solve) at off-grid β,
from exact limits (19), (22), (24), (25) and the derived next-order constants, from
identities ((28b): Λ = φ + βφ') and from finite differences of the evaluator itself —
never from the paper's fits.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from contact_fmu.hertz import generate_tables as gen
from contact_fmu import tables
from contact_fmu.tables import HertzValues, TableFileError, hertz_values

FIELDS = HertzValues._fields
VALUE_RTOL = 1e-9    # the tables' accuracy goal: values within 1e-9 of the solver (relative)

# Relative tolerance of the β-derivatives against the solver, per β range: the goal 1e-9
# where the solver's own derivatives are that consistent; elsewhere the level of the
# solver's derivative noise (its derivatives at nearby β, or at n = 14 vs 18, differ by
# this much: see tables/README.md, "Accuracy").  (β_lo, β_hi, dP/dδ/dφ, dΛ)
DERIV_RTOL = [
    (1e-8, 1e-7, 3e-6, 3e-6),
    (1e-7, 1e-6, 5e-7, 5e-7),
    (1e-6, 1e-5, 1e-7, 3e-7),
    (1e-5, 1e-4, 1e-8, 3e-8),
    (1e-4, 1e-3, 1e-9, 1e-8),
    (1e-3, 1e6, 1e-9, 1e-9),
]


def _tolerances(beta):
    for lo, hi, d, dl in DERIV_RTOL:
        if lo <= beta < hi:
            return (VALUE_RTOL, d, VALUE_RTOL, d, VALUE_RTOL, d, VALUE_RTOL, dl)
    raise AssertionError(f"no tolerance for beta={beta}")


def _solver_values(beta: float) -> list[float]:
    row = gen.node_row(beta)
    return [row[c] for c in gen._API_COLUMNS]


def _assert_matches_solver(beta):
    got, ref = hertz_values(beta), _solver_values(beta)
    errs = []
    for f, g, r, tol in zip(FIELDS, got, ref, _tolerances(beta)):
        err = abs(g - r) / abs(r)
        assert err <= tol, f"{f} at beta={beta!r}: table {g!r}, solver {r!r}, rel {err:.2e}"
        errs.append(err)
    return errs


@pytest.fixture(scope="module")
def table():
    return tables.default_table()


# ----------------------------------------------------------------------------------------
# accuracy against the solver
# ----------------------------------------------------------------------------------------

def _offgrid_betas(table, count, seed):
    """Random β strictly between nodes (t in [0.15, 0.85] of an interval)."""
    rng = np.random.default_rng(seed)
    i = rng.integers(0, table.n_int, count)
    t = rng.uniform(0.15, 0.85, count)
    return [float(math.exp(table.x_min + (k + s) * table.h)) for k, s in zip(i, t)]


def test_offgrid_values_and_derivatives_match_solver(table):
    betas = _offgrid_betas(table, 8, seed=11) + [0.1234567, 1.0 / 3.0, 77.7, 4321.0]
    errs = np.array([_assert_matches_solver(b) for b in betas])
    assert errs.max() > 0.0   # the interpolant is not the solver: some error must show


@pytest.mark.parametrize("beta", [7e-7, 2e-7, 3e-8, 1.3e5, 2.7e5, 6.1e5])
def test_tails_match_solver_beyond_the_table(table, beta):
    assert not table.beta_min <= beta <= table.beta_max
    _assert_matches_solver(beta)


def test_derived_asymptotic_constants_agree_with_solver():
    """The fixed tail terms (generate_tables.TAIL_SERIES) against the solver itself."""
    from contact_fmu.hertz import solve
    # β → 0: P̄_H − 1 = −(3/π) β ln β + b_P β + …, δ̄_H − 1 = −(2/π) β ln β + b_δ β + …
    s6, s5 = solve(1e-6), solve(1e-5)
    for attr, a in (("P_H", -3 / math.pi), ("delta_H", -2 / math.pi)):
        q6, q5 = (getattr(s6, attr) - 1) / 1e-6, (getattr(s5, attr) - 1) / 1e-5
        assert (q6 - q5) / math.log(0.1) == pytest.approx(a, rel=1e-3), attr
    # and b_P = (3/2) b_δ + 3/π: the outer first-order problem's load relation
    rel = (s6.P_H - 1) - 1.5 * (s6.delta_H - 1) - (3 / math.pi) * 1e-6
    assert abs(rel) < 1e-4 * (3 / math.pi) * 1e-6
    # β → ∞: P̄_H = 3πβ/4 + 2 + O(ln β/β),  δ̄_H = ln β + ln 2 + ½ − γ + (e₁ ln β + e₂)/β + …
    for b in (1e4, 1e5):
        s = solve(b)
        L = math.log(b)
        assert abs(s.P_H - 0.75 * math.pi * b - 2.0) * b / L < 2.0
        asym = L + gen.D0_DELTA + (gen.E1_DELTA * L + gen.E2_DELTA) / b
        assert abs(s.delta_H - asym) < 1e3 * L ** 2 / b ** 2
    assert gen.E1_DELTA == pytest.approx(8 / (3 * math.pi))


def test_nodes_reproduce_stored_solver_data(table):
    """The interpolant passes through every node (values and derivatives)."""
    nodes = table.nodes
    v = table.values(nodes[:, 0])
    for f, c in zip(FIELDS, gen._API_COLUMNS):
        np.testing.assert_allclose(getattr(v, f), nodes[:, c], rtol=1e-12, atol=0, err_msg=f)


# ----------------------------------------------------------------------------------------
# limits, identities, continuity
# ----------------------------------------------------------------------------------------

def test_beta_zero_is_exactly_hertz_and_derivatives_are_the_limits(table):
    v = hertz_values(0.0)
    assert (v.P_H, v.delta_H, v.phi, v.Lambda) == (1.0, 1.0, 1.0, 1.0)
    tiny = hertz_values(1e-200)       # β ln β terms: derivatives grow like ln β
    for f in ("dP_H", "ddelta_H", "dphi", "dLambda"):
        d0, dt = getattr(v, f), getattr(tiny, f)
        assert math.isinf(d0) and math.copysign(1.0, d0) == math.copysign(1.0, dt), f
        # growing like ln β: ten times the decades, several times the derivative
        assert abs(dt) > 3.0 * abs(getattr(hertz_values(1e-20), f)), f
    for f in ("P_H", "delta_H", "phi", "Lambda"):
        assert abs(getattr(tiny, f) - 1.0) < 1e-195


def test_small_beta_has_the_beta_log_beta_term(table):
    """P̄_H − 1 is not linear in β: (P̄_H − 1)/β varies like ln β (the boundary layer at the contact edge; DESIGN.md)."""
    a = [(hertz_values(b).P_H - 1.0) / b for b in (1e-7, 1e-6, 1e-5)]
    slope1, slope2 = a[1] - a[0], a[2] - a[1]
    assert abs(slope1) > 0.1 and abs(slope2 - slope1) < 1e-2 * abs(slope1)


def test_large_beta_limits_22_24_25(table):
    g = 0.57721566490153286
    for b in (1e7, 1e9):
        v = hertz_values(b)
        L = math.log(b)
        assert v.P_H - 0.75 * math.pi * b == pytest.approx(2.0, abs=1e-3)          # (22)
        assert v.delta_H - L == pytest.approx(math.log(2) + 0.5 - g, abs=1e-4)    # (24)
        assert v.phi * math.pi * b / (2 * L + 2 * math.log(2) - 2 * g) == pytest.approx(1, abs=1e-4)
        assert v.dP_H == pytest.approx(0.75 * math.pi, rel=1e-8)
        assert v.Lambda > 0.0


@pytest.mark.parametrize("beta", [1e149, 1e151, 1e250, 1.7e308, float(np.finfo(float).max)])
def test_huge_beta_has_no_nan_and_keeps_lambda(beta):
    """Up to the largest float: Λ → 2/(πβ) (it is not lost to the underflow of φ')."""
    v = hertz_values(beta)
    assert not any(math.isnan(x) for x in v)
    assert v.Lambda * math.pi * beta / 2 == pytest.approx(1.0, rel=1e-12)
    L = math.log(beta)
    assert v.phi * math.pi * beta / (2 * (L + math.log(2) - 0.5772156649015329)) == \
        pytest.approx(1.0, rel=1e-12)
    assert v.P_H == math.inf or v.P_H == pytest.approx(0.75 * math.pi * beta, rel=1e-12)
    vec = hertz_values(np.array([beta]))
    assert all(getattr(vec, f)[0] == getattr(v, f) for f in FIELDS)


def test_lambda_is_phi_plus_beta_dphi_everywhere(table):
    betas = np.logspace(-7, 7, 301)
    v = table.values(betas)
    np.testing.assert_allclose(v.Lambda, v.phi + betas * v.dphi, rtol=2e-9)
    assert np.all(v.Lambda > 0.0)
    assert np.all(np.diff(v.P_H) > 0) and np.all(np.diff(v.delta_H) > 0)


def test_derivatives_are_derivatives_of_the_values(table):
    """Central differences in x = ln β of the evaluator agree with its derivatives."""
    x = np.linspace(math.log(1e-6), math.log(1e6), 97) + 0.0123
    hx = 1e-4
    plus, minus = table.values(np.exp(x + hx)), table.values(np.exp(x - hx))
    v = table.values(np.exp(x))
    for f in ("P_H", "delta_H", "phi", "Lambda"):
        fd = (getattr(plus, f) - getattr(minus, f)) / (2 * hx) / np.exp(x)
        np.testing.assert_allclose(getattr(v, "d" + f if f != "delta_H" else "ddelta_H"),
                                   fd, rtol=1e-6, err_msg=f)


@pytest.mark.parametrize("end", ["beta_min", "beta_max", "eval_beta_min", "eval_beta_max"])
def test_continuous_where_the_tails_join(table, end):
    """Solver nodes → tabulated tail series (beta_min/max) → series (eval_beta_min/max)."""
    b = getattr(table, end)
    lo, hi = table.values(b * (1 - 1e-13)), table.values(b * (1 + 1e-13))
    for f, a, c in zip(FIELDS, lo, hi):
        assert abs(a - c) <= 1e-11 * abs(a), f"{f} jumps at {end}: {a!r} vs {c!r}"


def test_tabulated_tails_reproduce_the_series(table):
    """Between the solver nodes and eval_beta_min/max the series are interpolated."""
    rng = np.random.default_rng(4)
    for series, lo, hi in ((table.small, table.eval_beta_min, table.beta_min),
                           (table.large, table.beta_max, table.eval_beta_max)):
        b = np.exp(rng.uniform(math.log(lo), math.log(hi), 400))
        got = np.array(table.values(b))
        ref = np.array(table._from_series(series, b, np.log(b)))
        err = np.abs(got - ref) / np.abs(ref)
        assert err[[0, 2, 4, 6]].max() < 1e-10          # values
        assert err[[1, 3, 5, 7]].max() < 1e-8           # derivatives


def test_scalar_and_vector_paths_agree(table):
    betas = np.concatenate([[0.0], np.logspace(-8, 8, 40), [table.beta_min, table.beta_max]])
    vec = hertz_values(betas)
    assert all(isinstance(a, np.ndarray) and a.shape == betas.shape for a in vec)
    for k, b in enumerate(betas):
        s = hertz_values(float(b))
        assert all(type(a) is float for a in s)
        for f, a in zip(FIELDS, s):
            assert a == pytest.approx(getattr(vec, f)[k], rel=1e-13, abs=0) or \
                (math.isinf(a) and a == getattr(vec, f)[k]), (f, b)
    grid = hertz_values(betas[1:].reshape(6, 7))
    assert grid.P_H.shape == (6, 7)
    assert hertz_values(np.float64(0.5)) == hertz_values(0.5) == hertz_values(1 / 2)
    assert hertz_values(2) == hertz_values(2.0)


# ----------------------------------------------------------------------------------------
# errors
# ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("bad", [float("nan"), -1e-3, -0.0 - 5, float("inf"), "abc", None])
def test_bad_beta_raises_valueerror_naming_it(bad):
    with pytest.raises(ValueError, match="beta"):
        hertz_values(bad)


def test_bad_beta_in_an_array_is_named():
    with pytest.raises(ValueError, match=r"-2\.5"):
        hertz_values(np.array([0.1, -2.5, 3.0]))
    with pytest.raises(ValueError, match="nan"):
        hertz_values([1.0, float("nan")])


def test_missing_table_names_file_and_command(tmp_path):
    missing = tmp_path / "hertz_tables.json"
    with pytest.raises(TableFileError) as exc:
        tables.load(missing)
    assert str(missing) in str(exc.value) and "contact-fmu tables" in str(exc.value)


def test_missing_default_table_is_an_error_not_a_fallback(tmp_path, monkeypatch):
    monkeypatch.setattr(tables, "default_table_path", lambda: tmp_path / "gone.json")
    monkeypatch.setattr(tables, "_default", None)
    monkeypatch.setattr(tables, "_scalar", tables._load_then_scalar)
    with pytest.raises(TableFileError, match="gone.json"):
        hertz_values(0.3)
    with pytest.raises(TableFileError, match="contact-fmu tables"):
        hertz_values(np.array([0.3]))


@pytest.mark.parametrize("damage", ["digit", "truncate", "not-json", "version", "shape"])
def test_corrupted_table_is_detected(tmp_path, damage):
    text = tables.default_table_path().read_text(encoding="utf-8")
    doc = json.loads(text)
    path = tmp_path / "hertz_tables.json"
    if damage == "digit":        # a silently edited number: caught by the checksum
        i = text.index('"nodes"') + 200
        j = next(k for k in range(i, len(text)) if text[k] in "123456789")
        text = text[:j] + ("2" if text[j] != "2" else "3") + text[j + 1:]
    elif damage == "truncate":
        text = text[: len(text) // 2]
    elif damage == "not-json":
        text = "\x00\x01 garbage"
    elif damage == "version":    # valid checksum, unknown layout
        doc["format_version"] = 999
        text = gen.dumps(doc)
    elif damage == "shape":      # valid checksum, a node row too short
        doc["nodes"][3] = doc["nodes"][3][:-1]
        text = gen.dumps(doc)
    path.write_text(text, encoding="utf-8")
    with pytest.raises(TableFileError) as exc:
        tables.load(path)
    assert str(path) in str(exc.value) and "contact-fmu tables" in str(exc.value)


# ----------------------------------------------------------------------------------------
# the committed table file, the generator and the check
# ----------------------------------------------------------------------------------------

def test_committed_table_has_provenance_and_is_small():
    path = tables.default_table_path()
    doc = tables.read_table(path)
    assert path.stat().st_size < 1_000_000
    assert doc["note"].startswith("generated by contact_fmu.hertz.generate_tables — do not edit")
    prov = doc["provenance"]
    for key in ("command", "package_version", "method", "resolution_n", "generator"):
        assert key in prov
    assert prov["method"] == "accurate" and prov["command"].startswith("contact-fmu tables")
    # the committed bytes are exactly what the serializer makes of the document
    assert path.read_text(encoding="utf-8") == gen.dumps(doc)


@pytest.fixture(scope="module")
def small_table(tmp_path_factory):
    """A small table (two decades, 3 nodes per decade) generated twice."""
    out = [tmp_path_factory.mktemp(f"gen{k}") for k in range(2)]
    for d in out:
        assert gen.main(["--out", str(d), "--decades", "-1", "1", "--per-decade", "3",
                         "--tail-points", "2", "--no-progress"]) == 0
    return [d / tables.TABLE_FILE for d in out]


def test_generation_is_deterministic_and_atomic(small_table):
    a, b = small_table
    assert a.read_bytes() == b.read_bytes()
    assert not [p for p in a.parent.iterdir() if p.name.startswith(".")]   # no temp left
    doc = tables.read_table(a)
    assert doc["grid"]["n_nodes"] == 7
    assert "--per-decade 3" in doc["provenance"]["command"]


def test_small_table_is_usable_and_checks(small_table):
    t = tables.load(small_table[0])
    v = t.values(0.5)
    ref = _solver_values(0.5)
    assert v.P_H == pytest.approx(ref[0], rel=1e-6)     # coarse grid: still close
    res = gen.check(small_table[0], points=2, rtol=1.0, drtol=1.0, progress=False)
    assert res["ok"] and res["points"] == 2


def test_check_fails_on_a_wrong_table(small_table, tmp_path):
    doc = tables.read_table(small_table[0])
    for row in doc["nodes"]:
        row[1] *= 1.0 + 1e-6            # P̄_H off by 1e-6 everywhere, checksum re-made
    bad = gen.write_document(doc, tmp_path / tables.TABLE_FILE)
    res = gen.check(bad, points=2, rtol=1e-9, progress=False)
    assert not res["ok"]
    err, field, _, kind = res["worst_value"]
    assert err > 1e-7 and field == "P_H" and kind == "node"


def test_check_of_the_committed_table_on_a_few_points():
    res = gen.check(None, points=4, seed=3, progress=False)
    assert res["ok"], (res["worst_value"], res["worst_derivative"], res["nodes"])
    assert res["points"] == 4
    nodes = res["nodes"]
    assert nodes["checked"] == 2 and nodes["ok"]
    assert set(nodes["columns"]) == set(tables.NODE_COLUMNS) - {"beta"}
    if _like_the_generating_machine(tables.read_table(None)["provenance"]):
        # same numpy, scipy and C library on x86-64 with FMA: the same bits
        assert nodes["identical"] == nodes["checked"], nodes


def _like_the_generating_machine(prov) -> bool:
    import platform

    import scipy
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as feats
    except ImportError:  # pragma: no cover - other numpy layouts
        return False
    return (prov.get("numpy_version") == np.__version__
            and prov.get("scipy_version") == scipy.__version__
            and prov.get("libc") == " ".join(platform.libc_ver()).strip()
            and platform.machine() in ("x86_64", "AMD64") and bool(feats.get("FMA3")))


def test_node_agreement_bounds():
    """The cross-machine guarantee per column (measured spreads are ≤ 1/4 of these)."""
    assert gen.node_agreement("P_H", 1e-6) == gen.node_agreement("Lambda", 1e5) == 1e-10
    assert gen.node_agreement("dP_H", 1.0) == 1e-9
    assert gen.node_agreement("dLambda", 1e-6) == pytest.approx(3e-7)
    assert gen.node_agreement("d3delta_H", 1e5) == 2e-9
    assert gen.node_agreement("d2P_H", 1e5) == pytest.approx(0.3)     # P̄_H'' ~ 1e-14 there
    with pytest.raises(ValueError, match="beta"):
        gen.node_agreement("beta", 1.0)


def test_check_flags_a_node_column_beyond_its_guarantee(small_table, tmp_path):
    """Only d3δ̄_H of the nodes is off (by 1e-6, > 2e-9): the off-grid tolerances are
    wide open, so the per-column node comparison alone must fail the check."""
    doc = tables.read_table(small_table[0])
    col = tables.NODE_COLUMNS.index("d3delta_H")
    for row in doc["nodes"]:
        row[col] *= 1.0 + 1e-6
    bad = gen.write_document(doc, tmp_path / tables.TABLE_FILE)
    res = gen.check(bad, points=4, rtol=1.0, drtol=1.0, progress=False)
    assert not res["ok"] and not res["nodes"]["ok"] and res["nodes"]["identical"] == 0
    err, beta, bound = res["nodes"]["columns"]["d3delta_H"]
    assert err == pytest.approx(1e-6, rel=1e-3) and err > bound
    others = {k: v for k, v in res["nodes"]["columns"].items() if k != "d3delta_H"}
    assert all(e <= b for e, _, b in others.values())


def test_lstsq_fixed_matches_lapack():
    rng = np.random.default_rng(2)
    A = rng.standard_normal((74, 6)) * np.geomspace(1.0, 1e-5, 6)
    y = rng.standard_normal(74)
    np.testing.assert_allclose(gen.lstsq_fixed(A, y), np.linalg.lstsq(A, y, rcond=None)[0],
                               rtol=1e-9)
    with pytest.raises(ValueError, match="rows"):
        gen.lstsq_fixed(A[:3], y[:3])

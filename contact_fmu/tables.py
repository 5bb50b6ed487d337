"""Evaluator of the Hertz-like factors P̄_H, δ̄_H, φ, Λ at any β ≥ 0 (Hui et al. 2015, section 3).

Hui et al. (2015), section 3: the Hertz-like load and displacement (17a,b) are

    P_H = (16 μ a³ / 3R) P̄_H(β),    δ_H = (a²/R) δ̄_H(β),    β = σ / (2 μ a)   (15d),

and the compliance φ (18b) and Λ = φ + β dφ/dβ (28b) follow from them.  All four are
dimensionless functions of the elasto-capillary number β; every derivative returned here
is d/dβ.

The values come from the committed table ``tables/hertz_tables.json`` (installed as
``contact_fmu.data``), made by :mod:`contact_fmu.hertz.generate_tables` from the accurate solver
:mod:`contact_fmu.hertz` on a uniform grid in x = ln β (β from 1e-6 to 1e5, 16 nodes per
decade; see tables/README.md for how it was made and how accurate it is).  Between the
nodes, degree-7 local Hermite–Birkhoff polynomials in x interpolate

* P̄_H, δ̄_H, φ from f, f_x, f_xx at both ends of the interval and f at the two
  neighbouring nodes, and — separately — their x-derivatives from f_x, f_xx, f_xxx (for φ:
  φ_x, φ_xx at four nodes), all from the solver's exact β-derivatives by the chain rule;
* Λ = φ + φ_x and Λ_x = φ_x + φ_xx, i.e. (28b) exactly (Λ_xx would need a fourth
  β-derivative of P̄_H, δ̄_H, which the solver does not provide).

Outside the nodes: asymptotic series Σ c β^k (ln β)^j stored in the file, with

* β → 0:  P̄_H = 1 − (3/π) β ln β + b_P β + …,  δ̄_H = 1 − (2/π) β ln β + b_δ β + …  (19),
  the β ln β terms of the contact-edge boundary layer;
* β → ∞:  P̄_H = 3πβ/4 + 2 + O(ln β/β)  (22),
  δ̄_H = ln β + ln 2 + 1/2 − γ + (8/(3π) ln β + e₂)/β + …  (24),
  from which φ → (2 ln β + 2 ln 2 − 2γ)/(πβ) (25) and Λ → 2/(πβ) follow by (18b), (28b);

fitted further terms, and junction terms that make f … f''' equal to the end node's, so
that all eight outputs are continuous.  For speed the series are tabulated at load on
the same grid for ``TAIL_GRID_DECADES`` more decades on each side; beyond that they are
evaluated directly, and above ``HUGE_BETA`` only the leading terms are kept.

At β = 0 the factors are exactly 1 (Hertz); the derivatives returned there are the
limits β → 0⁺, which are infinite because of the β ln β terms: dP̄_H/dβ = dδ̄_H/dβ = +∞,
dφ/dβ = dΛ/dβ = −∞ (all grow like |ln β|; β·d/dβ → 0).

Loading the file and evaluating at a float β are plain Python: the FMU runs inside the
host's Python, which need not have NumPy (and a C host's Py_Finalize aborts once NumPy was
imported).  NumPy is imported only for array β, and the vector path's coefficient arrays
are made from the scalar path's rows, float for float.
"""

from __future__ import annotations

import hashlib
import json
import math
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any, NamedTuple

#: Name of the table file inside the ``contact_fmu.data`` package (top-level ``tables/``).
TABLE_FILE = "hertz_tables.json"
#: The command that regenerates the table file.
REGENERATE_COMMAND = "contact-fmu tables"
#: Version of the table layout understood by this module.
FORMAT_VERSION = 1
#: Decades beyond each end of the table over which the tail series are tabulated at load.
TAIL_GRID_DECADES = 6
#: Above this β only the leading terms are kept (the others are < 1e-147 relative).
HUGE_BETA = 1e150
#: SHA-256 (:func:`_payload_digest`) of the table this code goes with: the default table
#: (the one the law reads) is refused unless it has exactly this digest, so that an edit
#: whose checksum was recomputed is refused too.  tests/test_tables.py checks that it is
#: the committed ``tables/hertz_tables.json``'s; a deliberately regenerated table needs the
#: new digest here (``contact-fmu tables`` prints it).  The FMU build pins the table it
#: bundles the same way (contact_fmu/fmu/build.py).
TABLE_SHA256 = "92070ef1e304936e8d80f4846fc329ee4509d5f8d5d0979becf2aa6d391273e5"

#: Columns of the node array in the table file (derivatives are d^k/dβ^k).
NODE_COLUMNS = (
    "beta",
    "P_H", "dP_H", "d2P_H", "d3P_H",
    "delta_H", "ddelta_H", "d2delta_H", "d3delta_H",
    "phi", "dphi", "d2phi",
    "Lambda", "dLambda",
)
_COL = {name: k for k, name in enumerate(NODE_COLUMNS)}


class HertzValues(NamedTuple):
    """Hertz-like factors at one β (all dimensionless; derivatives are d/dβ)."""

    P_H: float
    dP_H: float
    delta_H: float
    ddelta_H: float
    phi: float
    dphi: float
    Lambda: float
    dLambda: float


class TableFileError(OSError):
    """The β-table file is missing, unreadable or corrupted."""


# ----------------------------------------------------------------------------------------
# φ (18b) and Λ (28b) from the β-derivatives of P̄_H and δ̄_H (works on floats and arrays)
# ----------------------------------------------------------------------------------------

def compliance_scaled(beta, P, D):
    """φ, φ', βφ'', Λ, Λ' from g_m = β^{m−1} f^{(m)} of f = P̄_H, δ̄_H (overflow-free form).

    Same as :func:`compliance_from_derivatives` but takes (f, f', βf'', β²f''') so that
    nothing overflows or loses precision as β → 0 (where f'' ~ 1/β, f''' ~ 1/β²).
    """
    b = beta
    num = D[0] - 0.5 * b * D[1]
    num1 = 0.5 * (D[1] - D[2])                     # N'
    bnum2 = -0.5 * D[3]                            # β N''
    den = P[0] - b * P[1] / 3.0
    den1 = (2.0 * P[1] - P[2]) / 3.0               # D'
    bden2 = (P[2] - P[3]) / 3.0                    # β D''
    phi = num / den
    q = (num1 - phi * den1) / den                  # φ'
    # φ'' from (N − φ D)'' = 0:  N'' − φ'' D − 2 φ' D' − φ D'' = 0  (times β)
    bq2 = (bnum2 - 2.0 * q * b * den1 - phi * bden2) / den
    return phi, q, bq2, phi + b * q, 2.0 * q + bq2


def compliance_from_derivatives(beta, P, D):
    """φ, φ', φ'', Λ, Λ' from P̄_H and δ̄_H and their first three β-derivatives.

    Implements (18b) φ = (δ̄_H − β δ̄_H'/2) / (P̄_H − β P̄_H'/3) and (28b) Λ = φ + β φ',
    differentiated exactly.

    Parameters
    ----------
    beta : float or ndarray
        Elasto-capillary number β = σ/(2μa) [1], > 0.
    P, D : sequences of four floats or ndarrays
        (f, f', f'', f''') for f = P̄_H and f = δ̄_H [1], derivatives with respect to β.

    Returns
    -------
    tuple
        (φ, dφ/dβ, d²φ/dβ², Λ, dΛ/dβ), dimensionless.
    """
    b = beta
    g = lambda f: (f[0], f[1], b * f[2], b * b * f[3])  # noqa: E731
    phi, q, bq2, lam, dlam = compliance_scaled(b, g(P), g(D))
    return phi, q, bq2 / b, lam, dlam


# ----------------------------------------------------------------------------------------
# Interpolation on the uniform x = ln β grid
# ----------------------------------------------------------------------------------------

def _basis_inverse(conditions) -> tuple[tuple[float, ...], ...]:
    """Inverse of the matrix mapping the coefficients of Σ c_k t^k (k ≤ 7) to the data.

    ``conditions`` lists (node offset t, derivative order) pairs, eight of them, with
    integer t: the matrix, entries k!/(k − m)! t^{k−m}, is then an integer matrix.

    Returns
    -------
    tuple of tuples of float
        The rows of the inverse, each entry the correctly rounded float of the exact
        rational (the denominators are small, ≤ 216 here, so many entries are exact).

    Notes
    -----
    Gauss–Jordan elimination in Python integers, without division (a row is replaced by
    pivot·row − factor·pivot_row and reduced by its gcd), so every step is exact; each row
    ends as d_r·e_r | d_r·(row r of the inverse) and the last step is one int/int true
    division, which Python rounds correctly.  Exact rather than floating-point elimination
    so that the result does not depend on a LAPACK build, and in integers rather than
    :class:`fractions.Fraction` because it is ~10× cheaper (this runs at import).
    """
    n = len(conditions)
    aug = [[math.perm(k, m) * t ** (k - m) if k >= m else 0 for k in range(n)]
           + [int(r == c) for c in range(n)] for r, (t, m) in enumerate(conditions)]
    for col in range(n):
        p = next((r for r in range(col, n) if aug[r][col]), None)
        if p is None:
            raise ValueError(f"interpolation conditions {conditions!r} are not unisolvent")
        aug[col], aug[p] = aug[p], aug[col]
        prow = aug[col]
        piv = prow[col]
        for r in range(n):
            f = aug[r][col]
            if r != col and f:
                row = [piv * x - f * y for x, y in zip(aug[r], prow)]
                g = math.gcd(*row)
                aug[r] = [x // g for x in row]
    return tuple(tuple(x / aug[r][r] for x in aug[r][n:]) for r in range(n))


# Local interpolation patterns on [x_i, x_{i+1}] (t = (x − x_i)/h): (node offset, d^m/dt^m).
# "C2": g, g', g'' at both ends and g at the two neighbouring nodes (C² overall, error
#       O(h⁸)) — for g = P̄_H, δ̄_H, φ and for g = the x-derivatives of P̄_H, δ̄_H, whose
#       next two x-derivatives are known at the nodes;
# "C1": g, g' at four nodes i−1 … i+2 (C¹ overall, error O(h⁸)) — for g = φ_x, whose
#       second derivative would need a fourth β-derivative of P̄_H, δ̄_H.
# At the first/last interval the outer neighbour is replaced by one on the inner side.
PATTERNS = {
    "C2": ([(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2), (-1, 0), (2, 0)],
           [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2), (2, 0), (3, 0)],
           [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2), (-1, 0), (-2, 0)]),
    "C1": ([(0, 0), (0, 1), (1, 0), (1, 1), (-1, 0), (-1, 1), (2, 0), (2, 1)],
           [(0, 0), (0, 1), (1, 0), (1, 1), (2, 0), (2, 1), (3, 0), (3, 1)],
           [(0, 0), (0, 1), (1, 0), (1, 1), (-1, 0), (-1, 1), (-2, 0), (-2, 1)]),
}
_INVERSES = {name: tuple(_basis_inverse(p) for p in pats) for name, pats in PATTERNS.items()}
DEGREE = 7


def _local_columns(derivs, h: float, pattern: str) -> list[list[float]]:
    """:func:`local_coefficients` in plain Python floats, by coefficient.

    Returns eight lists (c_0 … c_7), each with one float per interval (n − 1 of them).
    Worked by coefficient (one comprehension per row of the inverse, over all intervals at
    once) because that keeps the per-element Python overhead of the load small; each c_r
    is Σ_k inv[r][k]·data_k summed in the order k = 1 … 7 (the datum k = 0 is 0, below).
    """
    scaled = [[float(v) * h ** m for v in d] for m, d in enumerate(derivs)]
    n = len(scaled[0])
    if n < 4:
        raise ValueError(f"the table needs at least 4 nodes, got {n}")
    if any(len(d) != n for d in scaled):
        raise ValueError("the derivative columns differ in length")
    mid, first, last = PATTERNS[pattern]
    inv_mid, inv_first, inv_last = _INVERSES[pattern]

    # The constant f(x_i) is taken out of the value data before the solve and put back into
    # c_0: constants map to (1, 0, …, 0) exactly, and this keeps the roundoff of the large
    # entries of the inverse from swamping small derivatives (e.g. P̄_H − 1 ~ β ln β).
    # The first condition is always f(x_i) itself, whose datum is then exactly 0: it is
    # left out of the sums, and each c_r is one comprehension over the other seven data.
    def solve(inverse, pattern, lo, hi):       # the intervals lo … hi − 1 (bases)
        if len(pattern) != DEGREE + 1 or tuple(pattern[0]) != (0, 0):
            raise ValueError(f"pattern {pattern!r} must be 8 conditions starting with (0, 0)")
        f0 = scaled[0][lo:hi]
        data = []
        for off, m in pattern[1:]:
            col = scaled[m][lo + off:hi + off]
            data.append([v - c for v, c in zip(col, f0)] if m == 0 else col)
        out = []
        for r, weights in enumerate(inverse):
            w1, w2, w3, w4, w5, w6, w7 = w = weights[1:]
            nonzero = [k for k in range(7) if w[k] != 0.0]
            if not nonzero:
                acc = [0.0] * (hi - lo)
            elif len(nonzero) == 1:     # the rows of f, f', f''/2 at t = 0
                wk, col = w[nonzero[0]], data[nonzero[0]]
                acc = [wk * v for v in col]
            else:
                acc = [w1 * v1 + w2 * v2 + w3 * v3 + w4 * v4 + w5 * v5 + w6 * v6 + w7 * v7
                       for v1, v2, v3, v4, v5, v6, v7 in zip(*data)]
            if r == 0:
                acc = [a + c for a, c in zip(acc, f0)]
            out.append(acc)
        return out

    parts = (solve(inv_first, first, 0, 1), solve(inv_mid, mid, 1, n - 2),
             solve(inv_last, last, n - 2, n - 1))
    return [a + b + c for a, b, c in zip(*parts)]


def local_coefficients(derivs, h: float, pattern: str):
    """Per-interval coefficients c_k of Σ_{k≤7} c_k t^k, t = (x − x_i)/h ∈ [0, 1].

    Parameters
    ----------
    derivs : sequence of sequences of float
        (g, dg/dx, d²g/dx²) at the n uniform nodes (the last is not used by "C1").
    h : float
        Node spacing in x.
    pattern : {"C2", "C1"}
        Which data the local polynomial interpolates, see ``PATTERNS``.

    Returns
    -------
    ndarray, shape (n − 1, 8)
        The same floats as the evaluator's plain-Python rows (:func:`_local_columns`);
        NumPy is imported only here, for the array.
    """
    import numpy as np
    return np.array(list(zip(*_local_columns(derivs, h, pattern))), dtype=float)


# ----------------------------------------------------------------------------------------
# Asymptotic series  f = Σ c β^k (ln β)^j
# ----------------------------------------------------------------------------------------

def _exponent(k) -> float:
    """Exponents of β are multiples of 1/2 (half-integer powers come from edge layers)."""
    k = float(k)
    if not math.isfinite(k) or 2.0 * k != round(2.0 * k):
        raise ValueError(f"series exponent must be a multiple of 1/2, got {k!r}")
    return k


def _series_derivative(terms):
    """d/dβ of Σ c β^k L^j (L = ln β): each term gives c β^{k−1} (k L^j + j L^{j−1})."""
    acc: dict[tuple[float, int], float] = {}
    for k, j, c in terms:
        if k:
            acc[(k - 1, j)] = acc.get((k - 1, j), 0.0) + c * k
        if j:
            acc[(k - 1, j - 1)] = acc.get((k - 1, j - 1), 0.0) + c * j
    return [(k, j, c) for (k, j), c in sorted(acc.items()) if c != 0.0]


def _limit_at_zero(terms) -> float:
    """lim β → 0⁺ of Σ c β^k L^j (L = ln β → −∞): ±inf, a constant, or 0."""
    acc: dict[tuple[float, int], float] = {}
    for k, j, c in terms:
        acc[(k, j)] = acc.get((k, j), 0.0) + c
    live = [(k, -j, c) for (k, j), c in acc.items() if abs(c) > 1e-13 * max(1.0, abs(c))]
    if not live:
        return 0.0
    k, mj, c = min(live)            # smallest power of β, then highest power of L
    if k > 0:
        return 0.0
    if k == 0 and mj == 0:
        return c
    return math.copysign(math.inf, c * (-1.0) ** (-mj))


class _Series:
    """An asymptotic series f = Σ c β^k L^j (L = ln β) and its first three β-derivatives."""

    def __init__(self, terms):
        derivs = [[(_exponent(k), int(j), float(c)) for k, j, c in terms]]
        for _ in range(3):
            derivs.append(_series_derivative(derivs[-1]))
        self.derivs = derivs
        # what is evaluated: g_0 = f and g_m = β^{m−1} f^{(m)} (exponents shifted by m − 1),
        # which neither overflows nor underflows as β → 0 or β → ∞
        self.scaled = [derivs[0]] + [[(k + m - 1, j, c) for k, j, c in derivs[m]]
                                     for m in (1, 2, 3)]
        self.exponents = sorted({k for d in self.scaled for k, _, _ in d})
        self.jmax = max(j for d in derivs for _, j, _ in d)

    def __call__(self, beta, logb):
        """Return (f, f', β f'', β² f''') at β (float or array) given L = ln β."""
        bp = {k: beta ** k for k in self.exponents}
        lp = [1.0]
        for _ in range(self.jmax):
            lp.append(lp[-1] * logb)
        out = []
        for d in self.scaled:
            s = 0.0
            for k, j, c in d:
                s = s + c * bp[k] * lp[j]
            out.append(s)
        return out

    def at_points(self, betas, logs):
        """:meth:`__call__` at many β (lists of floats β and ln β), by term over all points.

        The same operations in the same order as :meth:`__call__` at each point (so the
        results are bit for bit those of the per-point calls), arranged as one comprehension
        per term because the table load tabulates the tails at ~200 points.
        """
        n = len(betas)
        bp = {k: [b ** k for b in betas] for k in self.exponents}
        lp = [[1.0] * n]
        for _ in range(self.jmax):
            lp.append([p * g for p, g in zip(lp[-1], logs)])
        out = []
        for d in self.scaled:
            s = [0.0] * n
            for k, j, c in d:
                s = [a + c * p * q for a, p, q in zip(s, bp[k], lp[j])]
            out.append(s)
        return out


# ----------------------------------------------------------------------------------------
# Loading and validating the table file
# ----------------------------------------------------------------------------------------

def _payload_digest(doc: dict) -> str:
    """SHA-256 of the canonical JSON of everything in the document except the digest."""
    body = {k: v for k, v in doc.items() if k != "sha256"}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(text.encode("ascii")).hexdigest()


def default_table_path() -> Path:
    """Path of the table file: ``contact_fmu.data/hertz_tables.json`` when installed.

    In a source checkout imported from the repository root (``python -m pytest`` puts it first
    on ``sys.path``), ``contact_fmu.data`` does not exist as a folder: the data package is the
    top-level ``tables/`` mapped by pyproject.toml, so that folder is used.
    """
    try:
        return Path(str(resources.files("contact_fmu.data").joinpath(TABLE_FILE)))
    except ModuleNotFoundError:
        source_tables = Path(__file__).resolve().parent.parent / "tables"
        if (source_tables / "__init__.py").is_file():
            return source_tables / TABLE_FILE
        raise


def _corrupt(path, why: str) -> TableFileError:
    return TableFileError(
        f"β-table file {path} is corrupted or of an unknown layout ({why}); "
        f"regenerate it with `{REGENERATE_COMMAND}`")


def read_table(path: str | Path | None = None,
               expected_sha256: str | None = None) -> dict[str, Any]:
    """Read and validate a β-table file; return its JSON document.

    Parameters
    ----------
    path : path, optional
        The file; default: the installed table (:func:`default_table_path`), which must
        then have the pinned digest :data:`TABLE_SHA256`.
    expected_sha256 : str, optional
        The digest the file must have (default: :data:`TABLE_SHA256` for the default
        table, none for another file).

    Raises
    ------
    TableFileError
        If the file is missing, unreadable, not valid JSON, fails its checksum, its pinned
        digest or its layout checks.  The message names the file and the command that
        regenerates it.
    """
    if path is None:
        path = default_table_path()
        if expected_sha256 is None:
            expected_sha256 = TABLE_SHA256
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise TableFileError(
            f"β-table file {path} not found; generate it with `{REGENERATE_COMMAND}`") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise TableFileError(
            f"cannot read β-table file {path} ({exc}); regenerate it with "
            f"`{REGENERATE_COMMAND}`") from None
    try:
        doc = json.loads(text)
    except ValueError as exc:
        raise _corrupt(path, f"invalid JSON: {exc}") from None
    if not isinstance(doc, dict):
        raise _corrupt(path, "top level is not an object")
    if doc.get("format_version") != FORMAT_VERSION:
        raise _corrupt(path, f"format_version {doc.get('format_version')!r}, "
                             f"expected {FORMAT_VERSION}")
    digest = _payload_digest(doc)
    if doc.get("sha256") != digest:
        raise _corrupt(path, "checksum mismatch: the file was edited or truncated")
    if expected_sha256 is not None and digest != expected_sha256:
        raise TableFileError(
            f"β-table file {path} is not the table this code goes with: its digest "
            f"{digest[:16]}… is not the pinned {expected_sha256[:16]}… (it was edited and "
            f"its checksum recomputed, or made by another `{REGENERATE_COMMAND}` run); "
            "reinstall the package, or pin a deliberately regenerated table in "
            "TABLE_SHA256 (contact_fmu/tables.py)")
    try:
        _validate(doc)
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise _corrupt(path, str(exc) or type(exc).__name__) from None
    return doc


def _validate(doc: dict) -> None:
    grid = doc["grid"]
    if tuple(doc["node_columns"]) != NODE_COLUMNS:
        raise ValueError(f"node columns {doc['node_columns']!r}")
    n = int(grid["n_nodes"])
    nodes = _node_rows(doc["nodes"])
    width = len(NODE_COLUMNS)
    if len(nodes) != n or n < 4 or any(len(row) != width for row in nodes):
        bad = next((len(row) for row in nodes if len(row) != width), width)
        raise ValueError(f"node array of {len(nodes)} rows of {bad} values, "
                         f"expected ({n}, {width})")
    if not all(map(math.isfinite, (v for row in nodes for v in row))):
        raise ValueError("non-finite node value")
    x_min, h = float(grid["x_min"]), float(grid["h"])
    if not all(row[0] > 0.0 and abs(math.log(row[0]) - (x_min + h * i)) <= 1e-12
               for i, row in enumerate(nodes)):
        raise ValueError("node β values do not lie on the grid x_min + i h")
    for side in ("small", "large"):
        t = doc["tails"][side]
        for name in ("P_H", "delta_H"):
            terms = t[name]
            if not terms or any(len(term) != 3 for term in terms):
                raise ValueError(f"tail {side}/{name} terms malformed")
            for i, term in enumerate(terms):
                _check_term(term, f"tail {side}/{name} term {i}")
            _Series(terms)      # what the evaluator will build must build
    if not any(float(k) == 1.0 and int(j) == 0 for k, j, _ in doc["tails"]["large"]["P_H"]):
        raise ValueError("tail large/P_H has no 3πβ/4 term (k = 1, j = 0)")


def _node_rows(nodes) -> list[tuple[float, ...]]:
    """The node array of the file as rows of Python floats (what ``float`` accepts)."""
    return [tuple(map(float, row)) for row in nodes]


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


_MAX_TAIL_EXPONENT = 64
_MAX_TAIL_LOG_POWER = 16


def _check_term(term, where: str) -> None:
    """A tail term [k, j, c] of c β^k (ln β)^j: k a finite multiple of 1/2, j an integer
    ≥ 0, c finite (a checksum-valid file can still hold such a term if it was made by a
    broken generator or re-digested by hand)."""
    k, j, c = term
    if not (_is_number(k) and math.isfinite(k) and 2.0 * k == round(2.0 * k)):
        raise ValueError(f"{where}: exponent k={k!r} is not a finite multiple of 1/2")
    if not (_is_number(j) and j == int(j) and j >= 0):
        raise ValueError(f"{where}: log power j={j!r} is not an integer >= 0")
    # The generator writes |k| ≤ 7 and j ≤ 3; building a series allocates per power, so an
    # absurd power (a corrupted file) must be refused before it exhausts memory.
    if abs(k) > _MAX_TAIL_EXPONENT or j > _MAX_TAIL_LOG_POWER:
        raise ValueError(f"{where}: term β^{k!r} (ln β)^{j!r} is outside the tails' form "
                         f"(|k| ≤ {_MAX_TAIL_EXPONENT}, j ≤ {_MAX_TAIL_LOG_POWER})")
    if not (_is_number(c) and math.isfinite(c)):
        raise ValueError(f"{where}: coefficient c={c!r} is not a finite number")


# ----------------------------------------------------------------------------------------
# The evaluator
# ----------------------------------------------------------------------------------------

def _is_scalar(x) -> bool:
    """Whether :meth:`HertzTable.values` treats x as one number (``np.ndim(x) == 0`` and x
    not an ndarray), decided without importing NumPy for Python numbers.

    Only objects that look like arrays (``__len__`` or ``__array__``: sequences, arrays,
    NumPy scalars, strings) are asked of NumPy, which is then loaded already or needed by
    the vector path anyway; ints and floats (NumPy's float64 is one) never are.
    """
    if isinstance(x, (float, int)) or not (hasattr(x, "__len__") or hasattr(x, "__array__")):
        return True
    import numpy as np
    return np.ndim(x) == 0 and not isinstance(x, np.ndarray)


def _bad_beta(value) -> ValueError:
    return ValueError(
        f"beta must be a finite number >= 0 (beta = σ/(2μa)); got beta={value!r}")


class HertzTable:
    """Evaluator built from one table file: scalar (pure Python) and vectorized paths.

    ``beta_min``, ``beta_max`` delimit the solver-made nodes.  For speed, the tail series
    are tabulated at load on the same x-grid for ``TAIL_GRID_DECADES`` more decades on each
    side (``eval_beta_min``, ``eval_beta_max``), so one interpolant serves the whole range;
    beyond it the series are evaluated directly.  Both joins are at nodes, where the
    interpolant reproduces all eight outputs of the node data exactly.
    """

    def __init__(self, doc: dict[str, Any], path: str | Path | None = None):
        # Everything here is plain Python (lists of floats): the FMU's run time has no
        # NumPy, and the scalar evaluator only needs the rows ``_coef_rows``.  The arrays of
        # the vector path (``coef``, ``_coef_cols``) and ``nodes`` are made from the same
        # floats on first use, so that both paths see bit-identical coefficients.
        self.path = path
        self.doc = doc
        grid = doc["grid"]
        rows = _node_rows(doc["nodes"])
        self._node_rows = rows
        cols = list(zip(*rows))
        b = cols[0]
        h = float(grid["h"])
        self.x_min, self.h = float(grid["x_min"]), h
        self.n_int = len(b) - 1
        self.beta_min, self.beta_max = float(b[0]), float(b[-1])
        col = lambda name: cols[_COL[name]]  # noqa: E731

        tails = doc["tails"]
        self.small = (_Series(tails["small"]["P_H"]), _Series(tails["small"]["delta_H"]))
        self.large = (_Series(tails["large"]["P_H"]), _Series(tails["large"]["delta_H"]))
        self._zero = self._limit_at_zero(tails["small"])
        large = {(float(k), int(j)): float(c) for k, j, c in tails["large"]["P_H"]}
        large_d = {(float(k), int(j)): float(c) for k, j, c in tails["large"]["delta_H"]}
        self._huge_consts = (large[(1.0, 0)], large.get((0.0, 0), 0.0),
                             large_d.get((0.0, 0), 0.0))

        # x-derivatives from the exact β-derivatives (chain rule, x = ln β):
        # f_x = βf',  f_xx = βf' + β²f'',  f_xxx = βf' + 3β²f'' + β³f'''.
        def xd(f, d1, d2, d3=None):
            fx = [bi * g1 for bi, g1 in zip(b, col(d1))]
            fxx = [u + bi * bi * g2 for u, bi, g2 in zip(fx, b, col(d2))]
            if d3 is None:
                return [list(col(f)), fx, fxx]
            fxxx = [u + 3.0 * bi * bi * g2 + bi ** 3 * g3
                    for u, bi, g2, g3 in zip(fx, b, col(d2), col(d3))]
            return [list(col(f)), fx, fxx, fxxx]

        P = xd("P_H", "dP_H", "d2P_H", "d3P_H")
        D = xd("delta_H", "ddelta_H", "d2delta_H", "d3delta_H")
        F = xd("phi", "dphi", "d2phi")
        # tabulated tails: the same x-derivatives from the series
        n_ext = TAIL_GRID_DECADES * int(grid.get("per_decade") or round(math.log(10) / h))
        pad = 2   # extra nodes so that the outermost used intervals have centred stencils
        x_lo = [self.x_min + h * k for k in range(-n_ext - pad, 0)]
        x_hi = [self.x_min + h * k for k in range(len(b), len(b) + n_ext + pad)]
        lo, hi = self._series_xderivs(self.small, x_lo), self._series_xderivs(self.large, x_hi)
        P, D, F = ([lo[i][k] + mid[k] + hi[i][k] for k in range(len(mid))]
                   for i, mid in enumerate((P, D, F)))
        self._x0 = x_lo[pad]
        self._n_int_eval = len(P[0]) - 1 - 2 * pad
        self.eval_beta_min = math.exp(x_lo[pad])
        self.eval_beta_max = math.exp(x_hi[-1 - pad])

        # Values and first derivatives are interpolated separately, each from the exact
        # data for it: the slope of a value interpolant carries the solver's value noise
        # divided by h (and, for df/dβ = f_x/β, by β), which at β ≪ 1 exceeds the noise of
        # the solver's own derivatives.  Λ = φ + φ_x and Λ_x = φ_x + φ_xx exactly (28b),
        # with φ_xx from the derivative of the φ_x interpolant.
        blocks = [
            _local_columns(P[:3], h, "C2"), _local_columns(P[1:], h, "C2"),
            _local_columns(D[:3], h, "C2"), _local_columns(D[1:], h, "C2"),
            _local_columns(F, h, "C2"), _local_columns(F[1:], h, "C1"),
        ]
        phix = blocks[-1]
        dphix = [[c * k / h for c in phix[k]] for k in range(1, DEGREE + 1)]  # d(φ_x)/dx
        # the 55 coefficient columns of the intervals in use (n_int_eval of them)
        self._coef_columns = [c[pad:-pad] for block in blocks + [dphix] for c in block]
        self._coef_rows = list(zip(*self._coef_columns))
        self.scalar = self._make_scalar()

    @cached_property
    def nodes(self):
        """The solver-made node array (n_nodes, 14) of the file, columns ``NODE_COLUMNS``."""
        import numpy as np
        return np.array(self._node_rows, dtype=float)

    @cached_property
    def coef(self):
        """Per-interval coefficients (n_int_eval, 55): the scalar path's rows as an array."""
        import numpy as np
        return np.array(self._coef_rows, dtype=float)

    @cached_property
    def _coef_cols(self):
        """The coefficients by column (55, n_int_eval), contiguous, for the vector path."""
        import numpy as np
        return np.array(self._coef_columns, dtype=float)

    @staticmethod
    def _series_xderivs(series, xs):
        """(f, f_x, f_xx, f_xxx) of P̄_H, δ̄_H and (φ, φ_x, φ_xx) from tail series at each x.

        Returns the nesting of the node data: three lists (for P̄_H, δ̄_H, φ) of 4, 4 and 3
        lists of floats, one value per x.
        """
        betas = [math.exp(x) for x in xs]
        gs = [s.at_points(betas, xs) for s in series]        # (f, f', βf'', β²f''') each
        out = []
        for g0, g1, g2, g3 in gs:
            fx = [b * d1 for b, d1 in zip(betas, g1)]
            out.append([g0, fx, [u + b * d2 for u, b, d2 in zip(fx, betas, g2)],
                        [u + 3.0 * b * d2 + b * d3 for u, b, d2, d3 in zip(fx, betas, g2, g3)]])
        phi, phix, phixx = [], [], []
        for b, P, D in zip(betas, zip(*gs[0]), zip(*gs[1])):
            f, df, bd2f, _, _ = compliance_scaled(b, P, D)
            phi.append(f)
            phix.append(b * df)
            phixx.append(b * df + b * bd2f)
        out.append([phi, phix, phixx])
        return out

    # -- β = 0 ---------------------------------------------------------------------------
    @staticmethod
    def _limit_at_zero(small) -> HertzValues:
        """Values (exactly 1) and the derivative limits β → 0⁺ of the small-β series.

        With P̄_H, δ̄_H → 1: dφ/dβ → (N' − D') and dΛ/dβ → 2(N' − D') + β(N'' − D''),
        N = δ̄_H − βδ̄_H'/2, D = P̄_H − βP̄_H'/3 (18b); the neglected parts carry a factor
        (φ − 1) or (D − 1) that vanishes.  Each limit is that of a series Σ c β^k L^j.
        """
        P = _Series(small["P_H"]).derivs
        D = _Series(small["delta_H"]).derivs

        def comb(*parts):   # Σ weight · β^shift · series
            acc: dict[tuple[float, int], float] = {}
            for weight, shift, terms in parts:
                for k, j, c in terms:
                    acc[(k + shift, j)] = acc.get((k + shift, j), 0.0) + weight * c
            return [(k, j, c) for (k, j), c in acc.items()]

        n1_d1 = comb((0.5, 0, D[1]), (-0.5, 1, D[2]), (-2.0 / 3.0, 0, P[1]), (1.0 / 3.0, 1, P[2]))
        n2_d2 = comb((-0.5, 1, D[3]), (-1.0 / 3.0, 0, P[2]), (1.0 / 3.0, 1, P[3]))
        dlam = comb((2.0, 0, n1_d1), (1.0, 1, n2_d2))
        return HertzValues(1.0, _limit_at_zero(P[1]), 1.0, _limit_at_zero(D[1]),
                           1.0, _limit_at_zero(n1_d1), 1.0, _limit_at_zero(dlam))

    # -- tails ----------------------------------------------------------------------------
    @staticmethod
    def _from_series(series, beta, logb):
        P = series[0](beta, logb)
        D = series[1](beta, logb)
        phi, dphi, _, lam, dlam = compliance_scaled(beta, P, D)
        return P[0], P[1], D[0], D[1], phi, dphi, lam, dlam

    def _huge(self, beta, logb):
        """Leading terms for β > HUGE_BETA, written so that nothing overflows needlessly.

        There the relative size of every neglected term is O(ln β / β) < 1e-147, and
        P̄_H = c₁β + c₀, δ̄_H = ln β + d₀ give φ = (ln β + d₀ − ½)/(kβ), k = 2c₁/3 = π/2,
        φ' = (3/2 − ln β − d₀)/(kβ²), Λ = φ + βφ' = 1/(kβ), Λ' = −1/(kβ²) ((18b), (28b)).
        P̄_H overflows to inf only where its value exceeds the float range (β > ~7.6e307).
        """
        c1, c0, d0 = self._huge_consts
        k = 2.0 * c1 / 3.0
        u = 1.0 / beta
        a = logb + d0
        return (c1 * beta + c0, c1, a, u, ((a - 0.5) / k) * u, ((1.5 - a) / k) * u * u,
                u / k, -(u / k) * u)

    def _scalar_outside(self, beta):
        if beta != beta or beta < 0.0 or beta == math.inf:
            raise _bad_beta(beta)
        if beta == 0.0:
            return self._zero
        if beta > HUGE_BETA:
            return tuple.__new__(HertzValues, self._huge(beta, math.log(beta)))
        series = self.small if beta < self.eval_beta_min else self.large
        return tuple.__new__(HertzValues, self._from_series(series, beta, math.log(beta)))

    def _make_scalar(self):
        log = math.log
        new = tuple.__new__
        HV = HertzValues
        x0, inv_h, last = self._x0, 1.0 / self.h, self._n_int_eval - 1
        bmin, bmax = self.eval_beta_min, self.eval_beta_max
        rows = self._coef_rows
        outside = self._scalar_outside

        def scalar(beta: float) -> HertzValues:
            if bmin <= beta <= bmax:
                u = (log(beta) - x0) * inv_h
                i = int(u)
                if i > last:
                    i = last
                t = u - i
                (a0, a1, a2, a3, a4, a5, a6, a7,
                 b0, b1, b2, b3, b4, b5, b6, b7,
                 c0, c1, c2, c3, c4, c5, c6, c7,
                 d0, d1, d2, d3, d4, d5, d6, d7,
                 e0, e1, e2, e3, e4, e5, e6, e7,
                 f0, f1, f2, f3, f4, f5, f6, f7,
                 g0, g1, g2, g3, g4, g5, g6) = rows[i]
                r = 1.0 / beta
                phi = e0 + t * (e1 + t * (e2 + t * (e3 + t * (e4 + t * (e5 + t * (e6 + t * e7))))))
                phix = f0 + t * (f1 + t * (f2 + t * (f3 + t * (f4 + t * (f5 + t * (f6 + t * f7))))))
                phixx = g0 + t * (g1 + t * (g2 + t * (g3 + t * (g4 + t * (g5 + t * g6)))))
                px = b0 + t * (b1 + t * (b2 + t * (b3 + t * (b4 + t * (b5 + t * (b6 + t * b7))))))
                dx = d0 + t * (d1 + t * (d2 + t * (d3 + t * (d4 + t * (d5 + t * (d6 + t * d7))))))
                return new(HV, (
                    a0 + t * (a1 + t * (a2 + t * (a3 + t * (a4 + t * (a5 + t * (a6 + t * a7)))))),
                    px * r,
                    c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * (c5 + t * (c6 + t * c7)))))),
                    dx * r,
                    phi, phix * r, phi + phix, (phix + phixx) * r))
            return outside(beta)

        return scalar

    # -- public ---------------------------------------------------------------------------
    def values(self, beta) -> HertzValues:
        """Evaluate at β (float → HertzValues of floats; array → HertzValues of arrays)."""
        if type(beta) is float:
            return self.scalar(beta)
        if _is_scalar(beta):
            try:
                b = float(beta)
            except (TypeError, ValueError):
                raise _bad_beta(beta) from None
            return self.scalar(b)
        return self.vector(beta)

    def vector(self, beta) -> HertzValues:
        """Vectorized evaluation for array-like β (any shape); returns arrays."""
        import numpy as np
        try:
            b = np.array(beta, dtype=float)
        except (TypeError, ValueError):
            raise _bad_beta(beta) from None
        bad = ~np.isfinite(b) | (b < 0.0)
        if bad.any():
            raise _bad_beta(float(b[bad].flat[0]))
        out = np.empty((8,) + b.shape)
        inside = (b >= self.eval_beta_min) & (b <= self.eval_beta_max)
        if inside.any():
            bi = b[inside]
            u = (np.log(bi) - self._x0) / self.h
            i = np.clip(u.astype(np.intp), 0, self._n_int_eval - 1)
            t = u - i
            cols = self._coef_cols
            r = 1.0 / bi

            def poly(first, deg=DEGREE):
                v = cols[first + deg].take(i)
                for k in range(deg - 1, -1, -1):
                    v *= t
                    v += cols[first + k].take(i)
                return v
            phi, phix = poly(32), poly(40)
            vals = (poly(0), poly(8) * r, poly(16), poly(24) * r, phi, phix * r,
                    phi + phix, (phix + poly(48, DEGREE - 1)) * r)
            for k in range(8):
                out[k][inside] = vals[k]
        for mask, series in (((b > 0.0) & (b < self.eval_beta_min), self.small),
                             ((b > self.eval_beta_max) & (b <= HUGE_BETA), self.large)):
            if mask.any():
                bs = b[mask]
                vals = self._from_series(series, bs, np.log(bs))
                for k in range(8):
                    out[k][mask] = vals[k]
        huge = b > HUGE_BETA
        if huge.any():
            bs = b[huge]
            with np.errstate(over="ignore", under="ignore"):
                vals = self._huge(bs, np.log(bs))
            for k in range(8):
                out[k][huge] = vals[k]
        zero = b == 0.0
        if zero.any():
            for k in range(8):
                out[k][zero] = self._zero[k]
        return HertzValues(*out)

    @property
    def provenance(self) -> dict[str, Any]:
        return self.doc.get("provenance", {})


# ----------------------------------------------------------------------------------------
# Module-level default table (loaded lazily on first use)
# ----------------------------------------------------------------------------------------

_default: HertzTable | None = None


def load(path: str | Path | None = None) -> HertzTable:
    """Build an evaluator from a table file (default: the installed table, which must have
    the pinned digest :data:`TABLE_SHA256`)."""
    doc = read_table(path)
    path = default_table_path() if path is None else Path(path)
    try:
        return HertzTable(doc, path)
    except (KeyError, TypeError, ValueError, IndexError, ArithmeticError) as exc:
        # read_table's checks should have caught it; never let a bare error through that
        # names neither the file nor the command that regenerates it
        raise _corrupt(path, str(exc) or type(exc).__name__) from None


def default_table() -> HertzTable:
    """The evaluator of the installed table (loaded on first call)."""
    global _default, _scalar
    if _default is None:
        _default = load()
        _scalar = _default.scalar
    return _default


def _load_then_scalar(beta: float) -> HertzValues:
    return default_table().scalar(beta)


_scalar = _load_then_scalar


def hertz_values(beta) -> HertzValues:
    """P̄_H, δ̄_H, φ (18b), Λ (28b) and their β-derivatives at β = σ/(2μa).

    Parameters
    ----------
    beta : float or array_like
        Elasto-capillary number β = σ/(2μa) [1], finite and ≥ 0.

    Returns
    -------
    HertzValues
        ``P_H, dP_H, delta_H, ddelta_H, phi, dphi, Lambda, dLambda`` (dimensionless;
        derivatives d/dβ).  Python floats for a scalar β, numpy arrays of β's shape for an
        array.  At β = 0 the values are exactly 1 and the derivatives are their (infinite)
        limits β → 0⁺, see the module docstring.

    Raises
    ------
    ValueError
        If β is NaN, negative or infinite.
    TableFileError
        If the table file is missing or corrupted (names the file and ``contact-fmu tables``).
    """
    if type(beta) is float:
        return _scalar(beta)
    return default_table().values(beta)

"""The native parameter box and messages (contact_fmu/native/{numfmt,parameters}.c) against
contact_fmu/law/parameters.py and ContactLaw.__init__ (law/machine.py).

Every refusal's text must equal the Python's ValueError text, so the numbers in it must be
written as Python writes them: cf_fmt_repr is compared with repr() and cf_fmt_g with
format(x, ".Pg") over every kind of double.  An accepted parameter set must give the law's
scales bit for bit.  The parameter sets are drawn inside the box, on its edges and their
float neighbours, and outside it by every route a refusal has (NaN, ±inf, ±0, negative,
beyond each bound, ω above OMEGA_MAX, k̃ beyond K_HAT_RANGE).
"""

from __future__ import annotations

import ctypes
import math
import subprocess

import pytest
from hypothesis import given, settings, strategies as st

from contact_fmu.law import ContactLaw, ContactParameters
from contact_fmu.law.machine import MODES
from contact_fmu.law.parameters import RANGES
from contact_fmu.native import build
from contact_fmu.native import ctypes_core as cc

byref = ctypes.byref
FIELDS = ("radius", "shear_modulus", "surface_tension", "work_of_adhesion", "poisson_ratio")


@pytest.fixture(scope="module")
def core(native_core):
    return native_core                  # built once per session (tests/conftest.py)


# --- numbers as Python writes them --------------------------------------------------------
def c_repr(core, x, size=64):
    buf = ctypes.create_string_buffer(size)
    n = core.cf_fmt_repr(x, buf, size)
    return buf.value.decode(), n


def c_g(core, x, prec, size=64):
    buf = ctypes.create_string_buffer(size)
    n = core.cf_fmt_g(x, prec, buf, size)
    return buf.value.decode(), n


def _edge_doubles():
    """Powers of two over the whole range (the narrow rounding intervals), the notation
    switches of repr and %g, exact decimal ties, and the extremes."""
    xs = [0.0, -0.0, math.inf, -math.inf, math.nan, 5e-324, -5e-324, 2.2250738585072014e-308,
          2.225073858507201e-308, 1.7976931348623157e308, 0.1, 1 / 3, 2 / 3, 1e22, 1e23]
    xs += [2.0 ** e for e in range(-1074, 1024)]
    for e in range(-8, 20):               # 1e-4 and 1e16 (repr), 1e-5 and 1e6 (%g)
        v = 10.0 ** e
        xs += [v, math.nextafter(v, 0.0), math.nextafter(v, math.inf)]
    # exactly halfway between two 6-digit decimals: ties to even in format(x, ".6g")
    xs += [1234565.0, 1234575.0, 123456.5, 999999.5, 9999995.0, 0.5, 2.5, 1.5, 0.125]
    return xs


def test_repr_and_g_of_edge_doubles_are_pythons(core):
    for x in _edge_doubles():
        for y in (x, -x):
            assert c_repr(core, y)[0] == repr(y)
            for prec in (1, 2, 6, 15, 16, 17):
                assert c_g(core, y, prec)[0] == format(y, f".{prec}g"), (y.hex(), prec)


@settings(max_examples=3000, deadline=None)
@given(x=st.floats(allow_nan=True, allow_infinity=True), prec=st.integers(1, 17))
def test_repr_and_g_of_any_double_are_pythons(core, x, prec):
    assert c_repr(core, x) == (repr(x), len(repr(x)))
    assert c_g(core, x, prec)[0] == format(x, f".{prec}g")
    assert c_g(core, x, 6)[0] == f"{x:g}"


@settings(max_examples=300, deadline=None)
@given(x=st.floats(allow_nan=False), size=st.integers(0, 30))
def test_a_short_buffer_holds_a_prefix_and_the_full_length_is_returned(core, x, size):
    buf = ctypes.create_string_buffer(b"\x7f" * 40, 40)
    n = core.cf_fmt_repr(x, buf, size)
    full = repr(x)
    assert n == len(full)
    kept = min(size - 1, len(full)) if size > 0 else -1   # characters written, then a NUL
    if size > 0:
        assert buf.raw[:kept + 1] == (full[:kept] + "\0").encode()
    assert buf.raw[kept + 1:] == b"\x7f" * (40 - kept - 1)


# --- the box and the messages -------------------------------------------------------------
def python_law(values, mode, k):
    """(None, law) or (message, None) as the Python gives them."""
    try:
        params = ContactParameters(*values)
        return None, ContactLaw(params, MODES[mode], support_stiffness=k)
    except ValueError as exc:
        return str(exc), None


def c_law(core, values, mode, k, size=cc.MESSAGE_SIZE):
    p = cc.Parameters(*values)
    out = cc.Scales()
    buf = ctypes.create_string_buffer(size)
    status = core.cf_law_scales(byref(p), mode, k, byref(out), buf, size)
    return status, buf.value.decode("utf-8"), out


SCALES = {"L": "_L", "F": "_F", "D": "_D", "E": "_E", "S": "_S", "w": "_w", "k": "_k",
          "k_si": "_k_si", "omega": "_omega", "R5": "_R5", "in_scale": "_in_scale",
          "ik": "_ik"}


def check_same(core, values, mode, k):
    """The C refuses what the Python refuses, with its text; else the same scales."""
    msg, law = python_law(values, mode, k)
    status, text, out = c_law(core, values, mode, k)
    if msg is not None:
        assert (status, text) == (cc.BAD_PARAMETER, msg)
        assert len(msg.encode()) < cc.MESSAGE_SIZE     # held in full
        return msg
    assert (status, text) == (cc.OK, "")
    assert (out.mode, out.adhesive) == (mode, int(law._adhesive))
    assert {f: float(getattr(out, f)).hex() for f in SCALES} == \
        {f: float(getattr(law, a)).hex() for f, a in SCALES.items()}
    return None


def _around(v):
    return st.sampled_from([v, math.nextafter(v, -math.inf), math.nextafter(v, math.inf)])


def _value(name):
    """A value for parameter `name`: inside the box (mostly), on an edge or beside it, or
    refused by finiteness, sign or size."""
    if name == "poisson_ratio":
        inside = st.floats(0.0, 0.5)
        edges = st.one_of(_around(0.0), _around(0.5))
        lo, hi = 0.0, 0.5
    else:
        lo, hi, _ = RANGES[name]
        lo_log = math.log10(lo) if lo > 0.0 else -30.0
        inside = st.floats(lo_log, math.log10(hi)).map(lambda e: 10.0 ** e)
        edges = st.one_of(_around(lo), _around(hi), st.just(0.0))
    bad = st.one_of(st.sampled_from([math.nan, math.inf, -math.inf, -0.0, -1.0, 1e308,
                                     -1e308, 5e-324]),
                    st.floats(-30.0, 30.0).map(lambda e: -(10.0 ** e)),
                    st.floats(math.log10(hi) if hi > 0 else 0.0, 300.0).map(
                        lambda e: 10.0 ** e),
                    st.floats(-320.0, math.log10(lo) if lo > 0 else -300.0).map(
                        lambda e: 10.0 ** e))
    return st.one_of(inside, inside, inside, edges, bad)


@st.composite
def law_inputs(draw):
    values = tuple(draw(_value(n)) for n in FIELDS)
    mode = draw(st.sampled_from([0, 1, 2]))
    k = draw(st.one_of(st.floats(-20.0, 30.0).map(lambda e: 10.0 ** e),
                       st.sampled_from([0.0, -0.0, -1.0, math.nan, math.inf, -math.inf,
                                        5e-324, 1e308])))
    return values, mode, k


@settings(max_examples=1500, deadline=None)
@given(law_inputs())
def test_accepted_box_messages_and_scales_are_pythons(core, inp):
    check_same(core, *inp)


#: one parameter set per refusal of the Python (and the message's beginning)
REFUSALS = [
    ((math.nan, 1.0, 0.0, 0.0, 0.5), 0, 1.0, "radius must be finite (got nan m)"),
    ((1e-3, -math.inf, 0.0, 0.0, 0.5), 0, 1.0, "shear_modulus must be finite"),
    ((1e-3, 1e6, math.inf, 0.0, 0.5), 0, 1.0, "surface_tension must be finite"),
    ((1e-3, 1e6, 0.0, math.nan, 0.5), 0, 1.0, "work_of_adhesion must be finite"),
    ((1e-3, 1e6, 0.0, 0.0, math.nan), 0, 1.0, "poisson_ratio must be finite (got nan )"),
    ((-0.0, 1e6, 0.0, 0.0, 0.5), 0, 1.0, "radius must be > 0 (got -0.0 m)"),
    ((1e-3, 0.0, 0.0, 0.0, 0.5), 0, 1.0, "shear_modulus must be > 0"),
    ((1e-3, 1e6, -1e-300, 0.0, 0.5), 0, 1.0, "surface_tension must be >= 0"),
    ((1e-3, 1e6, 0.0, -2.0, 0.5), 0, 1.0, "work_of_adhesion must be >= 0"),
    ((1e-3, 1e6, 0.0, 0.0, 0.5000000000000001), 0, 1.0, "poisson_ratio must be in [0, 0.5]"),
    ((1e-13, 1e6, 0.0, 0.0, 0.5), 0, 1.0, "radius must be in [1e-12, 1000] m"),
    ((1e-3, 1e16, 0.0, 0.0, 0.5), 0, 1.0, "shear_modulus must be in [1e-06, 1e+15] Pa"),
    ((1e-3, 1e6, 2e9, 0.0, 0.5), 0, 1.0, "surface_tension must be in [0, 1e+09] N/m"),
    ((1e-3, 1e6, 0.0, 1e-16, 0.5), 0, 1.0, "work_of_adhesion must be in [1e-15, 1e+09] J/m^2 or 0"),
    ((1e-12, 1e-6, 1e9, 1e-15, 0.0), 0, 1.0, "surface_tension too large for work_of_adhesion"),
    ((1e-3, 1e6, 0.01, 0.05, 0.5), 2, math.inf, "support_stiffness must be finite"),
    ((1e-3, 1e6, 0.01, 0.05, 0.5), 2, -0.0, "support_stiffness must be > 0"),
    ((1e-3, 1e6, 0.01, 0.05, 0.5), 2, 1e30, "support_stiffness must be within 1e-16 … 1e+16"),
    ((1e-3, 1e6, 0.01, 0.05, 0.5), 2, 1e-30, "support_stiffness must be within"),
]


@pytest.mark.parametrize("values, mode, k, start", REFUSALS)
def test_every_refusal_has_the_pythons_text(core, values, mode, k, start):
    msg = check_same(core, values, mode, k)
    assert msg is not None and msg.startswith(start), msg


def _raise_sites():
    """(file, line) of every `raise ValueError` in ContactParameters, finite() and
    ContactLaw.__init__, with its source line and the next (the message's beginning)."""
    import inspect
    from contact_fmu.law import machine, parameters
    sites = {}
    for fn in (parameters.finite, parameters.ContactParameters.__post_init__,
               machine.ContactLaw.__init__):
        lines, first = inspect.getsourcelines(fn)
        for i, line in enumerate(lines):
            if "raise ValueError" in line:
                sites[(inspect.getsourcefile(fn), first + i)] = line + lines[i + 1]
    return sites


#: raises a C caller cannot reach: its inputs are doubles and a mode number, and the scale
#: guard is unreachable over the box (the Python marks it "pragma: no cover")
NOT_FROM_C = ("real number", "ContactParameters", "control must be", "is required",
              "representable range")


def test_the_refusal_table_reaches_every_raise_of_the_python():
    """Each raise of the Python that a C caller can reach is hit by a row above, so a new
    refusal in the Python shows here as a missing row (and a removed one as a stale row)."""
    sites = _raise_sites()
    hit = set()
    for values, mode, k, _ in REFUSALS:
        try:
            ContactLaw(ContactParameters(*values), MODES[mode], support_stiffness=k)
        except ValueError as exc:
            tb = exc.__traceback__
            while tb.tb_next is not None:
                tb = tb.tb_next
            where = tb.tb_frame.f_code.co_filename
            line = max(ln for f, ln in sites if f == where and ln <= tb.tb_lineno)
            hit.add((where, line))
        else:
            pytest.fail(f"{values} {mode} {k} accepted")
    reachable = {s for s, text in sites.items() if not any(t in text for t in NOT_FROM_C)}
    assert len(sites) - len(reachable) == len(NOT_FROM_C)
    assert hit == reachable, sorted(reachable - hit)


def test_messages_are_truncated_not_overrun(core):
    values, mode, k, _ = REFUSALS[-3]
    msg, _ = python_law(values, mode, k)
    for size in (0, 1, 2, 17, len(msg), len(msg) + 1):
        buf = ctypes.create_string_buffer(b"\x7f" * 400, 400)
        out = cc.Scales()
        assert core.cf_law_scales(byref(cc.Parameters(*values)), mode, k, byref(out), buf,
                                  size) == cc.BAD_PARAMETER
        kept = min(size - 1, len(msg.encode())) if size > 0 else -1
        if size > 0:
            assert buf.raw[:kept + 1] == msg.encode()[:kept] + b"\0"
        assert buf.raw[kept + 1:] == b"\x7f" * (400 - kept - 1)


def test_a_refusal_leaves_the_scales_untouched(core):
    p = cc.Parameters(1e-3, 1e6, 0.01, 0.05, 0.5)
    out = cc.Scales()
    out.L = 12.5
    buf = ctypes.create_string_buffer(cc.MESSAGE_SIZE)
    assert core.cf_law_scales(byref(p), 2, -1.0, byref(out), buf, cc.MESSAGE_SIZE) == \
        cc.BAD_PARAMETER
    assert out.L == 12.5 and out.mode == 0
    assert core.cf_law_scales(byref(p), 3, 1.0, byref(out), buf, cc.MESSAGE_SIZE) == \
        cc.BAD_PARAMETER
    assert buf.value.decode() == ("control must be 'displacement', 'load' or 'compliant' "
                                  "(got mode 3)")
    assert core.cf_law_scales(byref(p), 0, 1.0, byref(out), None, 0) == cc.OK


def test_omega_is_pythons(core):
    for values in ((1e-3, 1e6, 0.01, 0.05, 0.5), (1e-3, 1e6, 0.0, 0.05, 0.3),
                   (1e-3, 1e6, 0.01, 0.0, 0.0), (2e-9, 3.0, 1e9, 1e-15, 0.25)):
        assert core.cf_parameters_omega(byref(cc.Parameters(*values))).hex() == \
            ContactParameters(*values).omega.hex()


# --- pow stays libm's ---------------------------------------------------------------------
#: glibc's pow(x, 2.0) here is one ulp from x*x; a compiler left to itself folds the call
#: into x*x, which Python's x ** 2 is not
POW_X = float.fromhex("0x1.2031e4a415a2cp+96")
#: a parameter set whose depth scale a_s**2/(3R) (theory.depth_scale) meets such an x
POW_PARAMS = (9.138459767025694e-11, 150351.20175249974, 0.0, 0.10438313291848213, 0.5)


def test_the_core_flags_keep_pow_a_libm_call(tmp_path):
    assert POW_X ** 2 != POW_X * POW_X          # the case exists on this libm
    cc_ = build.find_compiler()
    if cc_ is None:
        pytest.skip(build.install_hint())
    src = tmp_path / "sq.c"
    src.write_text("#include <math.h>\ndouble sq(double x);\n"
                   "double sq(double x) { return pow(x, 2.0); }\n")
    lib = tmp_path / "libsq.so"
    subprocess.run([cc_, *build.CFLAGS, "-fPIC", "-shared", "-o", str(lib), str(src), "-lm"],
                   check=True)
    sq = ctypes.CDLL(str(lib)).sq
    sq.restype, sq.argtypes = ctypes.c_double, [ctypes.c_double]
    assert sq(POW_X).hex() == (POW_X ** 2).hex()


def test_depth_scale_where_pow_and_the_product_differ(core):
    from contact_fmu import theory
    L = theory.length_scale(*POW_PARAMS[:2], POW_PARAMS[3])
    assert L ** 2 != L * L                      # the regression's premise
    for mode in (0, 1, 2):
        assert check_same(core, POW_PARAMS, mode, 1.0) is None

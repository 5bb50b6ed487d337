"""The native β-table evaluator (contact_fmu/native/tables.c) against contact_fmu.tables.

The core is compiled once per module with the system C compiler (contact_fmu.native.build)
into a shared library and called through ctypes.  It runs tables.py's scalar algorithm in
the same order of operations on data generated from the same table file, with the same
libm in the same process, so every output must be the *same double* as
``tables.hertz_values`` — compared by bits, not by tolerance — at every β ≥ 0: zero,
subnormals, the table and tabulated-tail nodes and their neighbours, node midpoints, the
joins to the direct series, HUGE_BETA, up to the largest double.  A second build with
AddressSanitizer + UndefinedBehaviorSanitizer runs the same points through a small C tool
and must report nothing and print the same bits.  The rules of the core (no mutable
globals, no allocation, no I/O) are checked on its object file's symbols.
"""

from __future__ import annotations

import ctypes
import json
import math
import os
import random
import shutil
import subprocess
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from contact_fmu import tables
from contact_fmu.native import build, gen_tables
from contact_fmu.native import ctypes_core as cc

FIELDS = tables.HertzValues._fields
MAX_DOUBLE = 1.7976931348623157e308
SENTINEL = -12345.5      # written into the output before a refused call; must survive it


#: A prebuilt library to test instead of building one (the sanitizer rerun sets it:
#: tests/test_native_sanitizers.py).
LIB_ENV = "CONTACT_FMU_NATIVE_LIB"
HertzValues, HertzTable, Series = cc.HertzValues, cc.HertzTable, cc.Series


def _build_or_skip(dest, **kw):
    try:
        return build.build_test_library(dest, **kw)
    except build.NoCompilerError as exc:
        pytest.skip(str(exc))


@pytest.fixture(scope="module")
def core(tmp_path_factory):
    """The core as a ctypes library, built from the installed (committed) table."""
    if os.environ.get(LIB_ENV):
        return cc.load(os.environ[LIB_ENV])
    return cc.load(_build_or_skip(tmp_path_factory.mktemp("native_core")))


def native(lib, beta: float):
    """(status, 8 outputs) of cf_hertz_values; the outputs start as SENTINEL."""
    out = HertzValues(*([SENTINEL] * 8))
    status = lib.cf_hertz_values(beta, ctypes.byref(out))
    return status, tuple(getattr(out, f) for f in FIELDS)


def bits(values) -> tuple[str, ...]:
    return tuple(float(v).hex() for v in values)


# --- the β points -------------------------------------------------------------------------------
def _neighbours(b: float):
    return [math.nextafter(b, 0.0), b, math.nextafter(b, math.inf)]


def probe_betas(n_random: int = 6000, seed: int = 20260101) -> list[float]:
    """β ≥ 0 chosen where an evaluator goes wrong: zero and subnormals, every node of the
    solver table and of the tabulated tails with its two float neighbours, node midpoints,
    the joins of the interpolant to the direct series, HUGE_BETA, the top of the double
    range, and log-uniform random β over the whole range and over the table."""
    t = tables.default_table()
    out = [0.0, -0.0, 5e-324, 1e-323, 2.0 ** -1060, math.nextafter(2.0 ** -1022, 0.0),
           2.0 ** -1022, 1e-300, 1e-100, 1e-20, 1e-13, 1.0, 1e20, 1e100, 1e149, 1e151, 1e200,
           1e300, MAX_DOUBLE, math.nextafter(MAX_DOUBLE, 0.0)]
    xs = [t._x0 + t.h * i for i in range(t._n_int_eval + 1)]
    for x in xs:
        out += _neighbours(math.exp(x)) + [math.exp(x + 0.5 * t.h), math.exp(x + 0.999 * t.h)]
    for b in (t.eval_beta_min, t.eval_beta_max, t.beta_min, t.beta_max, tables.HUGE_BETA):
        out += _neighbours(b)
    out += [float(row[0]) for row in t._node_rows]
    rng = random.Random(seed)
    out += [math.exp(rng.uniform(math.log(5e-324), math.log(MAX_DOUBLE)))
            for _ in range(n_random)]
    out += [math.exp(rng.uniform(math.log(t.eval_beta_min), math.log(t.eval_beta_max)))
            for _ in range(n_random)]
    return out


def _regions(betas):
    """How many of the points fall in each branch of the evaluator (all must be hit)."""
    t = tables.default_table()
    reg = {"zero": 0, "small series": 0, "interpolant": 0, "large series": 0, "huge": 0}
    for b in betas:
        key = ("zero" if b == 0.0 else "small series" if b < t.eval_beta_min else
               "interpolant" if b <= t.eval_beta_max else
               "large series" if b <= tables.HUGE_BETA else "huge")
        reg[key] += 1
    return reg


# --- generated data -----------------------------------------------------------------------------
def test_generated_data_is_deterministic_bannered_and_renamed_into_place(tmp_path):
    (tmp_path / "a").mkdir()
    a = gen_tables.write(tmp_path / "a" / gen_tables.DATA_FILE)
    b = tmp_path / "b.c"
    gen_tables.main([str(b)])
    assert a.read_bytes() == b.read_bytes()
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == [gen_tables.DATA_FILE]
    doc = json.loads(Path(tables.default_table_path()).read_text(encoding="utf-8"))
    first = a.read_text(encoding="utf-8").splitlines()[0]
    assert first.startswith("/* generated by python -m contact_fmu.native.gen_tables")
    assert "do not edit" in first and doc["sha256"] in first


def test_c_double_literals_are_exact():
    rng = random.Random(7)
    xs = [0.0, -0.0, 5e-324, MAX_DOUBLE, math.pi, -1.0 / 3.0] + \
        [rng.uniform(-1, 1) * 10.0 ** rng.randint(-300, 300) for _ in range(200)]
    for x in xs:
        lit = gen_tables.c_double(x)
        assert float.fromhex(lit).hex() == x.hex() and math.copysign(1, float.fromhex(lit)) \
            == math.copysign(1, x)
    assert gen_tables.c_double(math.inf) == "HUGE_VAL"
    assert gen_tables.c_double(-math.inf) == "-HUGE_VAL"
    with pytest.raises(ValueError, match="NaN"):
        gen_tables.c_double(math.nan)


def _series_matches(cs: Series, ps) -> None:
    exps = [cs.exponents[e] for e in range(cs.n_exponents)]
    assert exps == list(ps.exponents) and cs.jmax == ps.jmax
    for m in range(4):
        got = [(exps[cs.terms[m][n].k_index], cs.terms[m][n].j, cs.terms[m][n].c.hex())
               for n in range(cs.n_terms[m])]
        assert got == [(k, j, c.hex()) for k, j, c in ps.scaled[m]]


def test_compiled_table_holds_the_committed_tables_floats(core):
    """The library's data is the loaded table file, float for float (the sync test)."""
    t = tables.default_table()
    ct = HertzTable.in_dll(core, "cf_hertz_table")
    assert ct.source_sha256.decode() == t.doc["sha256"]
    assert (ct.x0.hex(), ct.inv_h.hex(), ct.last) == (t._x0.hex(), (1.0 / t.h).hex(),
                                                      t._n_int_eval - 1)
    assert (ct.eval_beta_min, ct.eval_beta_max, ct.huge_beta) == \
        (t.eval_beta_min, t.eval_beta_max, tables.HUGE_BETA)
    rows = [bits(ct.coef[i]) for i in range(ct.last + 1)]
    assert rows == [bits(r) for r in t._coef_rows]
    for cside, pside in ((ct.small, t.small), (ct.large, t.large)):
        for cs, ps in zip(cside, pside):
            _series_matches(cs, ps)
    assert bits(getattr(ct.zero, f) for f in FIELDS) == bits(t._zero)
    assert bits((ct.huge_c1, ct.huge_c0, ct.huge_d0)) == bits(t._huge_consts)


def test_another_table_file_flows_into_the_c_data(tmp_path):
    """The tables are the source of truth: a table file with a changed tail term gives a
    library that follows it (and the Python evaluator of that file) bit for bit."""
    doc = json.loads(Path(tables.default_table_path()).read_text(encoding="utf-8"))
    terms = doc["tails"]["large"]["delta_H"]
    i = next(n for n, (k, j, _) in enumerate(terms) if (k, j) == (-1, 0))
    terms[i][2] *= 1.5
    doc["sha256"] = tables._payload_digest(doc)
    path = tmp_path / "changed.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    changed = tables.load(path)
    lib = cc.load(_build_or_skip(tmp_path / "lib", table_path=path))
    beta = 1e13                    # beyond the tabulated tails: the series itself
    assert changed.scalar(beta).ddelta_H != tables.hertz_values(beta).ddelta_H
    for b in (beta, 1e-13, 3.0, changed.eval_beta_max * 0.999):
        status, got = native(lib, b)
        assert status == 0 and bits(got) == bits(changed.scalar(b))


# --- the evaluator ------------------------------------------------------------------------------
def test_bit_identical_to_python_on_the_probe_points(core):
    betas = probe_betas()
    assert min(_regions(betas).values()) >= 2, _regions(betas)   # zero: 0.0 and -0.0
    bad = []
    for b in betas:
        status, got = native(core, b)
        want = tables.hertz_values(b)
        if status != 0 or bits(got) != bits(want):
            bad.append((b.hex(), status, got, tuple(want)))
    assert not bad, f"{len(bad)} of {len(betas)} differ, first: {bad[:3]}"


@settings(max_examples=500, deadline=None)
@given(st.floats(min_value=0.0, max_value=MAX_DOUBLE, allow_nan=False, allow_infinity=False))
def test_bit_identical_to_python_at_any_beta(core, beta):
    status, got = native(core, beta)
    assert status == 0 and bits(got) == bits(tables.hertz_values(beta))


@settings(max_examples=200, deadline=None)
@given(st.floats(allow_nan=True, allow_infinity=True).filter(
    lambda b: not (0.0 <= b < math.inf)))
def test_refuses_what_python_refuses_and_leaves_the_output_alone(core, beta):
    with pytest.raises(ValueError, match="beta must be a finite number >= 0"):
        tables.hertz_values(beta)
    status, got = native(core, beta)
    assert status == 1 and got == (SENTINEL,) * 8


def test_beta_zero_gives_one_and_the_infinite_derivative_limits(core):
    for zero in (0.0, -0.0):
        status, got = native(core, zero)
        assert status == 0 and got == (1.0, math.inf, 1.0, math.inf, 1.0, -math.inf, 1.0,
                                       -math.inf)


def test_cf_table_values_is_cf_hertz_values_on_the_generated_table(core):
    ct = HertzTable.in_dll(core, "cf_hertz_table")
    for b in (0.0, 1e-200, 1e-13, 0.37, 5e11, 1e160):
        out = HertzValues()
        assert core.cf_table_values(ctypes.byref(ct), b, ctypes.byref(out)) == 0
        assert bits(getattr(out, f) for f in FIELDS) == bits(native(core, b)[1])


# --- hardening ----------------------------------------------------------------------------------
def test_sanitizer_build_runs_the_probe_points_clean_and_bit_identical(tmp_path):
    """ASan + UBSan (float-cast-overflow included; any report aborts) over the same points,
    bad ones too, through contact_fmu/native/eval_tables.c."""
    problem = build.sanitizer_problem(tmp_path)
    if problem is not None:
        pytest.skip(problem)
    exe = build.build_program(tmp_path, "eval_tables", sanitize=True)
    betas = probe_betas(n_random=300)
    bad = [math.nan, -math.nan, math.inf, -math.inf, -1.0, -5e-324]
    text = "".join(f"{b.hex()}\n" for b in betas + bad)
    env = dict(os.environ, ASAN_OPTIONS="halt_on_error=1:detect_leaks=1",
               UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1")
    run = subprocess.run([str(exe)], input=text, capture_output=True, text=True, env=env,
                         timeout=120)
    assert run.returncode == 0 and run.stderr == "", run.stderr[-2000:]
    lines = run.stdout.splitlines()
    assert len(lines) == len(betas) + len(bad)
    for b, line in zip(betas, lines):
        status, *vals = line.split()
        assert status == "0" and bits(map(float.fromhex, vals)) == bits(tables.hertz_values(b))
    assert all(line.split()[0] == "1" for line in lines[len(betas):])


def _symbols(obj: Path) -> list[tuple[str, str]]:
    """(section, name) of the symbols of an object file, from ``objdump -t``."""
    objdump = shutil.which("objdump")
    if objdump is None:
        pytest.skip("objdump (binutils) not found: cannot list the core's symbols")
    out = subprocess.run([objdump, "-t", str(obj)], capture_output=True, text=True,
                         check=True).stdout
    syms = []
    for line in out.splitlines():
        parts = line.split()
        # "<value> <flags...> <section> <size> <name>": the section is the 3rd from the end
        if len(parts) >= 4 and all(c in "0123456789abcdef" for c in parts[0]):
            syms.append((parts[-3], parts[-1]))
    return syms


def _writable(section: str) -> bool:
    """Sections a program may write at run time (.data.rel.ro is read-only after the
    loader's relocation, RELRO, and holds the const table's pointers under PIC/PIE)."""
    if section.startswith(".data.rel.ro"):
        return False
    return section in ("*COM*", ".bss", ".data", ".tbss", ".tdata") or \
        section.startswith((".bss.", ".data.", ".tbss.", ".tdata."))


#: The libm functions the core may call (those its Python counterparts call).
LIBM = {"log", "pow", "sqrt", "cos", "acos", "exp", "floor", "nextafter"}   # C99 math.h
#: The memory functions a C compiler emits for loops that copy or fill (GCC requires them
#: even of a freestanding environment): no allocation, no I/O.
COMPILER_MEM = {"memcpy", "memmove", "memset"}
#: Warnings beyond build.CFLAGS' -Wall -Wextra that the core must also pass (not
#: -Wfloat-equal: exact comparisons, as in the Python, are intended)
EXTRA_WARNINGS = ("-Wshadow", "-Wmissing-prototypes", "-Wstrict-prototypes", "-Wcast-qual",
                  "-Wdouble-promotion", "-Wundef")
#: Symbols the linker itself provides (the GOT of position-independent code).
LINKER_SYMBOLS = {"_GLOBAL_OFFSET_TABLE_"}


def _audit(sources, dest: Path, pic: bool):
    """Compile each source with the core's flags (and more warnings); return (objects in
    writable sections, names called or used from outside the sources, names defined, the
    compiler's warnings)."""
    cc = build.find_compiler()
    if cc is None:
        pytest.skip(build.install_hint())
    undefined, writable, defined, warnings = set(), [], set(), []
    for src in sources:
        obj = dest / (Path(src).stem + ".o")
        run = subprocess.run([cc, *build.CFLAGS, *EXTRA_WARNINGS, "-fPIC" if pic else "-fno-pic",
                              "-I", str(build.NATIVE_DIR), "-c", "-o", str(obj), str(src)],
                             check=True, capture_output=True, text=True)
        warnings.append(run.stderr)
        for section, name in _symbols(obj):
            if section == "*UND*":
                undefined.add(name)
            elif _writable(section):
                writable.append((Path(src).name, section, name))
            else:
                defined.add(name)
    return writable, undefined - defined - LINKER_SYMBOLS, defined, "".join(warnings)


@pytest.mark.parametrize("pic", [False, True])
def test_core_objects_have_no_mutable_globals_and_call_only_libm(tmp_path, pic):
    """No object in a writable section, and the only outside calls are to libm (the
    functions the Python uses: log, pow, sqrt, cos, acos, exp, floor) and to the memory functions the
    compiler emits for copy loops: no allocation, no I/O.  Both as a program's code and as
    a shared library's, and without a compiler warning."""
    data = build.generate_data(tmp_path)
    sources = [build.NATIVE_DIR / s for s in build.CORE_SOURCES] + [data]
    writable, outside, defined, warnings = _audit(sources, tmp_path, pic)
    assert warnings == "", warnings
    assert not writable, writable
    assert {"cf_hertz_table", "cf_hertz_values", "cf_table_values", "cf_bracketed_root",
            "cf_branch", "cf_critical_points", "cf_kernel_eval", "cf_branch_end",
            "cf_fmt_repr", "cf_fmt_g", "cf_check_parameters", "cf_law_scales"} <= defined
    assert outside <= LIBM | COMPILER_MEM, sorted(outside)


@pytest.mark.parametrize("pic", [False, True])
def test_the_audit_sees_globals_allocation_and_io(tmp_path, pic):
    """The audit above is not blind: a counter, a writable table, malloc and printf show."""
    src = tmp_path / "bad.c"
    src.write_text("#include <stdio.h>\n#include <stdlib.h>\n"
                   "static int calls;\ndouble scale = 2.0;\nconst double *keep;\n"
                   "double *grab(double x) { double *p = malloc(sizeof *p); ++calls;\n"
                   "  printf(\"%g\\n\", x); if (p) *p = x * scale; keep = p; return p; }\n")
    writable, outside, _, _ = _audit([src], tmp_path, pic)
    assert {name for _, _, name in writable} >= {"calls", "scale", "keep"}
    assert {"malloc", "printf"} <= outside


def test_no_compiler_gives_one_line_naming_what_to_install(monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))      # an empty folder: no cc, gcc, clang
    monkeypatch.delenv("CC", raising=False)
    assert build.find_compiler() is None
    with pytest.raises(build.NoCompilerError) as info:
        build.build_test_library(tmp_path)
    msg = str(info.value)
    assert "\n" not in msg and "no C compiler found" in msg and "install" in msg
    assert not list(tmp_path.iterdir())          # nothing generated or half-built


def test_two_builds_in_different_folders_give_the_same_bytes(tmp_path):
    """Reproducible: the same sources and table give the same library, wherever built."""
    libs = [_build_or_skip(tmp_path / name) for name in ("one", "another_folder")]
    assert libs[0].read_bytes() == libs[1].read_bytes()
    assert (tmp_path / "one" / gen_tables.DATA_FILE).read_bytes() == \
        (tmp_path / "another_folder" / gen_tables.DATA_FILE).read_bytes()

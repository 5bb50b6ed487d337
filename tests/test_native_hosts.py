"""The native FMU in hosts beyond fmpy and libcosimpy (issue 16, "Tests → Through FMI").

- **The libcosim C library, called from C** (tests/c_host/cosim_host.c, linked against the
  libcosimc.so that the libcosimpy wheel ships): no libpython in the process (the dynamic
  linker's LD_DEBUG=libs list), and every output of every step bit-identical to the Python
  law, on the FMU fuzz suite's generators; an input the law refuses makes libcosim stop the
  run with its "step not complete" simulation error (fmi2Discard), at exactly that input.
- **The ``ecos`` command-line host** (the ecospy wheel's binary), on an SSP directory that
  sets the parameters and a scenario that drives the input: every printed output is the
  law's value as ecos prints it.  ecos writes its CSV with ``std::to_string`` (C's ``%f``:
  six decimals), so bits cannot be compared; the parameters are chosen so that every
  nonzero output has at least six significant digits in that format (half of them eight or
  more), and the text is compared exactly.  ecos ignores an fmi2Discard from doStep: the
  step's outputs are then NaN and the FMU's state is kept, so the run continues as the law
  without that input.
- **fmu-manipulation-toolbox's checker** (``fmutool -check``: the FMI 2.0 XSD and its
  semantic rules): clean on the native FMU, and shown to catch a broken ModelStructure.

A machine without the tool skips with a message naming the package; the ``test`` extra in
pyproject.toml installs them all (tbb provides the libtbb.so.12 that ecos needs).
"""

from __future__ import annotations

import importlib.util
import math
import os
import platform
import re
import shutil
import site
import stat
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("fmpy")
if not (sys.platform.startswith("linux") and platform.machine() == "x86_64"):
    pytest.skip("the hosts' binaries in the libcosimpy and ecospy wheels used here are the "
                "x86-64 Linux ones", allow_module_level=True)

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from conftest import reference_law  # noqa: E402
from contact_fmu.native import build as core_build  # noqa: E402
from contact_fmu.native import fmu_build  # noqa: E402
from test_fmu_fuzz import INPUT, input_scale, inputs_of, parameter_sets, scales, walks  # noqa: E402

C_HOST_DIR = Path(__file__).resolve().parent / "c_host"
#: the outputs cosim_host.c prints, in its order, as ContactLaw's output attributes
REAL_ATTRS = ("force", "radius", "depth", "stiffness", "external_work", "energy_released")
#: libcosimc's COSIM_ERRC_SIMULATION_ERROR, which it reports for a step that an FMU refused
COSIM_SIMULATION_ERROR = 11


def settings_for(n):
    return settings(max_examples=n, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                           HealthCheck.function_scoped_fixture])


def bits(v):
    return struct.pack("<d", v).hex() if isinstance(v, float) else v


def law_row(law, o):
    """What cosim_host.c prints after a step, from the law's output ``o``."""
    return ([getattr(o, a) for a in REAL_ATTRS] + [law.omega]
            + [o.events, int(o.in_contact), int(o.small_strain_ok)])


def package_dir(name: str, why: str) -> Path:
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        pytest.skip(f"{name} is not installed ({why}; pip install '.[test]' installs it)")
    return Path(spec.submodule_search_locations[0])


@pytest.fixture(scope="module")
def native_fmu(tmp_path_factory):
    if core_build.find_compiler() is None:
        pytest.skip(core_build.install_hint())
    return fmu_build.build_native_fmu(tmp_path_factory.mktemp("native") / "ContactFMUNative.fmu")


# --- the libcosim C library, called from C ------------------------------------------------------
@pytest.fixture(scope="module")
def cosim_host(tmp_path_factory):
    lib_dir = package_dir("libcosimpy", "its wheel ships the libcosim C library") / "libcosimc"
    if not (lib_dir / "libcosimc.so").is_file():
        pytest.skip(f"libcosimpy has no libcosimc.so in {lib_dir}")
    cc = core_build.find_compiler()
    if cc is None:
        pytest.skip(core_build.install_hint())
    exe = tmp_path_factory.mktemp("cosim_host") / "cosim_host"
    r = subprocess.run([cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror",
                        "-o", str(exe), str(C_HOST_DIR / "cosim_host.c"), "-L", str(lib_dir),
                        "-lcosimc", f"-Wl,-rpath,{lib_dir}"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return exe


def host_env(**extra):
    """The environment without anything that would bring a Python in."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("LD_PRELOAD", "PYTHONHOME", "PYTHONPATH")}
    env.update(extra)
    return env


def run_cosim(exe, fmu, p, xs, **env):
    args = [str(exe), str(fmu)]
    for name, value in p.items():
        if name in ("control",):
            args.append(f"{name}={value}")
        elif name == "jkr_fast_path":
            args.append(f"{name}={int(value)}")
        else:
            args.append(f"{name}={float(value).hex()}")
    text = "".join(float(x).hex() + "\n" for x in xs)
    return subprocess.run(args, input=text, capture_output=True, text=True, timeout=120,
                          env=host_env(**env))


def parse_steps(stdout):
    rows, refused = [], None
    for line in stdout.splitlines():
        f = line.split()    # (libcosim's own log lines go to stdout too)
        if f[:1] == ["step"]:
            rows.append((float.fromhex(f[1]), [float.fromhex(v) for v in f[2:9]]
                         + [int(v) for v in f[9:12]]))
        elif f[:1] == ["refused"]:
            refused = (float.fromhex(f[1]), int(f[2]), " ".join(f[3:]))
    return rows, refused


@pytest.mark.parametrize("control,amp", [("displacement", 1e-6), ("load", 1e-7),
                                         ("compliant", 1e-6)])
def test_libcosim_from_c_without_libpython(native_fmu, cosim_host, control, amp):
    """An approach-retract cycle through libcosimc from C: the dynamic linker loads
    libcosimc and the FMU's binary but no libpython, and every output is the law's."""
    xs = [u * amp for u in (-2.0, -1.0, 0.5, 1.5, 3.0, 2.0, 1.0, 0.0, -0.5, -1.0, -2.0, -4.0)]
    r = run_cosim(cosim_host, native_fmu, {"control": control}, xs, LD_DEBUG="libs")
    assert r.returncode == 0, r.stdout + r.stderr[-3000:]
    loaded = [line for line in r.stderr.splitlines() if "calling init:" in line]
    assert any("libcosimc.so" in line for line in loaded), loaded
    assert any(native_fmu.stem + ".so" in line for line in loaded), loaded
    # libcosimc.so lives in site-packages (a path with "python" in it): look at the names
    names = [line.rsplit("/", 1)[-1] for line in loaded]
    assert not [n for n in names if "python" in n.lower()], names
    rows, refused = parse_steps(r.stdout)
    assert refused is None and [x for x, _ in rows] == xs
    law = reference_law(control)
    for x, row in rows:
        assert [bits(v) for v in row] == [bits(v) for v in law_row(law, law.step(x))], x
    assert rows[-1][1][7] == 2          # jumped in and pulled off


#: inputs the law refuses (in input scales; beyond X_MAX = 1e90 scales) or cannot take
SPECIAL = st.sampled_from([math.nan, math.inf, -math.inf, 1e95, -1e95])


@settings_for(60)
@given(p=parameter_sets(), walk=walks,
       special=st.one_of(st.none(), st.tuples(st.integers(0, 30), SPECIAL)))
def test_libcosim_from_c_fuzz_walks_bit_identical(native_fmu, cosim_host, p, walk, special):
    """The FMU fuzz suite's generators (random accepted parameters, all modes, walks with
    the critical inputs, tiny and huge steps, extreme inputs) through libcosimc: every output
    of every step is the law's, bit for bit.  A refused input ends the run there, as libcosim
    reports the FMU's fmi2Discard: a simulation error, "Step not complete"."""
    law = reference_law(p["control"], **{k: v for k, v in p.items() if k != "control"})
    xs = inputs_of(p, walk, law)
    if special is not None:
        i, s = special
        xs.insert(min(i, len(xs)), s * input_scale(p, p["control"]) if math.isfinite(s) else s)
    r = run_cosim(cosim_host, native_fmu, p, xs)
    rows, refused = parse_steps(r.stdout)
    for x, row in rows:
        assert [bits(v) for v in row] == [bits(v) for v in law_row(law, law.step(x))], (x, p)
    if len(rows) == len(xs):
        assert r.returncode == 0 and refused is None, r.stderr[-3000:]
        return
    # the first input the law refuses is where libcosim stops
    x = xs[len(rows)]
    with pytest.raises(ValueError):
        law.step(x)
    assert r.returncode == 4 and refused is not None, r.stdout + r.stderr[-3000:]
    assert bits(refused[0]) == bits(float(x)) or (math.isnan(x) and math.isnan(refused[0]))
    assert refused[1] == COSIM_SIMULATION_ERROR and "Step not complete" in refused[2], refused
    log = r.stdout + r.stderr      # the FMU's message, through libcosim's logger
    assert f"input {INPUT[p['control']]}:" in log and "fmi2Discard" in log, log


# --- ecos, the ecospy command-line host ---------------------------------------------------------
@pytest.fixture(scope="module")
def ecos(tmp_path_factory):
    """The ecos binary from the ecospy wheel, and the environment it runs in.  The wheel
    installs it without the execute bit (as data), so it is copied and made executable;
    it needs libtbb.so.12, which the tbb wheel installs into sys.prefix/lib (or the user
    base's lib with pip --user)."""
    src = package_dir("ecospy", "the ecos co-simulation command-line host") / "binaries" / "ecos"
    if not src.is_file():
        pytest.skip(f"ecospy has no ecos binary at {src}")
    exe = tmp_path_factory.mktemp("ecos") / "ecos"
    shutil.copyfile(src, exe)
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    paths = [str(Path(sys.prefix) / "lib"), str(Path(site.getuserbase()) / "lib")] + \
        [p for p in os.environ.get("LD_LIBRARY_PATH", "").split(":") if p]
    env = host_env(LD_LIBRARY_PATH=":".join(paths))
    r = subprocess.run([str(exe), "-v"], capture_output=True, text=True, env=env, timeout=60)
    if r.returncode != 0 and "libtbb" in r.stderr:
        pytest.skip("ecos needs libtbb.so.12: pip install tbb (" + r.stderr.strip() + ")")
    assert r.returncode == 0, r.stderr
    return exe, env


#: Parameters in the law's accepted box (R at its top, 1e3 m) whose outputs are large in SI
#: units, so that ecos's six decimals carry six or more significant digits: the FMU's start
#: values scaled by 1e7 in length (omega stays 1.04).
ECOS_PARAMS = {"R": 1e3, "mu": 1e3, "sigma": 2e5, "W": 1e3, "nu": 0.5}


def ssp_dir(dest: Path, fmu: Path, params: dict) -> Path:
    """An SSP system directory: one component, the FMU, with the parameters inline."""
    dest.mkdir()
    shutil.copyfile(fmu, dest / fmu.name)
    values = "".join(
        f'<ssv:Parameter name="{k}">'
        + (f'<ssv:String value="{v}"/>' if isinstance(v, str) else f'<ssv:Real value="{v!r}"/>')
        + "</ssv:Parameter>\n" for k, v in params.items())
    (dest / "SystemStructure.ssd").write_text(f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription name="Contact" version="1.0"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
 <ssd:System name="ContactSystem">
  <ssd:Elements>
   <ssd:Component name="contact" source="{fmu.name}">
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
     <ssv:ParameterSet version="1.0" name="case"><ssv:Parameters>
{values}     </ssv:Parameters></ssv:ParameterSet>
    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
   </ssd:Component>
  </ssd:Elements>
 </ssd:System>
</ssd:SystemStructureDescription>
""")
    return dest


def scenario(path: Path, variable: str, xs, h: float) -> Path:
    """An ecos scenario that sets ``contact::variable`` to xs[i] at t = i h."""
    actions = "".join(f'<ecos:action t="{i * h!r}"><ecos:variable id="contact::{variable}">'
                      f'<ecos:real value="{x!r}"/></ecos:variable></ecos:action>\n'
                      for i, x in enumerate(xs))
    path.write_text('<?xml version="1.0" encoding="UTF-8"?>\n<ecos:Scenario xmlns:ecos='
                    '"http://github.com/Ecos-platform/libecos/resources/schema/ScenarioConfig"'
                    f' eps="{h / 100!r}">\n{actions}</ecos:Scenario>\n')
    return path


def ecos_text(v) -> str:
    """A value as ecos's CSV writes it: std::to_string, i.e. C's "%f" (booleans as 0/1)."""
    return "%f" % v if isinstance(v, float) else str(int(v))


@pytest.mark.parametrize("control", ["displacement", "load", "compliant"])
def test_ecos_command_line_runs_it_like_the_law(native_fmu, ecos, tmp_path, control):
    """``ecos simulate`` on an SSP directory (the parameters) with a scenario (the input,
    one value a step, including a NaN that the FMU refuses): every Real, Integer and Boolean
    output of every step is the law's, in the text ecos prints it with."""
    exe, env = ecos
    p = dict(ECOS_PARAMS, control=control)
    if control == "compliant":
        p["k_support"] = scales(p)[3]     # [N/m]: the contact's stiffness scale
    law = reference_law(control, **{k: v for k, v in p.items() if k != "control"})
    scale = 4.0 * input_scale(p, control)
    # 20 steps (ecos divides by a tenth of the step count: fewer than 10 steps end in
    # SIGFPE, an integer division by zero in its progress report)
    xs = [u * scale for u in (-2.0, -1.0, -0.1, 0.05, 0.15, 0.3, 0.6, 1.0, math.nan, 1.5, 1.0,
                              0.5, 0.2, 0.0, -0.05, -0.1, -0.2, -0.5, -1.0, -2.0)]
    h = 2.0 ** -6       # exact multiples: ecos counts its steps in floating point
    system = ssp_dir(tmp_path / "system", native_fmu, p)
    scen = scenario(tmp_path / "scenario.xml", INPUT[control], xs, h)
    r = subprocess.run([str(exe), "simulate", "--path", str(system), "--parameterSet", "case",
                        "--scenarioConfig", str(scen), "--stepSize", repr(h),
                        "--stopTime", repr(len(xs) * h), "--noParallel"],
                       capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    lines = (tmp_path / "system.csv").read_text().splitlines()
    header = [c.strip() for c in lines[0].split(",")]
    rows = [[c.strip() for c in line.split(",")] for line in lines[1:]]
    col = {h.split("::")[1].split("[")[0]: i for i, h in enumerate(header) if "::" in h}
    assert len(rows) == len(xs) + 1            # the initial row, then one a step
    names = ("F", "a", "depth", "k_contact", "W_ext", "E_released", "omega", "events",
             "in_contact", "small_strain_ok")
    attrs = REAL_ATTRS + ("omega", "events", "in_contact", "small_strain_ok")
    digits = []
    for x, row in zip(xs, rows[1:]):           # row i + 1: after the step at xs[i]
        assert row[col[INPUT[control]]] == ecos_text(x)
        if math.isnan(x):                      # refused (fmi2Discard, ignored by ecos)
            with pytest.raises(ValueError):
                law.peek(x)
            assert all(row[col[n]] == "nan" for n in names[:6]), row
            continue
        o = law.step(x)
        expect = {n: (law.omega if a == "omega" else getattr(o, a)) for n, a in zip(names, attrs)}
        assert {n: row[col[n]] for n in names} == {n: ecos_text(v) for n, v in expect.items()}, x
        digits += [len(row[col[n]].lstrip("-0.").replace(".", "")) for n in names[:6]
                   if expect[n] != 0.0]
    assert o.events == 2 and int(rows[-1][col["events"]]) == 2
    assert min(digits) >= 6 and sorted(digits)[len(digits) // 2] >= 8, digits   # not vacuous


# --- fmu-manipulation-toolbox's checker ---------------------------------------------------------
def fmutool_check(fmu: Path):
    package_dir("fmu_manipulation_toolbox", "its fmutool -check is an FMU checker")
    return subprocess.run([sys.executable, "-m", "fmu_manipulation_toolbox", "-input", str(fmu),
                           "-check"], capture_output=True, text=True, timeout=120)


def test_fmu_manipulation_toolbox_check_is_clean(native_fmu):
    r = fmutool_check(native_fmu)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "This FMU seems to be compliant with FMI-2.0." in out, out
    assert "No semantic error against the FMI-2 standard." in out, out
    assert "ERROR" not in out, out


def test_fmu_manipulation_toolbox_check_catches_a_broken_model_structure(native_fmu, tmp_path):
    """The same check on a copy whose ModelStructure drops the output F: it must fail."""
    broken = tmp_path / native_fmu.name
    with zipfile.ZipFile(native_fmu) as src, zipfile.ZipFile(broken, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                from fmpy import read_model_description
                md = read_model_description(str(native_fmu))
                f_index = [v.name for v in md.modelVariables].index("F") + 1
                text = data.decode()
                a, b = text.index("<Outputs>"), text.index("</Outputs>")
                outputs, n = re.subn(rf'<Unknown index="{f_index}"[^>]*/>', "", text[a:b])
                assert n == 1, text[a:b]
                data = (text[:a] + outputs + text[b:]).encode()
            dst.writestr(item, data)
    r = fmutool_check(broken)
    out = r.stdout + r.stderr
    assert r.returncode != 0, out
    assert "Output 'F' is not listed in <Outputs>" in out, out

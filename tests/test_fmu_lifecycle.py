"""FMU instance lifecycle through pythonfmu 0.7's binary: instantiate/free cycles, and exit.

pythonfmu's ``findClass`` (PySlaveInstance.cpp, once per fmi2Instantiate) executes the slave
file a second time with the module's dict as globals and a fresh dict as locals, then
``Py_DECREF``s the module dict, which it only borrowed, and leaks a list of the classes that
execution defined (so one fresh copy of the slave class, about 66 kB, per instantiation).
The slave compensates (see contact_fmu/fmu/slave.py and docs/pythonfmu-bugs.md): it takes one
reference to its module dict in that second execution and leaves only its own class in the
locals.  These tests check both in-process (a simulated findClass) and through the binary
(2000 cycles in one child process; CONTACT_FMU_LIFECYCLE_CYCLES overrides the count).

At process exit pythonfmu's library destructor writes into its already destroyed
``std::shared_ptr<PyState>`` (a use-after-free that corrupts the heap; with NumPy in a C host
the next free() aborts).  The slave schedules the library's own release with __cxa_atexit so
that it runs first; the exit tests check that Python hosts (fmpy, NumPy imported, several
library copies) and a C host whose FMU runtime imports NumPy (SIGABRT in every run before)
exit 0 when they exit normally (CONTACT_FMU_EXIT_RUNS runs each, default 5).  The release is
registered under the binary's own __dso_handle, so nothing is pinned: the copy tests check
that a closed copy (every fmpy.simulate_fmu call extracts one) is unmapped, that every loaded
copy has its release, that valgrind sees no invalid access at exit with copies still open,
and the memory per fresh extraction.
"""

from __future__ import annotations

import ctypes
import gc
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

pytest.importorskip("pythonfmu")

from contact_fmu.fmu import slave as fmu_slave  # noqa: E402

CYCLES = max(300, int(os.environ.get("CONTACT_FMU_LIFECYCLE_CYCLES", "2000")))
EXIT_RUNS = max(1, int(os.environ.get("CONTACT_FMU_EXIT_RUNS", "5")))


def test_findclass_execution_takes_one_dict_reference_and_keeps_only_the_class():
    """What findClass does, in Python: exec the file with (module dict, fresh locals)."""
    module_dict = vars(fmu_slave)
    code = compile(Path(fmu_slave.__file__).read_text(encoding="utf-8"), fmu_slave.__file__,
                   "exec")
    for _ in range(3):
        gc.collect()
        before = sys.getrefcount(module_dict)
        namespace: dict = {}
        exec(code, module_dict, namespace)
        # the locals hold the module's own class (the one findClass then takes by name) ...
        assert namespace == {"ContactFMUSlave": fmu_slave.ContactFMUSlave}
        del namespace
        gc.collect()                       # the fresh copies are garbage: nothing keeps them
        # ... and the module dict gained exactly the one reference findClass will drop
        assert sys.getrefcount(module_dict) == before + 1
        ctypes.pythonapi.Py_DecRef(ctypes.py_object(module_dict))   # findClass's DECREF
        assert sys.getrefcount(module_dict) == before
    # an import (globals is locals) takes no reference and keeps its whole namespace
    assert len(vars(fmu_slave)) > 50 and "_findclass_locals" in vars(fmu_slave)


# Child process: CYCLES x (FMU2Slave, fmi2Instantiate, [every 10th: initialize, 3 steps,
# 2 x fmi2Reset], fmi2FreeInstance), with measurements at checkpoints.  fmi2Reset calls the
# slave's __init__ again but not findClass: the dict's count must not move with it either.
CYCLE_SCRIPT = r'''
import gc, json, os, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

fmu, cycles = sys.argv[1], int(sys.argv[2])
md = read_model_description(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
unzipped = extract(fmu)
module_name = open(os.path.join(unzipped, "resources", "slavemodule.txt")).read().strip()


def rss_kB():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024


rows = []
for i in range(cycles + 1):
    if i in (1, 10, 100, 200, cycles) or i % 250 == 0:
        gc.collect()
        d = vars(sys.modules[module_name]) if i else None
        rows.append({"cycle": i, "rss_kB": rss_kB(), "gc_objects": len(gc.get_objects()),
                     "dict_refs": sys.getrefcount(d) - 1 if i else None,
                     "dict_referrers": len(gc.get_referrers(d)) if i else None})
    if i == cycles:
        break
    f = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=f"c{i}")
    f.instantiate()
    if i % 10 == 0:
        for _ in range(3):
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
            f.exitInitializationMode()
            for k in range(3):
                f.setReal([vr["delta"]], [1e-7 * k])
                f.doStep(k * 1e-3, 1e-3)
                f.getReal([vr["F"]])
            f.reset()
        f.terminate()
    f.freeInstance()

module = sys.modules[module_name]
cls = next(v for k, v in vars(module).items() if k.startswith("ContactFMUSlave_"))
gc.collect()
print(json.dumps({
    "rows": rows,
    "instances_alive": sum(isinstance(o, cls) for o in gc.get_objects()),
    "classes_named_like_the_slave": sum(isinstance(o, type) and o.__name__ == cls.__name__
                                        for o in gc.get_objects()),
}), flush=True)
# and a normal exit (interpreter finalization, then the C library's exit handlers)
'''


@pytest.mark.slow
def test_instantiate_free_cycles_in_one_process(built_fmu, tmp_path):
    """CYCLES instantiate/free cycles through fmpy in one process: no crash, the module
    dict's count stays what its referrers explain, no instance or class copy survives, and
    memory grows by at most 4 kB per cycle (+ 2 MiB) from cycle 200 on.

    The bound: after the slave's fix pythonfmu still leaks, per fmi2Instantiate, the MRO
    list of the one class findClass sees (4 items), 4 class reprs and their 4 UTF-8 copies
    (about 130 bytes each), the name's UTF-8 copy and the resources path it inserts into
    sys.path, and per logged message its text (one per initialization here): tracemalloc
    counts 1.1 kB per cycle, RSS grew 1.4 kB per cycle over 2000 cycles.  4 kB leaves room
    for the allocator and is 16 times less than the 66 kB per cycle of the class copies
    (before the fix: 67 kB per cycle, 88 GC objects per cycle, refs - referrers -1 per
    cycle); the 2 MiB cover the allocator's 1 MiB arenas.
    """
    proc = subprocess.run([sys.executable, "-c", CYCLE_SCRIPT, str(built_fmu), str(CYCLES)],
                          capture_output=True, text=True, timeout=60 + 0.5 * CYCLES,
                          cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    rows = {r["cycle"]: r for r in got["rows"]}
    assert max(rows) == CYCLES
    # refs - referrers is constant: every reference to the dict is one that a live object
    # holds (before the fix it fell by one per cycle, towards freeing a live dict)
    drift = {c: r["dict_refs"] - r["dict_referrers"] for c, r in rows.items() if c}
    assert len(set(drift.values())) == 1, drift
    assert got["instances_alive"] == 0
    assert got["classes_named_like_the_slave"] == 1
    first, last = rows[200], rows[CYCLES]
    span = CYCLES - 200
    assert last["rss_kB"] - first["rss_kB"] < 4.0 * span + 2048, got["rows"]
    # one GC-tracked object per cycle: the leaked MRO list (was about 90 per cycle)
    assert (last["gc_objects"] - first["gc_objects"]) / span < 1.5, got["rows"]


# --- exit ---------------------------------------------------------------------------------------
def test_release_is_scheduled_only_for_a_loaded_pythonfmu_binary(built_fmu, tmp_path,
                                                                  monkeypatch):
    """Without a loaded binary of this FMU (the build's and tier-1 instances) nothing is
    registered, nothing is pinned and nothing is loaded."""
    calls = []
    real = fmu_slave._libc_functions()
    dlopen, cxa_atexit = real[0], real[5]

    def spy_dlopen(path, flags):
        calls.append(("dlopen", path, flags))
        return dlopen(path, flags)

    def spy_cxa_atexit(fn, arg, dso):
        calls.append(("__cxa_atexit", fn, dso))
        return cxa_atexit(fn, arg, dso)

    monkeypatch.setattr(fmu_slave, "_LIBC", [(spy_dlopen, *real[1:5], spy_cxa_atexit)])
    resources = tmp_path / "fmu" / "resources"
    (tmp_path / "fmu" / "binaries" / "linux64").mkdir(parents=True)
    resources.mkdir()
    import zipfile

    with zipfile.ZipFile(built_fmu) as z:    # the real binary, on disk but never loaded
        (tmp_path / "fmu" / "binaries" / "linux64" / f"{fmu_slave.MODEL_NAME}.so").write_bytes(
            z.read(f"binaries/linux64/{fmu_slave.MODEL_NAME}.so"))
    for where in (None, str(tmp_path), str(resources)):
        fmu_slave._schedule_pythonfmu_release(where)
        fmu_slave.ContactFMUSlave(instance_name="t", resources=where)
    # the binary was looked for (only with RTLD_NOLOAD) and not found: no registration
    looked = [c for c in calls if c[0] == "dlopen"]
    assert looked and all(flags & os.RTLD_NOLOAD and not flags & os.RTLD_NODELETE
                          for _, _, flags in looked)
    assert not [c for c in calls if c[0] == "__cxa_atexit"]
    assert str(resources) not in fmu_slave._EXIT_RELEASE_RESOURCES
    with open("/proc/self/maps") as maps:
        assert str(tmp_path) not in maps.read()


# Child process: random sequences of what hosts do with FMU copies, each op followed by
# checks.  "new": extract to a fresh folder, load that copy, instantiate, initialize, step;
# "again": one more instance (and library reference) on a copy in use; "free": free one
# instance and close its library reference (fmpy's freeInstance), deleting the folder once
# none is left, as fmpy does; "sim": fmpy.simulate_fmu (extract, run, free, close, delete).
# After every op the copies mapped must be exactly those in use, plus the first one loaded in
# the process, which glibc pins for its STB_GNU_UNIQUE symbols (mode "dso"), or every copy
# ever loaded (mode "pinned": the slave's fallback, forced by hiding __dso_handle).  After
# every load, the slave must have registered that copy's own finalizePythonInterpreter
# (mode "dso": under a dso handle inside that copy's mapping that points to itself).  The
# instances still open at the end stay open: the process exits with copies loaded.
COPIES_SCRIPT = r"""
import ctypes, importlib, json, os, random, shutil, sys
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

fmu, seeds, n_ops, mode = sys.argv[1], json.loads(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
md = read_model_description(fmu)
ident = md.coSimulation.modelIdentifier
libc = ctypes.CDLL(None)
libc.dlopen.restype, libc.dlopen.argtypes = ctypes.c_void_p, [ctypes.c_char_p, ctypes.c_int]
libc.dlsym.restype, libc.dlsym.argtypes = ctypes.c_void_p, [ctypes.c_void_p, ctypes.c_char_p]
libc.dlclose.argtypes = [ctypes.c_void_p]


def so(folder):
    return os.path.join(os.path.abspath(folder), "binaries", "linux64", ident + ".so")


def mappings():
    out = {}
    with open("/proc/self/maps") as f:
        for line in f:
            parts = line.rstrip("\n").split(None, 5)
            path = parts[5].removesuffix(" (deleted)") if len(parts) == 6 else ""
            if path.endswith("/" + ident + ".so"):
                lo, hi = (int(x, 16) for x in parts[0].split("-"))
                out.setdefault(path, []).append((lo, hi))
    return out


# Import the slave module first (pythonfmu's findClass then finds it in sys.modules) and
# record every __cxa_atexit call it makes.
first_dir = extract(fmu)
sys.path.insert(0, os.path.join(first_dir, "resources"))
name = open(os.path.join(first_dir, "resources", "slavemodule.txt")).read().strip()
slave = importlib.import_module(name)
sys.path.pop(0)
registrations = []
real = slave._libc_functions()


def cxa(fn, arg, dso):
    registrations.append((fn, dso))
    return real[5](fn, arg, dso)


slave._LIBC[0] = (*real[:5], cxa)
if mode == "pinned":
    slave._dso_handle = lambda *args: None

live, first, ever, problems, unused = [], None, set(), [], [first_dir]
loaded_at, checked = {}, {"maps": 0, "registrations": 0, "fresh_copies": 0}


def check_registration(path):
    h = libc.dlopen(path.encode(), os.RTLD_NOW | os.RTLD_NOLOAD)
    try:
        release = libc.dlsym(h, b"finalizePythonInterpreter")
    finally:
        libc.dlclose(h)
    mine = [dso for fn, dso in registrations[loaded_at[path]:] if fn == release]
    ranges = mappings().get(path, [])
    if mode == "dso":
        good = [d for d in mine if d and any(lo <= d < hi for lo, hi in ranges)
                and ctypes.c_size_t.from_address(d).value == d]
    else:
        good = [d for d in mine if d is None]
    if not good:
        problems.append(f"no release registered for {path} since it was loaded: {mine}")
    checked["registrations"] += 1


def open_instance(folder, tag):
    path = so(folder)
    if path not in mappings():
        loaded_at[path] = len(registrations)
        checked["fresh_copies"] += 1
    f = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=ident,
                  instanceName=tag)
    f.instantiate()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.doStep(0.0, 1e-3)
    live.append((f, folder))
    check_registration(path)


for seed in seeds:
    rng = random.Random(seed)
    for k in range(n_ops):
        op = rng.choice(["new", "new", "again", "free", "free", "sim"])
        if op == "again" and not live or op == "free" and not live:
            op = "new"
        if op == "new":
            open_instance(unused.pop() if unused else extract(fmu), f"s{seed}k{k}")
        elif op == "again":
            open_instance(rng.choice(live)[1], f"s{seed}k{k}a")
        elif op == "free":
            f, folder = live.pop(rng.randrange(len(live)))
            f.terminate()
            f.freeInstance()
            if all(d != folder for _, d in live):
                shutil.rmtree(folder, ignore_errors=True)
        else:
            simulate_fmu(fmu, stop_time=0.003, output_interval=1e-3)
        now = set(mappings())
        if first is None and now:
            first = sorted(now)[0]
        ever |= now
        in_use = {so(d) for _, d in live}
        expected = (in_use | {first}) if mode == "dso" else ever
        if now != expected or not in_use <= now:
            problems.append(f"seed {seed} op {k} ({op}): mapped {sorted(now)}, "
                            f"expected {sorted(expected)}")
        checked["maps"] += 1

print(json.dumps({"problems": problems, "checked": checked, "open_at_exit": len(live),
                  "copies_at_exit": len(mappings()), "ever": len(ever),
                  "pinned": len(slave._EXIT_RELEASE_PINNED)}), flush=True)
# exit normally, with the copies still open loaded (their releases must run first)
"""


def run_copies_script(fmu, seeds, n_ops, mode="dso", prefix=(), env=None, timeout=300):
    proc = subprocess.run([*prefix, sys.executable, "-c", COPIES_SCRIPT, str(fmu),
                           json.dumps(list(seeds)), str(n_ops), mode],
                          capture_output=True, text=True, timeout=timeout, env=env)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    return json.loads(proc.stdout.strip().splitlines()[-1]), proc


@pytest.mark.parametrize("mode", ["dso", "pinned"])
def test_fmu_copies_are_unmapped_when_closed_and_each_loaded_copy_has_its_release(
        built_fmu, mode):
    """Random sequences of fresh extractions, extra instances, frees and simulate_fmu calls:
    a copy the host has closed is unmapped (only the process's first copy, which glibc pins,
    stays), every loaded copy has its own release registered under its own dso handle — also
    a copy loaded where a closed one's handle was (glibc reuses them) — and the process exits
    0 with copies still open.  In the fallback (no __dso_handle found) every copy is pinned
    and registered for exit() alone, as before.  Before the fix every closed copy stayed
    mapped (one per simulate_fmu call, about 300 KiB each)."""
    got, _ = run_copies_script(built_fmu, seeds=(1, 2, 3), n_ops=10, mode=mode)
    assert got["problems"] == []
    assert got["checked"]["maps"] == 30
    assert got["checked"]["fresh_copies"] >= 6 and got["checked"]["registrations"] >= 10
    assert got["ever"] >= 6                                   # copies were loaded and closed
    if mode == "dso":
        assert got["pinned"] == 0
        assert got["copies_at_exit"] <= got["open_at_exit"] + 1 < got["ever"]
    else:
        assert got["pinned"] >= 1 and got["copies_at_exit"] == got["ever"]


@pytest.mark.slow
def test_python_host_exit_with_fmu_copies_open_makes_no_invalid_access(built_fmu):
    """The deterministic form of the Python-host exit check, over a sequence in which
    copies are closed and unmapped, new ones loaded and some left open at exit: valgrind
    sees no invalid read or write in the FMU binary (without the slave's release: one per
    copy open at exit, in finalizePythonInterpreter called from _dl_fini)."""
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("needs valgrind")
    env = {**os.environ, "PYTHONMALLOC": "malloc"}
    got, proc = run_copies_script(built_fmu, seeds=(6,), n_ops=8, env=env, timeout=1200,
                                  prefix=(valgrind, "--num-callers=20"))
    assert got["problems"] == []
    # copies were closed and unmapped, and besides the first (pinned) one more is open at exit
    assert got["ever"] > got["copies_at_exit"] >= 2 and got["open_at_exit"] >= 1
    assert "ERROR SUMMARY" in proc.stderr      # valgrind did run and report
    bad = [b for b in invalid_accesses(proc.stderr) if f"{fmu_slave.MODEL_NAME}.so" in b]
    assert not bad, "\n\n".join(bad)


@pytest.mark.slow
def test_memory_per_fresh_extraction(built_fmu):
    """200 fmpy.simulate_fmu calls, each on a fresh extraction, after 10 warm-up calls:
    at most 16 KiB more resident per call (issue 15's goal; the trivial pythonfmu FMU
    measures about 9 KiB, pythonfmu's own leaks), and no copy of the binary more mapped
    (before the fix: about 300 KiB and one mapped copy per call).  Garbage is collected
    after every call (see contact_fmu.bench.extraction_leak)."""
    from contact_fmu.bench import extraction_leak

    got = extraction_leak.run_child(built_fmu, calls=200, warmup=10)
    assert got["before"]["copies"] == got["after"]["copies"] == 1, got
    assert got["kib_per_call"] <= extraction_leak.GOAL_KIB_PER_CALL, got


# Child process: a Python host with NumPy imported runs 3 instances, each from its own
# extraction (3 copies of pythonfmu's library, 3 PyStates), steps, frees and exits normally.
PYTHON_HOST_SCRIPT = r'''
import sys
import numpy  # noqa: F401  (a typical Python host has it loaded)
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

fmu = sys.argv[1]
md = read_model_description(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
fs = []
for i in range(3):
    f = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=f"i{i}")
    f.instantiate()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    fs.append(f)
for k in range(40):
    for f in fs:
        f.setReal([vr["delta"]], [1e-7 * (k % 10 - 3)])
        f.doStep(k * 1e-3, 1e-3)
        f.getReal([vr["F"]])
for f in fs:
    f.terminate()
    f.freeInstance()
slave = sys.modules[open(f"{fs[0].unzipDirectory}/resources/slavemodule.txt").read().strip()]
print("scheduled", len(slave._EXIT_RELEASE_SCHEDULED), flush=True)
'''


def test_python_host_exits_cleanly(built_fmu, tmp_path):
    """EXIT_RUNS runs of a Python host with 3 library copies and NumPy: every one exits 0
    (the release of each copy was scheduled)."""
    runs = [subprocess.run([sys.executable, "-c", PYTHON_HOST_SCRIPT, str(built_fmu)],
                           capture_output=True, text=True, timeout=300, cwd=tmp_path)
            for _ in range(EXIT_RUNS)]
    for r in runs:
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-4000:]
        assert r.stdout.split()[-2:] == ["scheduled", "3"]


@pytest.fixture(scope="module")
def numpy_runtime_fmu(tmp_path_factory):
    """The contact FMU with ``import numpy`` added to its slave script (nothing else): in a
    C host that aborted at exit in every run before the fix ("free(): corrupted unsorted
    chunks" in the destructor of the libgfortran that NumPy's OpenBLAS loads)."""
    pytest.importorskip("numpy")
    from contact_fmu.fmu import build as fmu_build

    render = fmu_build.render_slave

    def render_with_numpy(tag, name):
        text = render(tag, name)
        assert text.count("\nimport copy\n") == 1
        return text.replace("\nimport copy\n",
                            "\nimport copy\nimport numpy  # noqa: F401  (test variant)\n")

    mp = pytest.MonkeyPatch()
    mp.setattr(fmu_build, "render_slave", render_with_numpy)
    try:
        return fmu_build.build_fmu(tmp_path_factory.mktemp("numpy_runtime") / "ContactFMU.fmu")
    finally:
        mp.undo()


@pytest.mark.slow
def test_c_host_exits_cleanly_with_numpy_in_the_runtime(numpy_runtime_fmu, request):
    from contact_fmu.bench import c_host_exit as ch

    cc, libpython = ch.find_c_compiler(), ch.find_libpython()
    if cc is None or libpython is None or not ch.HOST_SOURCE.is_file():
        pytest.skip("needs a C compiler, a shared libpython (Linux) and the source tree")
    # A short folder, as tempfile.mkdtemp() gives: where the heap damage lands depends on
    # the lengths of the paths the FMU allocates; this is the layout measured to abort.
    short = Path(tempfile.mkdtemp(prefix="cfmu"))
    request.addfinalizer(lambda: shutil.rmtree(short, ignore_errors=True))
    host = ch.compile_host(short, cc)
    info = ch.read_fmu_info(ch.extract_fmu(numpy_runtime_fmu, short / "fmu"))
    case = ch.default_case()
    assert ch.runtime_imports_numpy(info, case)          # the configuration that aborted
    cmd, env = ch.host_command(host, info, case), ch.host_env(libpython)
    runs = [ch.run_host(cmd, env) for _ in range(EXIT_RUNS)]
    exits = [ch.exit_label(r.returncode) for r in runs]
    assert exits == ["0"] * EXIT_RUNS, runs[-1].stderr[-4000:]
    results = {r.stdout for r in runs}
    assert len(results) == 1
    got = ch.parse_results(results.pop())
    assert got["steps"] == 2 * case.steps + 1 and got["events"] == 2


@pytest.mark.slow
def test_c_host_exit_makes_no_invalid_access_in_the_fmu_binary(built_fmu, tmp_path):
    """The deterministic form of the exit check: valgrind sees no invalid read or write in
    pythonfmu's library (before the fix: one, in finalizePythonInterpreter at _dl_fini, 8
    bytes into the 128-byte PyState block freed by the static destructor), whatever the
    heap layout, and the run exits 0."""
    from contact_fmu.bench import c_host_exit as ch

    valgrind = shutil.which("valgrind")
    cc, libpython = ch.find_c_compiler(), ch.find_libpython()
    if valgrind is None or cc is None or libpython is None or not ch.HOST_SOURCE.is_file():
        pytest.skip("needs valgrind, a C compiler, a shared libpython and the source tree")
    host = ch.compile_host(tmp_path, cc)
    info = ch.read_fmu_info(ch.extract_fmu(built_fmu, tmp_path / "fmu"))
    env = {**ch.host_env(libpython), "PYTHONMALLOC": "malloc"}
    cmd = [valgrind, "--num-callers=20"] + ch.host_command(host, info, ch.default_case())
    run = ch.run_host(cmd, env, timeout=900)
    assert run.returncode == 0, run.stderr[-4000:]
    assert "ERROR SUMMARY" in run.stderr      # valgrind did run and report
    bad = [b for b in invalid_accesses(run.stderr) if f"{info.model_identifier}.so" in b]
    assert not bad, "\n\n".join(bad)


def invalid_accesses(report: str) -> list[str]:
    """valgrind's 'Invalid read/write/free' records (each up to its blank ==pid== line)."""
    records, current = [], None
    for line in report.splitlines():
        if re.match(r"==\d+== Invalid (read|write|free)", line):
            current = [line]
        elif current is not None:
            if re.fullmatch(r"==\d+== ?", line):
                records.append("\n".join(current))
                current = None
            else:
                current.append(line)
    return records


def test_extraction_leak_command_measures_the_trivial_control(capsys):
    """``python -m contact_fmu.bench.extraction_leak --fmu trivial``: builds the control FMU,
    runs it on fresh extractions and reports the growth and the mapped copies (the trivial
    FMU's first copy stays, pinned by glibc; the later ones are unmapped).  A loose goal, so
    that the exit status reflects the copies, not a 4-call RSS figure."""
    from contact_fmu.bench import extraction_leak

    assert extraction_leak.main(["--fmu", "trivial", "--calls", "4", "--warmup", "2",
                                 "--goal", "1e6"]) == 0
    out = capsys.readouterr().out
    assert "2 calls, then 4 more; garbage collected after every call" in out
    assert "copies of the binary mapped: 1 -> 1" in out and "goal" in out and "met" in out
    assert re.search(r"-?\d+\.\d KiB per call", out)

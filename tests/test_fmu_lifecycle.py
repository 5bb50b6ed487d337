"""FMU instance lifecycle through pythonfmu 0.7's binary: many instantiate/free cycles.

pythonfmu's ``findClass`` (PySlaveInstance.cpp, once per fmi2Instantiate) executes the slave
file a second time with the module's dict as globals and a fresh dict as locals, then
``Py_DECREF``s the module dict, which it only borrowed, and leaks a list of the classes that
execution defined (so one fresh copy of the slave class, about 66 kB, per instantiation).
The slave compensates (see contact_fmu/fmu/slave.py and docs/pythonfmu-bugs.md): it takes one
reference to its module dict in that second execution and leaves only its own class in the
locals.  These tests check both in-process (a simulated findClass) and through the binary
(2000 cycles in one child process; CONTACT_FMU_LIFECYCLE_CYCLES overrides the count).
"""

from __future__ import annotations

import ctypes
import gc
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("pythonfmu")

from contact_fmu.fmu import slave as fmu_slave  # noqa: E402

CYCLES = max(300, int(os.environ.get("CONTACT_FMU_LIFECYCLE_CYCLES", "2000")))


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
os._exit(0)   # the exit itself is another story (pythonfmu's exit-time use-after-free)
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

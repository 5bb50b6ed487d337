"""Tier 3: an independent importer, OSP libcosim (libcosimpy), runs the built FMU.

libcosim loads the FMU with its own FMI library (FMI Library), sets the start values in
initialization mode, and steps it with its fixed-step algorithm; an override manipulator
sets the input before each step and a last-value observer reads the outputs after it.
The outputs must equal fmpy's hand-written FMU2Slave loop for the same cycle.  libcosim
runs in a child process (this file run as a script): it aborts its host process when a
model reports fmi2Fatal from a worker thread, which would take the test session with it.

Also a minimal C host (compiled on the fly if a compiler exists): it shows that pythonfmu's
binary runs outside Python only when libpython is loaded into the process first.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pythonfmu")
fmpy = pytest.importorskip("fmpy")
pytest.importorskip("libcosimpy", reason="libcosimpy (OSP libcosim) is not installed")

from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level  # noqa: E402
from libcosimpy.CosimManipulator import CosimManipulator  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402

from contact_fmu.law import ContactParameters  # noqa: E402

REALS = ["F", "a", "depth", "k_contact", "W_ext", "E_released", "omega"]
BOOLS = ["in_contact", "small_strain_ok"]
INPUT_OF = {"displacement": "delta", "load": "F_applied"}
STEP_NS = 1_000_000          # libcosim counts time in nanoseconds: 1 ms


def cycle(control, **params):
    p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=0.02,
                          work_of_adhesion=params.get("W", 1e-4))
    if control == "load":
        return np.r_[np.linspace(0.0, 3.0, 15), np.linspace(3.0, -2.0, 15)] * p.P_scale
    return np.r_[np.linspace(-2.0, 3.0, 20), np.linspace(3.0, -4.0, 20)] * p.delta_scale


def run_libcosim(fmu, xs, control, reals, strings):
    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_step_size(step_size=STEP_NS)
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name="contact"))
    vr = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    manipulator = CosimManipulator.create_override()
    observer = CosimObserver.create_last_value()
    execution.add_manipulator(manipulator=manipulator)
    execution.add_observer(observer=observer)
    for name, value in reals.items():
        assert execution.real_initial_value(index, vr[name], value)
    for name, value in strings.items():
        assert execution.string_initial_value(index, vr[name], value)
    rows = []
    for x in xs:
        manipulator.slave_real_values(index, [vr[INPUT_OF[control]]], [float(x)])
        assert execution.step()
        bools = observer.last_boolean_values(index, [vr[n] for n in BOOLS])
        rows.append(tuple(observer.last_real_values(index, [vr[n] for n in REALS]))
                    + tuple(bool(b) for b in bools)
                    + tuple(observer.last_integer_values(index, [vr["events"]])))
    status = execution.status()
    return rows, {"error_code": int(status.error_code), "current_time": int(status.current_time)}


def run_fmpy(fmu, xs, control, reals, strings):
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    f = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmpy")
    f.instantiate()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    for name, value in reals.items():
        f.setReal([vr[name]], [value])
    for name, value in strings.items():
        f.setString([vr[name]], [value])
    f.exitInitializationMode()
    rows, t = [], 0.0
    for x in xs:
        f.setReal([vr[INPUT_OF[control]]], [float(x)])
        f.doStep(t, STEP_NS * 1e-9)
        t += STEP_NS * 1e-9
        rows.append(tuple(f.getReal([vr[n] for n in REALS]))
                    + tuple(bool(b) for b in f.getBoolean([vr[n] for n in BOOLS]))
                    + tuple(f.getInteger([vr["events"]])))
    f.terminate()
    f.freeInstance()
    return rows


def run_libcosim_in_child(fmu, xs, control, reals, strings):
    import contact_fmu

    env = dict(os.environ, PYTHONPATH=str(Path(contact_fmu.__file__).resolve().parents[1]))
    job = json.dumps({"fmu": str(fmu), "xs": [float(x) for x in xs], "control": control,
                      "reals": reals, "strings": strings})
    proc = subprocess.run([sys.executable, __file__, job], capture_output=True, text=True,
                          env=env, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    return [tuple(row) for row in got["rows"]], got["status"]


@pytest.mark.parametrize("control,reals", [
    ("displacement", {"W": 2e-4, "sigma": 0.01}),
    ("load", {}),
])
def test_libcosim_agrees_with_fmpy(built_fmu, control, reals):
    strings = {"control": control}
    xs = cycle(control, **reals)
    cosim, status = run_libcosim_in_child(built_fmu, xs, control, reals, strings)
    assert status == {"error_code": 0, "current_time": len(xs) * STEP_NS}
    assert cosim == run_fmpy(built_fmu, xs, control, reals, strings)
    events = [row[-1] for row in cosim]
    assert events[-1] == 2 and max(r[0] for r in cosim) > 0 > min(r[0] for r in cosim)


# --- a host that is not Python ------------------------------------------------------------------
C_HOST = r"""
/* Minimal FMI 2.0 co-simulation host in C: dlopen the FMU binary, initialize, step. */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>
typedef void *C;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*alloc)(size_t, size_t); void (*freeMem)(void *); void *stepFinished; void *env;
} Callbacks;
static void logger(void *e, const char *n, int s, const char *c, const char *m, ...) {}
int main(int argc, char **argv) {
    void *h = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!h) { printf("dlopen: %s\n", dlerror()); return 3; }
    C (*inst)(const char *, int, const char *, const char *, const Callbacks *, int, int)
        = dlsym(h, "fmi2Instantiate");
    int (*setup)(C, int, double, double, int, double) = dlsym(h, "fmi2SetupExperiment");
    int (*enter)(C) = dlsym(h, "fmi2EnterInitializationMode");
    int (*leave)(C) = dlsym(h, "fmi2ExitInitializationMode");
    int (*setReal)(C, const unsigned *, size_t, const double *) = dlsym(h, "fmi2SetReal");
    int (*getReal)(C, const unsigned *, size_t, double *) = dlsym(h, "fmi2GetReal");
    int (*doStep)(C, double, double, int) = dlsym(h, "fmi2DoStep");
    void (*freeInstance)(C) = dlsym(h, "fmi2FreeInstance");
    Callbacks cb = {logger, calloc, free, NULL, NULL};
    C c = inst("c", 1, argv[2], argv[3], &cb, 0, 0);
    if (!c || setup(c, 0, 0.0, 0.0, 0, 0.0) || enter(c) || leave(c)) return 4;
    unsigned vin = (unsigned)atoi(argv[4]), vout = (unsigned)atoi(argv[5]);
    for (int k = 6; k < argc; k++) {
        double x = atof(argv[k]), F;
        if (setReal(c, &vin, 1, &x) || doStep(c, 0.001 * k, 0.001, 1) || getReal(c, &vout, 1, &F))
            return 5;
        printf("%.17g\n", F);
    }
    freeInstance(c);
    return 0;   /* a normal exit: the slave makes pythonfmu's exit-time release safe */
}
"""


def test_c_host_runs_the_fmu_only_with_libpython_loaded(built_fmu, tmp_path):
    """pythonfmu's binary does not link libpython: a non-Python host must load it first.

    Then the results equal fmpy's, and the host returns normally from main with status 0
    (pythonfmu 0.7's exit-time use-after-free, which aborted such hosts, is defused by the
    slave: docs/pythonfmu-bugs.md; repeated runs in tests/test_c_host_exit.py).
    """

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None or not sys.platform.startswith("linux"):
        pytest.skip("needs a C compiler on Linux")
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        pytest.skip("this Python has no shared libpython to load into a C host")
    libpython = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    (tmp_path / "host.c").write_text(C_HOST)
    subprocess.run([cc, "-o", str(tmp_path / "host"), str(tmp_path / "host.c"), "-ldl"],
                   check=True, capture_output=True)
    unzip = tmp_path / "fmu"
    with zipfile.ZipFile(built_fmu) as z:
        z.extractall(unzip)
    md = read_model_description(str(built_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    xs = cycle("displacement")
    args = [str(tmp_path / "host"), str(unzip / "binaries" / "linux64" / "ContactFMU.so"),
            md.guid, (unzip / "resources").as_uri(), str(vr["delta"]), str(vr["F"])]
    args += [repr(float(x)) for x in xs]
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "LD_PRELOAD")}
    plain = subprocess.run(args, capture_output=True, text=True, env=env, timeout=60)
    assert plain.returncode == 3 and "undefined symbol" in plain.stdout
    env.update(LD_PRELOAD=str(libpython), PYTHONHOME=sys.base_prefix)
    loaded = subprocess.run(args, capture_output=True, text=True, env=env, timeout=60)
    assert loaded.returncode == 0, loaded.stdout + loaded.stderr
    F = [float(v) for v in loaded.stdout.split()]
    fmpy_rows = run_fmpy(built_fmu, xs, "displacement", {}, {})
    assert F == [row[0] for row in fmpy_rows]


if __name__ == "__main__":     # child process of run_libcosim_in_child
    job = json.loads(sys.argv[1])
    rows, status = run_libcosim(job["fmu"], job["xs"], job["control"], job["reals"],
                                job["strings"])
    print(json.dumps({"rows": rows, "status": status}), flush=True)
    # (a normal exit: this child aborted at exit ~1 run in 8 with "corrupted double-linked
    # list" until the slave defused pythonfmu's exit-time use-after-free)

"""What the FMI 2.0 and FMI 3.0 native FMU tests share (test_native_fmu*.py,
test_native_fmi3*.py): the fmpy host's protocol around one instance, and a fuzz walk's
inputs with the refused inputs inserted.

``HostBase`` holds the steps that are the same in both FMI versions; a subclass names the
calls that differ (``enter_initialization``, ``set_reals``/``get_reals``, ``get_integers``).
"""

from __future__ import annotations

import math
import shutil
import struct

from fmpy.fmi1 import FMICallException

from conftest import reference_law
from test_fmu_fuzz import INPUT, input_scale, inputs_of

#: the outputs in the order the tests compare them (``law_row``), the first N_REAL of them Reals
OUT_NAMES = ("F", "a", "depth", "k_contact", "W_ext", "E_released", "in_contact", "events",
             "small_strain_ok")
N_REAL = 6


class HostBase:
    """One fmpy instance (``self.fmu``, ``self.vr``, ``self.dir``, ``self.messages``, set by
    the subclass) driven through initialization, parameters, steps and outputs."""

    def enter_initialization(self):
        raise NotImplementedError

    def set_reals(self, vrs, values):
        raise NotImplementedError

    def get_reals(self, vrs):
        raise NotImplementedError

    def get_integers(self, vrs):
        raise NotImplementedError

    def start(self, p, reset=True):
        f = self.fmu
        if reset:
            f.reset()
        self.messages.clear()
        self.enter_initialization()
        self.set_parameters(p)
        f.exitInitializationMode()
        self.x_vr = [self.vr[INPUT[p.get("control", "displacement")]]]
        self.t = 0.0

    def set_parameters(self, p):
        for name, value in p.items():
            if name == "control":
                self.fmu.setString([self.vr[name]], [value])
            elif name == "jkr_fast_path":
                self.fmu.setBoolean([self.vr[name]], [value])
            else:
                self.set_reals([self.vr[name]], [float(value)])

    def outputs(self):
        f, vr = self.fmu, self.vr
        reals = self.get_reals([vr[n] for n in OUT_NAMES[:N_REAL]] + [vr["omega"]])
        return (tuple(reals[:N_REAL]) + (bool(f.getBoolean([vr["in_contact"]])[0]),
                                         self.get_integers([vr["events"]])[0],
                                         bool(f.getBoolean([vr["small_strain_ok"]])[0]),
                                         reals[N_REAL]))

    def step(self, x):
        """(status, response before the step, outputs after it)."""
        self.set_reals(self.x_vr, [x])
        before = self.outputs()
        try:
            self.fmu.doStep(self.t, 1e-3)
        except FMICallException as exc:
            return exc.status, before, self.outputs()
        self.t += 1e-3
        return 0, before, self.outputs()

    def close(self):
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def fuzz_inputs(p, walk, specials):
    """(the reference law for ``p``, the walk's inputs with each special (index, value) of
    ``specials`` inserted: finite ones scaled to the control's input scale)."""
    law = reference_law(p["control"], **{k: v for k, v in p.items() if k != "control"})
    xs = inputs_of(p, walk, law)
    scale = input_scale(p, p["control"])
    for i, s in sorted(specials, reverse=True):
        xs.insert(min(i, len(xs)), s * scale if math.isfinite(s) else s)
    return law, xs


def bits(v):
    """A float as its 8 bytes (so that -0.0, NaN payloads and the last bit count); other
    values as they are."""
    return struct.pack("<d", v) if isinstance(v, float) else v


def rows_after(h, xs):
    """Host ``h`` stepped through ``xs``: (status, the outputs after the step as bits) each."""
    return [(s, [bits(v) for v in after]) for s, _, after in (h.step(x) for x in xs)]


def host_pair(host_class, fmu):
    """A fixture's body: two ``host_class`` hosts of ``fmu``, each on its own extracted copy,
    yielded as (a, b), closed afterwards."""
    a, b = host_class(fmu), host_class(fmu)
    assert a.dir != b.dir
    yield a, b
    a.close()
    b.close()

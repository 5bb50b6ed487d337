"""Per-step cost of the FMU in an fmpy FMU2Slave loop, against a trivial pythonfmu FMU.

Run ``python -m contact_fmu.fmu.bench [--steps N]``.  It builds the contact FMU and a
trivial pythonfmu FMU (one input fed through to one output) into a temporary folder and
times the same loop — setReal, doStep, getReal — with :func:`time.perf_counter` (best of
``--repeat``), for a slow approach–retract cycle.  It also times the law alone in-process,
so that the FMU layer's own share is visible: contact − trivial − law (the trivial FMU read
through as many outputs).
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

_TRIVIAL = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class TrivialSlave(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x = 0.0
        self.register_variable(Real("x", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output, getter=lambda: self.x))
        for k in range(6):   # more feedthrough outputs, to price reading 7 values
            self.register_variable(Real(f"y{k}", causality=Fmi2Causality.output,
                                        getter=lambda: self.x))

    def do_step(self, current_time, step_size):
        return True
'''


def _cycle(n: int, scale: float) -> np.ndarray:
    """One approach–retract cycle, n steps, from -2 to +3 and back to -4 depth scales."""
    t = np.linspace(0.0, 1.0, n)
    return scale * np.where(t < 0.5, -2.0 + 10.0 * t, 8.0 - 12.0 * t)


def _loop(path: Path, xs, input_name: str, output_names, params=None, repeat=3) -> float:
    """Best time per step [s] of setReal + doStep + getReal over xs."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(str(path))
    best = math.inf
    for _ in range(repeat):
        f = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        for name, value in (params or {}).items():
            f.setReal([vr[name]], [value])
        f.exitInitializationMode()
        vin, vout = [vr[input_name]], [vr[n] for n in output_names]
        set_real, do_step, get_real = f.setReal, f.doStep, f.getReal
        h, t = 1e-3, 0.0
        start = time.perf_counter()
        for x in xs:
            set_real(vin, [x])
            do_step(t, h)
            get_real(vout)
            t += h
        best = min(best, (time.perf_counter() - start) / len(xs))
        f.terminate()
        f.freeInstance()
    return best


def _law_alone(xs, params: dict, repeat=3) -> float:
    from contact_fmu.law import ContactLaw, ContactParameters

    best = math.inf
    for _ in range(repeat):
        law = ContactLaw(ContactParameters(
            radius=params["R"], shear_modulus=params["mu"], surface_tension=params["sigma"],
            work_of_adhesion=params["W"]))
        step = law.step
        start = time.perf_counter()
        for x in xs:
            step(x).force
        best = min(best, (time.perf_counter() - start) / len(xs))
    return best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=4000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)

    from pythonfmu import FmuBuilder

    from contact_fmu.law import ContactParameters

    from .build import build_fmu
    from .slave import PARAMETERS

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        script = tmp / "trivial_slave.py"
        script.write_text(_TRIVIAL)
        trivial = FmuBuilder.build_FMU(script, dest=tmp)
        contact = build_fmu(tmp / "ContactFMU.fmu")
        defaults = {v.name: v.start for v in PARAMETERS if isinstance(v.start, float)}
        seven = ["F", "a", "depth", "k_contact", "W_ext", "E_released", "omega"]
        ramp = np.linspace(0, 1, args.steps).tolist()
        cases = [("trivial pythonfmu FMU, getReal(y)", trivial, ramp, "x", ["y"], {}, None),
                 ("trivial pythonfmu FMU, getReal(7 outputs)", trivial, ramp, "x",
                  ["y"] + [f"y{k}" for k in range(6)], {}, None)]
        for label, params in [("defaults (omega ~ 1)", defaults),
                              ("JKR, sigma = 0 (fast path)", {**defaults, "sigma": 0.0})]:
            scale = ContactParameters(radius=params["R"], shear_modulus=params["mu"],
                                      surface_tension=params["sigma"],
                                      work_of_adhesion=params["W"]).delta_scale
            xs = _cycle(args.steps, scale).tolist()
            cases.append((f"ContactFMU {label}, getReal(F)", contact, xs, "delta", ["F"],
                          params, True))
            cases.append((f"ContactFMU {label}, getReal(all 7 reals)", contact, xs, "delta",
                          seven, params, True))
        # Round robin over the cases, best of `repeat`: slow drifts of a shared machine
        # then bias no case against another.
        best = [math.inf] * len(cases)
        law_best = [math.inf] * len(cases)
        for _ in range(args.repeat):
            for i, (_, path, xs, name, outs, params, law) in enumerate(cases):
                best[i] = min(best[i], _loop(path, xs, name, outs, params, repeat=1))
                if law:
                    law_best[i] = min(law_best[i], _law_alone(xs, params, repeat=1))
        rows = [(c[0], t, (lt if c[6] else None)) for c, t, lt in zip(cases, best, law_best)]
    floors = {1: rows[0][1], 7: rows[1][1]}
    print(f"{args.steps} steps per loop, best of {args.repeat}; times per step")
    print(f"{'case':58s} {'FMU loop':>10s} {'law alone':>10s} {'FMU layer':>10s}")
    for label, t, law in rows:
        floor = floors[7 if "7" in label else 1]
        layer = "" if law is None else f"{(t - floor - law) * 1e6:9.1f}µs"
        law_s = "" if law is None else f"{law * 1e6:9.1f}µs"
        print(f"{label:58s} {t * 1e6:9.1f}µs {law_s:>10s} {layer:>10s}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

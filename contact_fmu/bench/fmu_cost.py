"""Step cost, instantiate time and memory of the FMU in an fmpy ``FMU2Slave`` loop.

The contact FMU (``contact_fmu.fmu.build.build_fmu``) and the trivial pythonfmu FMU of
:mod:`contact_fmu.fmu.bench` (one input fed through to seven outputs, y = k·x with k = 1)
are built into a temporary folder in the same run and driven by the same loop:
``setReal([input]); doStep(t, h); getReal(outputs)``.

Two kinds of figures:

* **steady state** (the ratio of issue 5): each FMU is extracted once; every repeat makes a
  fresh instance, initializes it, runs a few untimed warm-up steps (the contact FMU's first
  jump-in computes its critical points; the first use in the process loads the tables)
  and then times the loop; the loops of all cases are interleaved repeat by repeat, the
  median over repeats is reported and ratios are medians of the pairwise ratios;
* **cold** — :func:`contact_fmu.fmu.bench._loop` as its author wrote it (a fresh extraction per
  call, so the bundled package and its tables are loaded inside the timed loop; best of
  ``repeat``), on that module's approach–retract cycle, for comparison with its own output.

Instantiate time is FMU2Slave + instantiate + setupExperiment + enter/exitInitializationMode
(first instance in the process separately); memory is the growth of the resident set size per
live instance, for instances sharing one extraction folder (``/proc/self/status`` VmRSS, or
psutil when /proc is not available).
"""

from __future__ import annotations

import contextlib
import gc
import math
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from .law_cost import BENCH_PARAMS, contact_walk, make_law
from .timing import interleaved_loop_times, median_loop_time, median_ratio

__all__ = ["FMUCostConfig", "run_fmu_cost", "rss_bytes"]

CONTACT_REALS = ["F", "a", "depth", "k_contact", "W_ext", "E_released", "omega"]
TRIVIAL_REALS = ["y"] + [f"y{k}" for k in range(6)]


class FMUCostConfig:
    def __init__(self, steps: int = 4000, repeat: int = 9, instances: int = 20,
                 fine: float = 1e-4, coarse: float = 1e-2, cold_steps: int = 4000,
                 cold_repeat: int = 3, data_dir: str | None = None):
        self.data_dir = data_dir   # tables folder to bundle (default: this installation's)
        self.steps, self.repeat, self.instances = steps, repeat, instances
        self.fine, self.coarse = fine, coarse
        self.cold_steps, self.cold_repeat = cold_steps, cold_repeat


def rss_bytes() -> int:
    """Resident set size of this process [bytes]."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    import psutil  # pragma: no cover - only where /proc is missing
    return psutil.Process().memory_info().rss  # pragma: no cover


@contextlib.contextmanager
def _temporary_tempdir(path: Path):
    """Make fmpy's extraction folders (tempfile.mkdtemp) land in ``path``, removed later."""
    saved = tempfile.tempdir
    tempfile.tempdir = str(path)
    try:
        yield
    finally:
        tempfile.tempdir = saved


class _FMU:
    """One built FMU, extracted once, and the value references fmpy needs."""

    def __init__(self, path: Path, unzip_root: Path):
        from fmpy import extract, read_model_description

        self.path = path
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.unzip = extract(str(path), unzipdir=str(unzip_root / path.stem))
        self._count = 0

    def instance(self, params: dict[str, float] | None = None):
        from fmpy.fmi2 import FMU2Slave

        self._count += 1
        f = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzip,
                      modelIdentifier=self.md.coSimulation.modelIdentifier,
                      instanceName=f"bench{self._count}")
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        for name, value in (params or {}).items():
            f.setReal([self.vr[name]], [value])
        f.exitInitializationMode()
        return f


def _free(f) -> None:
    f.terminate()
    f.freeInstance()


class _SteadyCase:
    """One FMU loop for :func:`interleaved_loop_times`: each repeat (``setup``) frees the
    previous instance, makes a fresh one, runs the untimed warm-up inputs and returns the
    timed step setReal + doStep + getReal."""

    def __init__(self, fmu: _FMU, params, input_name: str, outputs, warmup, xs):
        self.fmu, self.params, self.warmup, self.xs = fmu, params, warmup, xs
        self.vin, self.vout = [fmu.vr[input_name]], [fmu.vr[n] for n in outputs]
        self.f = None

    def setup(self):
        self.close()
        f = self.f = self.fmu.instance(self.params)
        set_real, do_step, get_real = f.setReal, f.doStep, f.getReal
        vin, vout, h = self.vin, self.vout, 1e-3
        t = [0.0]

        def one(x):
            set_real(vin, [x])
            do_step(t[0], h)
            get_real(vout)
            t[0] += h
        for x in self.warmup:
            one(x)
        return one

    def case(self):
        return (self.xs, None, self.setup)

    def close(self):
        if self.f is not None:
            _free(self.f)
            self.f = None


def _law_alone(xs_warm, xs, repeat: int, sigma=None) -> float:
    law = make_law("displacement", sigma=sigma)
    for x in xs_warm:
        law.step(x)
    return median_loop_time(lambda: xs, law.step, repeat=repeat)[0]


def _instances(fmu: _FMU, params, count: int) -> dict[str, Any]:
    """Instantiate ``count`` live instances; times and resident-memory growth per instance."""
    gc.collect()
    rss0 = rss_bytes()
    live, times = [], []
    try:
        for _ in range(count):
            t0 = time.perf_counter()
            live.append(fmu.instance(params))
            times.append(time.perf_counter() - t0)
        rss1 = rss_bytes()
    finally:
        for f in live:
            _free(f)
    return {"first_s": times[0], "median_s": statistics.median(times[1:]) if count > 1
            else times[0], "rss_growth_bytes": rss1 - rss0,
            "rss_per_instance_bytes": (rss1 - rss0) / count, "count": count}


def run_fmu_cost(cfg: FMUCostConfig, log=print) -> dict[str, Any]:
    """Build both FMUs and run all FMU-cost cases; return the results (times in seconds)."""
    from pythonfmu import FmuBuilder

    from ..fmu.bench import _TRIVIAL, _cycle, _loop
    from ..fmu.build import build_fmu
    from ..fmu.slave import PARAMETERS

    starts = {v.name: v.start for v in PARAMETERS if isinstance(v.start, float)}
    mismatch = {k: (v, starts.get(k)) for k, v in BENCH_PARAMS.items() if starts.get(k) != v}
    params = {k: BENCH_PARAMS[k] for k in ("R", "mu", "sigma", "W")}
    out: dict[str, Any] = {"params": params, "param_mismatch": mismatch}
    with tempfile.TemporaryDirectory(prefix="contact_fmu_bench_") as tmp:
        tmp = Path(tmp)
        (tmp / "x").mkdir()
        with _temporary_tempdir(tmp / "x"):
            rss_start = rss_bytes()
            script = tmp / "trivial_slave.py"
            script.write_text(_TRIVIAL)
            t0 = time.perf_counter()
            trivial_path = Path(FmuBuilder.build_FMU(script, dest=tmp))
            out["build_trivial_s"] = time.perf_counter() - t0
            t0 = time.perf_counter()
            contact_path = build_fmu(tmp / "ContactFMU.fmu", data_dir=cfg.data_dir)
            out["build_contact_s"] = time.perf_counter() - t0
            log(f"  built both FMUs ({out['build_trivial_s']:.1f} s, "
                f"{out['build_contact_s']:.1f} s)")
            trivial, contact = _FMU(trivial_path, tmp), _FMU(contact_path, tmp)
            out["rss_after_builds_bytes"] = rss_bytes() - rss_start

            # -- instantiate time and memory (the first contact instance loads the bundle)
            out["instances"] = {
                "trivial": _instances(trivial, None, cfg.instances),
                "contact": _instances(contact, params, cfg.instances),
            }

            law = make_law("displacement")
            x_off = law.critical_inputs()["pull_off"]
            # -- steady state: every loop interleaved with the others, repeat by repeat
            lin = [float(k) / cfg.steps for k in range(cfg.steps)]
            specs = []   # (row fields, case, law-alone inputs or None)
            for label, outputs in (("getReal(y)", ["y"]), ("getReal(7 outputs)", TRIVIAL_REALS)):
                specs.append(({"fmu": "trivial", "case": label},
                              _SteadyCase(trivial, None, "x", outputs, lin[:10], lin), None))
            for h in (cfg.fine, cfg.coarse):
                walk = contact_walk(x_off, h, cfg.steps)
                warm = [0.0, walk[0]]
                for label, outputs in (("getReal(F)", ["F"]), ("getReal(7 reals)", CONTACT_REALS)):
                    specs.append(({"fmu": "contact", "case": label, "h_rel": h,
                                   "omega": law.omega},
                                  _SteadyCase(contact, params, "delta", outputs, warm, walk),
                                  (warm, walk, None)))
            jkr = make_law("displacement", sigma=0.0)
            walk = contact_walk(jkr.critical_inputs()["pull_off"], cfg.fine, cfg.steps)
            warm = [0.0, walk[0]]
            specs.append(({"fmu": "contact", "case": "getReal(F), JKR (sigma=0)",
                           "h_rel": cfg.fine, "omega": 0.0},
                          _SteadyCase(contact, dict(params, sigma=0.0), "delta", ["F"], warm,
                                      walk), (warm, walk, 0.0)))
            try:
                reps = interleaved_loop_times([c.case() for _, c, _ in specs], cfg.repeat)
            finally:
                for _, c, _ in specs:
                    c.close()
            rows, alone_cache = [], {}
            for (fields, _, alone), r in zip(specs, reps):
                row = dict(fields, per_step_s=statistics.median(r), repeats_s=r)
                if alone is not None:
                    key = (fields["h_rel"], alone[2])
                    if key not in alone_cache:
                        alone_cache[key] = _law_alone(alone[0], alone[1], cfg.repeat, alone[2])
                    row["law_alone_s"] = alone_cache[key]
                rows.append(row)
            out["steady"] = rows
            for r in rows:
                log(f"  {r['fmu']:8s} {r['case']:28s} h={r.get('h_rel', '-')}: "
                    f"{r['per_step_s'] * 1e6:8.2f} µs/step")

            # -- cold: contact_fmu.fmu.bench._loop as written (its cycle, best of repeat)
            cycle = _cycle(cfg.cold_steps, law.params.delta_scale).tolist()
            out["cold"] = {
                "steps": cfg.cold_steps, "repeat": cfg.cold_repeat,
                "trivial_s": _loop(trivial_path, [k / cfg.cold_steps for k in
                                                  range(cfg.cold_steps)], "x", ["y"],
                                   repeat=cfg.cold_repeat),
                "contact_s": _loop(contact_path, cycle, "delta", ["F"], params,
                                   repeat=cfg.cold_repeat),
            }
    out["ratios"] = _ratios(out["steady"])
    return out


def _ratios(rows) -> dict[str, float]:
    """Contact / trivial per-step ratios: medians of the pairwise ratios of the interleaved
    repeats (robust against the shared machine's slow spells)."""
    class _T:
        def __init__(self, r):
            self.r = r

        def __truediv__(self, other):
            if self.r is None or other.r is None:
                return math.nan
            return median_ratio(self.r["repeats_s"], other.r["repeats_s"])

    def t(fmu, case, h=None):
        for r in rows:
            if r["fmu"] == fmu and r["case"] == case and (h is None or r.get("h_rel") == h):
                return _T(r)
        return _T(None)

    hs = sorted({r["h_rel"] for r in rows if "h_rel" in r})
    fine, coarse = hs[0], hs[-1]
    return {
        "F_fine": t("contact", "getReal(F)", fine) / t("trivial", "getReal(y)"),
        "all_fine": t("contact", "getReal(7 reals)", fine) / t("trivial", "getReal(7 outputs)"),
        "F_coarse": t("contact", "getReal(F)", coarse) / t("trivial", "getReal(y)"),
        "all_coarse": t("contact", "getReal(7 reals)", coarse) / t("trivial",
                                                                   "getReal(7 outputs)"),
        "F_jkr_fine": t("contact", "getReal(F), JKR (sigma=0)") / t("trivial", "getReal(y)"),
        "fine": fine, "coarse": coarse,
    }

"""Run one sweep case on the FMU through fmpy, reusing one instance per worker.

Per process, each FMU (keyed by the SHA-256 of its file) is extracted **once**; each
thread that runs cases gets **one** ``FMU2Slave`` instance, reused across cases with
``fmi2Reset`` (re-instantiated from the same extracted folder only after a failed case,
since a failed call may leave it unusable).  The cache is module-level, so it serves the
serial path, dask worker processes and the threads of a ``processes=False`` cluster alike.

A case sets the parameters, initializes, and drives the control input (δ, F_applied or z
by ``control``) through an approach leg ``start → approach`` and a retract leg
``approach → retract`` of ``steps`` points each, reading the direct-feedthrough outputs
after every ``setReal`` and committing with ``doStep``.  Because reading never changes the
FMU's state, the points between two communication points can be probed without
committing ("peeking"): with ``refine`` the jump-in and pull-off inputs are found by
bisection on ``in_contact`` and the zero-load point by a bracketing secant (Illinois)
solve of F(x) = 0, so that a0, the pull-off force and depth do not depend on the step
size.  Without ``refine`` they are the nearest committed samples (a0 linearly
interpolated at F = 0).

The law's theory (``contact_fmu.law`` / ``theory``, in the host process) is evaluated
alongside as a cross-check: a0 from (32) and the pull-off point of this control mode.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import threading
import traceback
from pathlib import Path
from typing import Any

from . import interrupt

__all__ = ["register_fmu", "install_fmu_bytes", "run_case", "run_cases", "fmu_info",
           "release", "cache_info", "CaseRunner"]

_LOCK = threading.Lock()
#: Held around instantiation and initialization: the slave loads its bundled law package on
#: first use without a lock of its own, and two threads of one process doing that at once
#: (a ``processes=False`` cluster) see a partially initialized module.  Uncontended (free)
#: with one thread per process.
_INIT_LOCK = threading.Lock()
_FMUS: dict[str, dict] = {}              # digest -> {"path", "dir", "md", "vr"}
_RUNNERS: dict[tuple[str, int], "CaseRunner"] = {}
_DIGESTS: dict[tuple[str, int, int], str] = {}   # (path, size, mtime_ns) -> digest
_STATS = {"extractions": 0, "instantiations": 0, "discards": 0, "cases": 0}

#: Bisection iterations for the jump-in and pull-off boundaries: the bracket of one step
#: shrinks by 2^-40 ~ 1e-12.  At a displacement-controlled pull-off F(δ) has a square-root
#: fold, so the force is then good to ~sqrt(1e-12 h/δ_s) ~ 1e-6 relative.
BISECT_ITERATIONS = 40
#: Illinois iterations for F(x) = 0 (converges superlinearly; this is a cap).
ZERO_ITERATIONS = 60

_REALS = ("F", "a", "depth")
_FMU_INPUT = {"displacement": "delta", "load": "F_applied", "compliant": "z"}


def _digest(path: Path) -> str:
    st = path.stat()
    key = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    d = _DIGESTS.get(key)
    if d is None:
        d = hashlib.sha256(path.read_bytes()).hexdigest()
        _DIGESTS[key] = d
    return d


def register_fmu(path: str | os.PathLike) -> str:
    """Make the FMU at ``path`` available to :func:`run_case` in this process; return its
    SHA-256 digest (the key :func:`run_case` takes).  Extracts it once per process."""
    from fmpy import extract, read_model_description

    path = Path(path)
    digest = _digest(path)
    with _LOCK:
        if digest not in _FMUS:
            md = read_model_description(str(path))
            unzipdir = extract(str(path))
            _STATS["extractions"] += 1
            _FMUS[digest] = {"path": path, "dir": unzipdir, "md": md,
                             "vr": {v.name: v.valueReference for v in md.modelVariables}}
    return digest


def install_fmu_bytes(data: bytes, digest: str, folder: str | os.PathLike) -> str:
    """Write an FMU received as bytes (e.g. by a dask worker plugin) under ``folder`` and
    register it; the digest must match the bytes."""
    if hashlib.sha256(data).hexdigest() != digest:
        raise ValueError(f"FMU bytes do not match digest {digest[:12]}…")
    with _LOCK:
        if digest in _FMUS:
            return digest
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{digest[:16]}.fmu"
    if not path.exists() or _digest(path) != digest:
        tmp = path.with_name(path.name + f".{os.getpid()}.partial")
        tmp.write_bytes(data)
        os.replace(tmp, path)
    got = register_fmu(path)
    assert got == digest
    return digest


def fmu_info(path: str | os.PathLike) -> dict[str, str]:
    """{"guid", "sha256", "model"} of an FMU file (recorded with the table)."""
    from fmpy import read_model_description

    md = read_model_description(str(path))
    return {"guid": md.guid, "sha256": _digest(Path(path)),
            "model": md.coSimulation.modelIdentifier}


def cache_info() -> dict[str, int]:
    """This process's FMU cache: pid, FMUs extracted and instances alive now, and the
    extractions, instantiations, discards (after failed cases) and cases so far (run it
    on dask workers with ``client.run``)."""
    with _LOCK:
        return {"pid": os.getpid(), "fmus": len(_FMUS),
                "instances": sum(1 for r in _RUNNERS.values() if r.fmu is not None), **_STATS}


def release(digest: str | None = None) -> None:
    """Free this process's instances (of one FMU, or all) and delete the extracted folders."""
    with _LOCK:
        keys = [k for k in _RUNNERS if digest is None or k[0] == digest]
        runners = [_RUNNERS.pop(k) for k in keys]
        fmus = [d for d in list(_FMUS) if digest is None or d == digest]
        dirs = [_FMUS.pop(d)["dir"] for d in fmus]
    for r in runners:
        r.close()
    for d in dirs:
        shutil.rmtree(d, ignore_errors=True)


atexit.register(release)


def _runner(digest: str) -> "CaseRunner":
    key = (digest, threading.get_ident())
    r = _RUNNERS.get(key)
    if r is None:
        with _LOCK:
            if digest not in _FMUS:
                raise RuntimeError(f"FMU {digest[:12]}… is not registered in this process "
                                   f"(pid {os.getpid()}): call register_fmu first")
            info = _FMUS[digest]
            r = _RUNNERS[key] = CaseRunner(info, name=f"sweep{len(_RUNNERS)}")
    return r


def run_case(case: dict[str, Any], digest: str, options: dict[str, Any]) -> dict[str, Any]:
    """Run one case on the registered FMU ``digest``; return its result row.

    Never raises for a failing case: the row then has ``status = "error"`` and the error
    message.  ``options``: ``units`` ("jkr"/"si"), ``dt`` [s], ``refine``, ``theory``.
    """
    try:
        runner = _runner(digest)
    except Exception as exc:  # noqa: BLE001 - recorded, not raised
        row = _base_row(case, options)
        row.update(status="error", error=f"{type(exc).__name__}: {exc}")
        return row
    return runner.run(case, options)


def run_cases(cases: list[dict[str, Any]], digest: str, options: dict[str, Any]) -> list[dict]:
    """:func:`run_case` for a batch of cases (one task per batch cuts scheduler overhead)."""
    return [run_case(c, digest, options) for c in cases]


def _base_row(case: dict[str, Any], options: dict[str, Any]) -> dict[str, Any]:
    from .spec import CYCLE, PARAMETERS

    row = {"case_id": case["case_id"], "status": "error", "error": "", "warnings": "",
           "cycle_units": options.get("units")}
    for p in PARAMETERS + CYCLE:
        row[p.column] = case.get(p.name)
    return row


class _CaseFailed(Exception):
    pass


class CaseRunner:
    """One FMU2Slave instance of an extracted FMU, reused across cases."""

    def __init__(self, info: dict, name: str = "sweep"):
        self.info = info
        self.vr = info["vr"]
        self.name = name
        self.fmu = None
        self.used = False
        self.messages: list[tuple[int, str]] = []
        self._callbacks = None

    # --- instance lifecycle -------------------------------------------------------------
    def _log(self, env, instance, status, category, message):
        try:
            text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)
        except Exception:  # noqa: BLE001
            text = repr(message)
        # FMI 2.0 passes the message as a printf format; the contact FMU's messages are
        # literals with every % doubled (so a host that formats them prints them right),
        # so rendering one is undoing that doubling
        self.messages.append((int(status), text.replace("%%", "%")))

    def _instance(self):
        if self.fmu is None:
            import fmpy
            from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                                   fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                                   fmi2CallbackLoggerTYPE)

            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(self._log)
            cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
            cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
            self._callbacks = cb                 # keep the ctypes callbacks alive
            md = self.info["md"]
            f = FMU2Slave(guid=md.guid, unzipDirectory=self.info["dir"],
                          modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=self.name)
            with _INIT_LOCK:
                f.instantiate(callbacks=cb, loggingOn=True)
                _STATS["instantiations"] += 1
            self.fmu = f
            self.used = False
        return self.fmu

    def _discard(self):
        """Drop the instance after a failed call (it may be unusable)."""
        f, self.fmu = self.fmu, None
        if f is None:
            return
        _STATS["discards"] += 1
        try:
            f.terminate()
        except Exception:  # noqa: BLE001 - best effort on an instance in error
            pass
        try:
            f.freeInstance()
        except Exception:  # noqa: BLE001
            pass

    def close(self):
        self._discard()

    # --- one case -----------------------------------------------------------------------
    def run(self, case: dict[str, Any], options: dict[str, Any]) -> dict[str, Any]:
        """Run one case; return its row.  A Ctrl-C (SIGINT, main thread) is held back while
        an FMI call runs and raised between two calls (:mod:`.interrupt`): the case is then
        abandoned, no row."""
        with interrupt.deferred():
            return self._run_row(case, options)

    def _run_row(self, case: dict[str, Any], options: dict[str, Any]) -> dict[str, Any]:
        from fmpy.fmi1 import FMICallException

        row = _base_row(case, options)
        self.messages = []
        _STATS["cases"] += 1
        try:
            row.update(self._run(case, options))
            row["status"] = "ok"
        except FMICallException as exc:
            self._discard()
            row["error"] = self._fmu_error(exc)
        except _CaseFailed as exc:
            row["error"] = str(exc)
        except Exception as exc:  # noqa: BLE001 - any failure becomes a recorded error
            self._discard()
            tb = traceback.extract_tb(exc.__traceback__)[-1]
            row["error"] = (f"{type(exc).__name__}: {exc} "
                            f"({Path(tb.filename).name}:{tb.lineno})")
        if row["status"] == "ok" and options.get("theory", True):
            self._theory(row, case)
        return row

    def _fmu_error(self, exc) -> str:
        bad = [m for s, m in self.messages if s != 0]      # 0 = fmi2OK
        text = "; ".join(bad) if bad else ""
        return f"{text} [{exc}]" if text else str(exc)

    def _run(self, case: dict[str, Any], opts: dict[str, Any]) -> dict[str, Any]:
        vr = self.vr
        f = self._instance()
        if self.used:
            f.reset()
        self.used = True
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        reals = [(n, case[n]) for n in ("R", "mu", "nu", "sigma", "W", "k_support")
                 if case.get(n) is not None]
        f.setReal([vr[n] for n, _ in reals], [float(v) for _, v in reals])
        f.setString([vr["control"]], [case["control"]])
        f.setBoolean([vr["jkr_fast_path"]], [bool(case["jkr_fast_path"])])
        with _INIT_LOCK:
            f.exitInitializationMode()
        omega = f.getReal([vr["omega"]])[0]

        control = case["control"]
        start, approach, retract, steps = (case["start"], case["approach"], case["retract"],
                                           int(case["steps"]))
        from .spec import steps_refusal
        why = steps_refusal(steps)
        if why:                 # a spec refuses it; a case given directly is refused here
            raise _CaseFailed(f"cycle: {why}")
        if not (approach > start and approach > retract):
            raise _CaseFailed(f"cycle: approach ({approach!r}) must exceed start ({start!r}) "
                              f"and retract ({retract!r})")
        scale = 1.0
        if opts.get("units", "jkr") == "jkr":
            from ..law import ContactParameters
            p = ContactParameters(radius=case["R"], shear_modulus=case["mu"],
                                  surface_tension=case["sigma"], work_of_adhesion=case["W"],
                                  poisson_ratio=case["nu"])
            scale = p.P_scale if control == "load" else p.delta_scale
            if not scale > 0.0:
                raise _CaseFailed("cycle.units = 'jkr' needs W > 0 (the JKR scales vanish)")
        import numpy as np
        xs = np.concatenate([np.linspace(start, approach, steps),
                             np.linspace(approach, retract, steps)[1:]]) * scale
        n_approach = steps

        vx = [vr[_FMU_INPUT[control]]]
        vreal = [vr[n] for n in _REALS]
        vbool = [vr["in_contact"], vr["small_strain_ok"]]
        refine = bool(opts.get("refine", True))
        dt = float(opts.get("dt", 1e-3))
        R = float(case["R"])

        check = interrupt.check

        def peek(x):
            check()                 # a deferred Ctrl-C stops the case here, between calls
            f.setReal(vx, [x])
            F, a, d = f.getReal(vreal)
            inc, ok = f.getBoolean(vbool)
            return F, a, d, bool(inc), bool(ok)

        res: dict[str, Any] = {"omega": omega}
        warnings = []
        prev = None          # (x, F, a, d, in_contact) of the last committed step
        a_max, all_ok = 0.0, True
        t = 0.0
        for k, x in enumerate(xs):
            x = float(x)
            F, a, d, inc, ok = peek(x)
            retracting = k >= n_approach
            if prev is not None:
                px, pF, pa, pd, pin = prev
                if not retracting and inc and not pin and "F_jumpin_N" not in res:
                    if refine:
                        hi = self._landing(peek, out_x=px, in_x=x)
                        res["F_jumpin_N"], res["a_jumpin_m"] = hi[1], hi[2]
                        F, a, d, inc, ok = peek(x)      # back to the planned input
                    else:
                        res["F_jumpin_N"], res["a_jumpin_m"] = F, a
                if retracting and pin and inc and "a0_m" not in res and pF >= 0.0 > F:
                    if pF == 0.0:
                        res["a0_m"] = pa
                    elif refine:
                        res["a0_m"] = self._zero(peek, x_neg=x, F_neg=F, x_pos=px, F_pos=pF)
                        F, a, d, inc, ok = peek(x)
                    else:
                        res["a0_m"] = pa + (a - pa) * pF / (pF - F)
                if retracting and pin and not inc and "F_pulloff_N" not in res:
                    if refine:
                        hi = self._bisect(peek, out_x=x, in_x=px)
                        F, a, d, inc, ok = peek(x)
                    else:
                        hi = prev
                    res.update(input_pulloff_si=hi[0], F_pulloff_N=hi[1], a_pulloff_m=hi[2],
                               depth_pulloff_m=hi[3])
            a_max = max(a_max, a)
            all_ok = all_ok and ok
            f.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
            t += dt
            prev = (x, F, a, d, inc)

        W_ext, E_rel = f.getReal([vr["W_ext"], vr["E_released"]])
        events = f.getInteger([vr["events"]])[0]
        res.update(W_ext_J=W_ext, E_released_J=E_rel, events=int(events), a_max_m=a_max,
                   a_max_over_R=a_max / R, small_strain_ok=all_ok)
        if "a0_m" not in res and case["W"] == 0.0 and res["a_max_m"] > 0.0:
            res["a0_m"] = 0.0        # adhesionless: F > 0 in contact, F = 0 only at a = 0
        if "a0_m" in res:
            res["a0_over_R"] = res["a0_m"] / R
        else:
            warnings.append("no zero-load crossing on the retract branch (approach deeper)")
        if "F_pulloff_N" not in res:
            warnings.append("no pull-off within the cycle (retract further)")
        if prev is not None and prev[4]:
            warnings.append("still in contact at the end of the cycle")
        res["warnings"] = "; ".join(warnings)
        return res

    @classmethod
    def _landing(cls, peek, out_x: float, in_x: float):
        """Jump-in: the in-contact side of the touch boundary.  The law touches at input 0
        in every mode; if that holds here (contact at 0, none just below) it costs two
        peeks, else it is found by bisection."""
        if out_x < 0.0 <= in_x:
            F, a, d, inc, _ = peek(0.0)
            if inc and not peek(-1e-12 * (in_x - out_x))[3]:
                return (0.0, F, a, d)
        return cls._bisect(peek, out_x, in_x)

    @staticmethod
    def _bisect(peek, out_x: float, in_x: float):
        """The in-contact side (x, F, a, depth) of the contact/no-contact boundary."""
        hi = (in_x,) + peek(in_x)[:3]
        lo = out_x
        for _ in range(BISECT_ITERATIONS):
            mid = 0.5 * (lo + hi[0])
            if mid == lo or mid == hi[0]:
                break
            F, a, d, inc, _ = peek(mid)
            if inc:
                hi = (mid, F, a, d)
            else:
                lo = mid
        return hi

    @staticmethod
    def _zero(peek, x_neg, F_neg, x_pos, F_pos) -> float:
        """Contact radius where F(x) = 0 between two in-contact inputs (Illinois method)."""
        a_best = None
        side = 0
        for _ in range(ZERO_ITERATIONS):
            x = x_pos - F_pos * (x_neg - x_pos) / (F_neg - F_pos)
            if not (min(x_neg, x_pos) < x < max(x_neg, x_pos)):
                x = 0.5 * (x_neg + x_pos)
            F, a, _, inc, _ = peek(x)
            if not inc:
                raise _CaseFailed("zero-load solve left the contact branch")
            a_best = a
            if F == 0.0:
                break
            if F > 0.0:
                x_pos, F_pos = x, F
                if side == 1:
                    F_neg *= 0.5
                side = 1
            else:
                x_neg, F_neg = x, F
                if side == -1:
                    F_pos *= 0.5
                side = -1
            if abs(x_neg - x_pos) <= 4e-16 * max(abs(x_neg), abs(x_pos)):
                break
        return a_best

    # --- cross-check ----------------------------------------------------------------------
    def _theory(self, row: dict[str, Any], case: dict[str, Any]) -> None:
        """a0 from (32) and this mode's pull-off from the theory's critical points (Brent
        roots of dP̂/dâ = 0, dδ̂/dâ = 0); compliant mode from the law's critical inputs."""
        from .. import theory
        from ..law import ContactLaw, ContactParameters

        try:
            p = ContactParameters(radius=case["R"], shear_modulus=case["mu"],
                                  surface_tension=case["sigma"], work_of_adhesion=case["W"],
                                  poisson_ratio=case["nu"])
            if p.work_of_adhesion == 0.0:
                return
            w = p.omega
            a_off, P_off = theory.pull_off_load_control(w)
            row["a0_theory_m"] = theory.zero_load_radius(w, a_off) * p.a_scale
            control = case["control"]
            if control == "load":
                F = P_off * p.P_scale
                x = F
            elif control == "displacement":
                _, d_c, P_c = theory.pull_off_displacement_control(w)
                F, x = P_c * p.P_scale, d_c * p.delta_scale
            else:
                crit = ContactLaw(p, control=control, support_stiffness=case.get("k_support"),
                                  jkr_fast_path=bool(case["jkr_fast_path"])).critical_inputs()
                F, x = crit["pull_off_force"], crit["pull_off"]
            row["F_pulloff_theory_N"] = F
            row["input_pulloff_theory_si"] = x
        except Exception as exc:  # noqa: BLE001 - a cross-check must not fail the case
            note = f"theory cross-check failed: {type(exc).__name__}: {exc}"
            row["warnings"] = "; ".join(w for w in (row.get("warnings"), note) if w)

"""Demo 6: Model Exchange against co-simulation — the sphere on a cantilever, native FMU.

The mechanical system is the host's: a sphere of mass m [kg] on a cantilever spring k_c
[N/m] whose base z(t) [m] is driven through one approach–retract cycle and then held, with a
dashpot c [N·s/m] to ground; x [m] is the sphere's position (> 0 into the substrate):

    m x'' = k_c (z(t) − x) − c x' − F(x),     F the contact load of the FMU at δ = x,

F > 0 pushing the sphere out.  The contact FMU (displacement control, δ = x) has no
continuous state: F is algebraic in δ, and the law's state (in contact or not, the radius
branch) changes only at its events — the jump-in at touch (δ = 0, the contact snaps to
â(δ = 0) of (28a), (33), with a tensile force that pulls the sphere in) and the pull-off at
the end of the branch δ_c (dδ/da = 0), where the force drops to 0 and the cantilever throws
the sphere back.  Both events start a ring-down: on the contact stiffness after the jump-in,
on the cantilever after the pull-off.

The same system is run twice on the native FMU (``contact-fmu build --native``):

* **Model Exchange** (the reference): the host integrates (x, x') with scipy's DOP853 at
  rtol 1e-10 and reads F through ``fmi2SetReal``/``fmi2GetReal`` in Continuous-Time Mode.
  After each accepted step it reads both of the FMU's event indicators
  (``fmi2GetEventIndicators``): z[0] the contact state's (−X out of contact, X − X_end in
  contact, X = δ/δ_s) and z[1] small_strain_ok's (the radius crossing R/5: (R/5 − a)/L while
  a/R ≤ 0.2 holds, (a − R/5)/L while it does not, R/(5 L) out of contact).  When any
  indicator turns negative the first crossing in the step is located by bisection, each
  trial state integrated afresh from the step's start, to a bracket of 1e-13 T_n in time; at
  the first state past it the host calls ``fmi2EnterEventMode`` and
  ``fmi2NewDiscreteStates``, which takes the jump (a contact event) or commits the flipped
  small_strain_ok (a small-strain event: the force has no jump there), records which
  indicator fired, and restarts the integrator from there.  (small_strain_ok is a discrete
  variable: in Model Exchange the FMU holds it at the committed value until the update, so
  a host that located only the contact events would leave it stale.)  With the default
  material the radius stays below R/5 (a/R ≤ 0.12), so this run has no small-strain event;
  a smaller sphere (``material=Material(R=1e-5)``, a/R up to 0.26) has two.
* **Co-Simulation** at communication steps h (explicit coupling, zero-order hold): at
  t_n = n h the host sets δ = x_n and calls ``fmi2DoStep``, reads F_n and integrates the
  mechanics exactly (matrix exponential, F_n held) to t_n + h.  Two errors follow, both of
  first order in h: the held force lags the motion by h/2 on average, and an event is seen
  only at the first communication point after it happens.

The demo runs the CS for a sequence of h and compares x(t_n) with the ME solution's dense
output: the error in m (maximum and RMS over the communication points) against h, log-log,
with the observed order fitted over the finest steps, and each event's time in the CS run
minus its time in ME (0 ≤ Δt ≲ h: the event waits for the next communication point).

Written to ``out_dir``: ``model_exchange.csv`` (the ME solution: t, z, x, v, F, a,
in_contact, small_strain_ok, events, samples of every accepted step and both sides of each
event), ``model_exchange_cs.csv`` (the CS runs at the coarsest two steps),
``model_exchange_convergence.csv`` (per h: errors, event times and their differences),
``model_exchange_summary.csv``, ``model_exchange_time.png`` (x(t) and F(t), ME and two CS
runs, the small-strain events marked, zooms on both contact events) and
``model_exchange_convergence.png`` (error vs h and event-time difference vs h).
"""

from __future__ import annotations

import ctypes
import math
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .. import theory
from ..law import ContactLaw, ContactParameters
from .common import (DEFAULT_MATERIAL, Material, demo_main, ensure_native_fmu, finish_figure,
                     finish_run, format_si, label_axes, material_for_omega, material_summary,
                     print_table, si_unit, stable_depth_at_load, timed, write_csv)
from .dynamic_cosim import sphere_mass

NAME = "model_exchange"
#: Communication steps of the CS runs, as fractions T_n/k of the free period.
DEFAULT_STEPS_PER_PERIOD = (20, 40, 80, 160, 320, 640, 1280)
#: Relative tolerance of the ME integration (DOP853); its own error is checked against a run
#: at a hundredth of it.
ME_RTOL = 1e-10
#: Width of the event bracket, in free periods T_n.
ROOT_TOL = 1e-13
#: The FMU's event indicators, in the order ``fmi2GetEventIndicators`` gives them.
INDICATORS = ("contact", "small_strain")
#: Plot and table names of the event kinds: the contact events, and the radius crossing R/5
#: upward (small_strain_ok turns false) and back.
KIND_LABELS = {"jump_in": "jump-in", "pull_off": "pull-off", "strain_exceeded": "a > R/5",
               "strain_restored": "a ≤ R/5"}


# ----------------------------------------------------------------------------------------
# The host's mechanics
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Cantilever:
    """The host's mass–spring–damper and its drive, SI units.

    m [kg] mass, k [N/m] cantilever stiffness, c [N·s/m] dashpot to ground; the base moves
    as z(t) = z_lo + A (1 − cos(2π t/T_d)) for 0 ≤ t ≤ T_d and stays at z_lo after that,
    up to t_end [s].
    """

    m: float
    k: float
    c: float
    z_lo: float
    amplitude: float
    T_drive: float
    t_end: float
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def natural_period(self) -> float:
        """T_n = 2π √(m/k) [s] of the free cantilever."""
        return 2.0 * math.pi * math.sqrt(self.m / self.k)

    def z(self, t):
        """Base position z(t) [m]."""
        t = np.asarray(t, float)
        w = 2.0 * math.pi / self.T_drive
        phase = w * np.minimum(t, self.T_drive)
        return np.where(t <= self.T_drive, self.z_lo + self.amplitude * (1.0 - np.cos(phase)),
                        self.z_lo)

    def rhs(self, t: float, y: np.ndarray, F: float) -> np.ndarray:
        """(x', x'') [m/s, m/s²] at time t [s], state y = (x, v), contact load F [N]."""
        return np.array([y[1], (self.k * (float(self.z(t)) - y[0]) - self.c * y[1] - F)
                         / self.m])

    # --- exact step with the force held (the co-simulation's integrator) -------------------
    def _matrix(self) -> np.ndarray:
        return np.array([[0.0, 1.0], [-self.k / self.m, -self.c / self.m]])

    def _propagator(self, h: float) -> tuple[float, float, float, float]:
        """e^{Ah} of the free oscillator, A = [[0, 1], [−k/m, −c/m]], as a row-major tuple."""
        E = self._cache.get(h)
        if E is None:
            from scipy.linalg import expm

            E = self._cache[h] = tuple(float(e) for e in expm(self._matrix() * h).ravel())
        return E

    def _steady(self, t: float) -> tuple[float, float]:
        """The steady response Re(Y e^{iwt}) [m, m/s] to the cosine part of the drive."""
        Y = self._cache.get("Y")
        w = 2.0 * math.pi / self.T_drive
        if Y is None:
            Y = self._cache["Y"] = tuple(complex(v) for v in np.linalg.solve(
                1j * w * np.eye(2) - self._matrix(),
                np.array([0.0, -self.k * self.amplitude / self.m])))
        c, s = math.cos(w * t), math.sin(w * t)
        return (Y[0].real * c - Y[0].imag * s, Y[1].real * c - Y[1].imag * s)

    def held_step(self, t: float, y: tuple[float, float], h: float,
                  F: float) -> tuple[float, float]:
        """(x, v) at t + h from y = (x, v) at t with F [N] held over the step.

        Exact: y(t+h) = y_p(t+h) + e^{Ah} (y(t) − y_p(t)), y_p a particular solution (the
        static deflection under z − F/k plus, while the base moves, the steady response to
        its cosine); a step across T_d is split there.
        """
        if t < self.T_drive < t + h:
            y = self.held_step(t, y, self.T_drive - t, F)
            return self.held_step(self.T_drive, y, t + h - self.T_drive, F)
        E = self._propagator(h)
        if t >= self.T_drive:
            x_p = self.z_lo - F / self.k
            dx, dv = y[0] - x_p, y[1]
            return (x_p + E[0] * dx + E[1] * dv, E[2] * dx + E[3] * dv)
        x_s = self.z_lo + self.amplitude - F / self.k
        p0, p1 = self._steady(t)
        q0, q1 = self._steady(t + h)
        dx, dv = y[0] - x_s - p0, y[1] - p1
        return (x_s + q0 + E[0] * dx + E[1] * dv, q1 + E[2] * dx + E[3] * dv)


def default_cantilever(mat: Material, density: float = 2500.0, k: float = 0.1,
                       damping_ratio: float = 0.1, P_max_hat: float = 2.0,
                       drive_periods: float = 20.0, hold_periods: float = 8.0) -> Cantilever:
    """The demo's system: a solid sphere of ``density`` [kg/m³], cantilever k [N/m],
    c = 2ζ√(k m); the base goes from beyond any pull-off to the z where the quasi-static
    load is P_max_hat·P_s and back in ``drive_periods`` free periods, then rests for
    ``hold_periods`` (the ring-down after the pull-off)."""
    m = sphere_mass(mat.R, density)
    c = 2.0 * damping_ratio * math.sqrt(k * m)
    cp = theory.critical_points(mat.omega)
    k_hat = k * mat.delta_s / mat.P_s
    z_hi = (stable_depth_at_load(P_max_hat, mat.omega) + P_max_hat / k_hat) * mat.delta_s
    z_lo = (1.1 * (cp.delta_c + cp.P_off / k_hat) - 0.2) * mat.delta_s
    T_n = 2.0 * math.pi * math.sqrt(m / k)
    T_d = drive_periods * T_n
    return Cantilever(m=m, k=k, c=c, z_lo=z_lo, amplitude=0.5 * (z_hi - z_lo), T_drive=T_d,
                      t_end=T_d + hold_periods * T_n)


# ----------------------------------------------------------------------------------------
# The FMU as Model Exchange
# ----------------------------------------------------------------------------------------
class MEInstance:
    """One Model Exchange instance of the native FMU (fmpy ``FMU2Model``), in displacement
    control, initialized at δ = x0 and left in Continuous-Time Mode."""

    def __init__(self, fmu_path: str | os.PathLike, material: Material, x0: float,
                 name: str = "me"):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Model

        md = read_model_description(str(fmu_path))
        if md.modelExchange is None:
            raise ValueError(f"{fmu_path}: the FMU has no Model Exchange interface (the "
                             "native FMU has: contact-fmu build --native)")
        self.unzipdir = extract(str(fmu_path))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        self._vd, self._vf = [vr["delta"]], [vr["F"]]
        self._vout = [vr[n] for n in ("F", "a", "k_contact")]
        self._vint, self._vbool = [vr["events"]], [vr["in_contact"], vr["small_strain_ok"]]
        self._z = (ctypes.c_double * len(INDICATORS))()
        self.fmu = FMU2Model(guid=md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=md.modelExchange.modelIdentifier,
                             instanceName=name)
        f = self.fmu
        f.instantiate()
        self._open = True
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        for key, value in material.fmu_parameters().items():
            f.setReal([vr[key]], [value])
        f.setString([vr["control"]], ["displacement"])
        f.setReal(self._vd, [float(x0)])
        f.exitInitializationMode()            # -> Event Mode
        self.new_discrete_states()
        f.enterContinuousTimeMode()
        self.rhs_calls = 0

    def new_discrete_states(self) -> None:
        while self.fmu.newDiscreteStates()[0]:    # newDiscreteStatesNeeded
            pass

    def force(self, t: float, x: float) -> float:
        """F [N] at time t [s] and δ = x [m] (Continuous-Time Mode, no commit)."""
        self.rhs_calls += 1
        self.fmu.setTime(t)
        self.fmu.setReal(self._vd, [x])
        return self.fmu.getReal(self._vf)[0]

    def indicators(self, x: float) -> tuple[float, ...]:
        """The FMU's event indicators at δ = x [m] (:data:`INDICATORS`): > 0 keeps the
        discrete state, < 0 changes it (each from the committed state and the input)."""
        self.fmu.setReal(self._vd, [x])
        self.fmu.getEventIndicators(self._z, len(INDICATORS))
        return tuple(self._z)

    def outputs(self, x: float) -> dict[str, Any]:
        """The outputs at δ = x [m]; the discrete ones (in_contact, small_strain_ok, events)
        are the committed state's in Continuous-Time Mode."""
        self.fmu.setReal(self._vd, [x])
        F, a, k = self.fmu.getReal(self._vout)
        contact, ok = (bool(b) for b in self.fmu.getBoolean(self._vbool))
        return {"F": F, "a": a, "k_contact": k, "events": self.fmu.getInteger(self._vint)[0],
                "in_contact": contact, "small_strain_ok": ok}

    def event(self, t: float, x: float) -> dict[str, Any]:
        """Take the event at (t, x): Event Mode, fmi2NewDiscreteStates, back to
        Continuous-Time Mode; the outputs after the jump."""
        self.fmu.setTime(t)
        self.fmu.setReal(self._vd, [x])
        self.fmu.enterEventMode()
        self.new_discrete_states()
        self.fmu.enterContinuousTimeMode()
        return self.outputs(x)

    def close(self) -> None:
        if self._open:
            self._open = False
            try:
                self.fmu.terminate()
            finally:
                self.fmu.freeInstance()
                shutil.rmtree(self.unzipdir, ignore_errors=True)


@dataclass
class MESolution:
    """The ME run: the accepted steps' dense outputs (``pieces``: (t0, t1, interpolant)),
    samples (t, x, v, F, a, in_contact, small_strain_ok, events; the discrete ones as the
    FMU shows them, the committed state's) and the located events."""

    pieces: list = field(default_factory=list)
    samples: list = field(default_factory=list)
    events: list = field(default_factory=list)
    steps: int = 0
    rhs_calls: int = 0

    def state(self, t) -> np.ndarray:
        """(x [m], v [m/s]) at the times t [s] (the dense output of the step holding each t)."""
        t = np.atleast_1d(np.asarray(t, float))
        starts = np.array([p[0] for p in self.pieces])
        idx = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.pieces) - 1)
        out = np.empty((2, t.size))
        for j in np.unique(idx):
            sel = idx == j
            out[:, sel] = self.pieces[j][2](t[sel])
        return out


def integrate_me(fmu_path, mat: Material, cant: Cantilever, rtol: float = ME_RTOL,
                 samples_per_step: int = 6) -> MESolution:
    """Integrate the cantilever with the FMU as Model Exchange, locating every event
    (see the module docstring); return the :class:`MESolution`."""
    from scipy.integrate import DOP853, solve_ivp

    T_n = cant.natural_period
    scale_x = mat.delta_s
    atol = np.array([1e-3 * rtol * scale_x, 1e-3 * rtol * scale_x * 2.0 * math.pi / T_n])
    x0 = float(cant.z(0.0))
    me = MEInstance(fmu_path, mat, x0)
    sol = MESolution()

    def rhs(t, y):
        return cant.rhs(t, y, me.force(t, y[0]))

    def sample(t0, t1, interp):
        ts = np.linspace(t0, t1, samples_per_step + 1)[1:]
        ys = interp(ts)
        for t, (x, v) in zip(ts, ys.T):
            sol.samples.append(_sample(t, x, v, me.outputs(x)))

    def integrate_to(t0, y0, tau):
        r = solve_ivp(rhs, (t0, t0 + tau), y0, method="DOP853", rtol=rtol, atol=atol,
                      dense_output=True)
        return r.y[:, -1], r.sol

    def fired(x):
        """The indicators that put x past an event (their indices in :data:`INDICATORS`).
        Each fires where it is < 0; at 0 exactly, by the FMU's tie rules: the contact
        indicator out of contact (z = −X = 0 is the touch, where the law jumps in) but not
        in contact (z = X − X_end = 0 is still on the branch); the small-strain one only
        while small_strain_ok is false (z = 0 is a = R/5, and the output's rule is
        a ≤ R/5).  (In Continuous-Time Mode the FMU's discrete outputs are the committed
        state's, so they cannot tell by themselves.)"""
        z = me.indicators(x)
        if not all(math.isfinite(v) for v in z):
            raise RuntimeError(f"the FMU gave event indicators {z} at x = {x!r} m")
        tie = me.outputs(x) if 0.0 in z else None
        return tuple(i for i, v in enumerate(z) if v < 0.0 or (v == 0.0 and not tie[
            ("in_contact", "small_strain_ok")[i]]))

    try:
        t, y = 0.0, np.array([x0, 0.0])
        sol.samples.append(_sample(t, x0, 0.0, me.outputs(x0)))
        while t < cant.t_end:
            solver = DOP853(rhs, t, y, cant.t_end, rtol=rtol, atol=atol)
            restart = False
            while solver.status == "running":
                t_old, y_old = solver.t, solver.y.copy()
                solver.step()
                sol.steps += 1
                if not fired(solver.y[0]):
                    piece = solver.dense_output()
                    sol.pieces.append((t_old, solver.t, piece))
                    sample(t_old, solver.t, piece)
                    me.fmu.completedIntegratorStep()
                    continue
                # an indicator changed sign in this step: bisect on the time inside it for
                # the first crossing of any; every trial state is integrated afresh from the
                # step's start, so no force from beyond the event enters the states before
                # it (past the event the FMU gives the continuous extension of its discrete
                # state, not the jump, but past the pull-off that extension, the force held
                # at the branch end, has a kink that the step's dense output would smear)
                lo, hi = 0.0, solver.t - t_old
                y_lo, y_hi, piece_lo = y_old, solver.y.copy(), None
                while hi - lo > ROOT_TOL * T_n:
                    mid = 0.5 * (lo + hi)
                    y_mid, piece = integrate_to(t_old, y_old, mid)
                    if fired(y_mid[0]):
                        hi, y_hi = mid, y_mid
                    else:
                        lo, y_lo, piece_lo = mid, y_mid, piece
                if piece_lo is not None:
                    sol.pieces.append((t_old, t_old + lo, piece_lo))
                    sample(t_old, t_old + lo, piece_lo)
                which = fired(y_hi[0])
                z_before, z_at = me.indicators(y_lo[0]), me.indicators(y_hi[0])
                before = me.outputs(y_lo[0])      # still the committed state: no jump yet
                t_ev = t_old + hi
                after = me.event(t_ev, y_hi[0])
                sol.events.append(_check_event(t_ev, y_hi, y_lo, hi - lo, which, z_before,
                                               z_at, before, after))
                sol.samples.append(_sample(t_ev, y_hi[0], y_hi[1], after))
                t, y = t_ev, y_hi.copy()
                restart = True
                break
            if not restart:
                break
        sol.rhs_calls = me.rhs_calls
    finally:
        me.close()
    return sol


def _sample(t: float, x: float, v: float, o: dict[str, Any]) -> tuple:
    return (t, x, v, o["F"], o["a"], o["in_contact"], o["small_strain_ok"], o["events"])


def _check_event(t, y, y_before, t_bracket, which, z_before, z_at, before, after):
    """The record of an event taken at (t, y) after the indicators ``which`` fired: its
    kind, where it is, both sides of it.  Raises if the update did not do what the
    indicators announced (a contact event counts one more event, a small-strain event flips
    small_strain_ok, and nothing else changes the discrete state)."""
    where = f"at t = {t!r} s, x = {y[0]!r} m"
    if 0 in which:
        if after["events"] <= before["events"]:
            raise RuntimeError(f"fmi2NewDiscreteStates took no contact event {where} past "
                               "the contact indicator's sign change")
        kind = "jump_in" if after["in_contact"] else "pull_off"
    else:
        if after["events"] != before["events"] or after["in_contact"] != before["in_contact"]:
            raise RuntimeError(f"fmi2NewDiscreteStates took a contact event {where} that the "
                               "contact indicator did not announce")
        kind = "strain_restored" if after["small_strain_ok"] else "strain_exceeded"
    flipped = after["small_strain_ok"] != before["small_strain_ok"]
    if (1 in which) != flipped and not (0 in which and flipped):
        raise RuntimeError(f"small_strain_ok went {before['small_strain_ok']} -> "
                           f"{after['small_strain_ok']} {where}, but the small-strain "
                           f"indicator {'fired' if 1 in which else 'did not fire'}")
    return {"kind": kind, "indicators": [INDICATORS[i] for i in which],
            "t": float(t), "x": float(y[0]), "v": float(y[1]),
            "x_before": float(y_before[0]), "t_bracket": float(t_bracket),
            "z_before": list(z_before), "z_at": list(z_at),
            "F_before": before["F"], "F_after": after["F"],
            "a_before": before["a"], "a_after": after["a"],
            "small_strain_ok_before": before["small_strain_ok"],
            "small_strain_ok": after["small_strain_ok"], "events": after["events"]}


# ----------------------------------------------------------------------------------------
# The FMU as Co-Simulation, explicit coupling
# ----------------------------------------------------------------------------------------
def cosimulate(session, mat: Material, cant: Cantilever, h: float) -> dict[str, Any]:
    """The cantilever co-simulated at communication step h [s] (see the module docstring):
    arrays t, x, v, F (F held over [t_n, t_n + h]), in_contact, and the events as
    (kind, t_n, x_n)."""
    inst = session.instance(mat, control="displacement", name=f"cs{h:.3e}")
    f, vr = inst.fmu, session.vr
    vd, vf, ve, vc = [vr["delta"]], [vr["F"]], [vr["events"]], [vr["in_contact"]]
    n = int(round(cant.t_end / h))
    t = np.arange(n + 1) * h
    xs, vs, F, inc = [], [], [], []
    y = (float(cant.z(0.0)), 0.0)
    events, committed = [], 0
    try:
        for i, t_i in enumerate(t.tolist()):
            xs.append(y[0])
            vs.append(y[1])
            f.setReal(vd, [y[0]])
            f.doStep(currentCommunicationPoint=t_i, communicationStepSize=h)
            F_i = f.getReal(vf)[0]
            F.append(F_i)
            ev, contact = f.getInteger(ve)[0], bool(f.getBoolean(vc)[0])
            inc.append(contact)
            if ev > committed:
                events.append(("jump_in" if contact else "pull_off", t_i, y[0]))
                committed = ev
            if i < n:
                y = cant.held_step(t_i, y, h, F_i)
    finally:
        inst.close()
    return {"h": h, "t": t, "x": np.array(xs), "v": np.array(vs), "F": np.array(F),
            "in_contact": np.array(inc), "events": events}


def observed_order(hs: Sequence[float], errors: Sequence[float]) -> float:
    """Slope of the least-squares line through (log h, log error)."""
    return float(np.polyfit(np.log(hs), np.log(errors), 1)[0])


# ----------------------------------------------------------------------------------------
# The demo
# ----------------------------------------------------------------------------------------
def _law(mat: Material) -> ContactLaw:
    p = ContactParameters(radius=mat.R, shear_modulus=mat.mu, surface_tension=mat.sigma,
                          work_of_adhesion=mat.W, poisson_ratio=mat.nu)
    return ContactLaw(p, control="displacement")


def law_strain_limit(mat: Material) -> float:
    """The in-process law's input δ [m] on its contact branch where the radius crosses R/5:
    the largest double with a ≤ R/5 (small_strain_ok true), found by bisection on the law's
    own response to adjacent doubles; NaN if the law's input range ends before."""
    law = _law(mat)
    law.step(0.0)                                  # the touch: on the contact branch
    R5 = 0.2 * mat.R

    def ok(d):
        return law.peek(d).radius <= R5

    lo, hi = 0.0, mat.delta_s
    if not ok(lo):
        return 0.0                                 # the jump-in already exceeds R/5
    while ok(hi):
        lo, hi = hi, 2.0 * hi
        try:
            law.peek(hi)
        except ValueError:                          # beyond the law's input range
            return math.nan
    while True:
        mid = 0.5 * (lo + hi)
        if not lo < mid < hi:
            return lo
        if ok(mid):
            lo = mid
        else:
            hi = mid


def law_critical_inputs(mat: Material) -> dict[str, float]:
    """The in-process law's touch and pull-off inputs δ [m] (displacement control), and
    ``strain_limit``, where its radius crosses R/5 (:func:`law_strain_limit`)."""
    return {**_law(mat).critical_inputs(), "strain_limit": law_strain_limit(mat)}


def run(out_dir: str | os.PathLike = "out", show: bool = False, *,
        fmu: str | os.PathLike | None = None, omega: float = 1.0,
        material: Material = DEFAULT_MATERIAL, k_cantilever: float = 0.1,
        damping_ratio: float = 0.1, density: float = 2500.0, drive_periods: float = 20.0,
        hold_periods: float = 8.0,
        steps_per_period: Sequence[int] = DEFAULT_STEPS_PER_PERIOD, fit_points: int = 5,
        me_rtol: float = ME_RTOL, verbose: bool = True) -> dict[str, Any]:
    """Run the ME-vs-CS demo on the native FMU; return the summary dict (SI units).

    Parameters
    ----------
    out_dir, show, material, verbose
        As :func:`contact_fmu.demos.approach_retract.run`.
    fmu : path, optional
        The native FMU (it needs Model Exchange); default: build ``ContactFMUNative.fmu``
        into ``out_dir`` with the system C compiler.
    omega : float
        ω (29a) [1] (σ is set from it).
    k_cantilever, damping_ratio, density, drive_periods, hold_periods
        The mechanics (:func:`default_cantilever`).
    steps_per_period : sequence of int
        The CS runs' communication steps h = T_n/k for each k.
    fit_points : int
        The observed order is fitted over this many of the finest steps.
    me_rtol : float
        Tolerance of the ME integration; a second ME run at me_rtol/100 measures its error.

    Returns
    -------
    dict
        The system (m, k, c, T_n, drive), ``me_events`` (kind — jump_in, pull_off, or
        strain_exceeded/strain_restored where the radius crosses R/5 —, the indicators that
        fired, t [s], x [m], v [m/s], F, a and small_strain_ok before/after, bracket [s]),
        ``a_max_over_R`` and ``x_max`` [m] of the ME run, the law's critical inputs [m]
        (with ``strain_limit``, where its radius is R/5), per CS run
        (``cs_runs``) h [s], errors [m] and event times [s], ``order_max``/``order_rms``,
        ``me_self_error`` [m], ``files``, ``seconds``.
    """
    elapsed = timed()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fmu_path = ensure_native_fmu(out, fmu, verbose)
    mat = material_for_omega(float(omega), material)
    cant = default_cantilever(mat, density, k_cantilever, damping_ratio,
                              drive_periods=drive_periods, hold_periods=hold_periods)
    T_n = cant.natural_period
    me = integrate_me(fmu_path, mat, cant, me_rtol)
    check = integrate_me(fmu_path, mat, cant, me_rtol / 100.0, samples_per_step=1)

    from .common import FMUSession

    runs, shown = [], []
    with FMUSession(fmu_path) as session:
        for k in steps_per_period:
            cs = cosimulate(session, mat, cant, T_n / int(k))
            runs.append(_compare(cs, me, int(k)))
            if len(shown) < 2:
                shown.append(cs)
    fine = sorted(runs, key=lambda r: r["h"])[:max(2, int(fit_points))]
    grid = np.linspace(0.0, cant.t_end, 4001)
    self_error = float(np.max(np.abs(me.state(grid)[0] - check.state(grid)[0])))
    summary = {
        "demo": NAME, "fmu": str(fmu_path),
        **material_summary(mat, "omega", "sigma", "R", "mu", "W", "P_s", "delta_s"),
        "mass": cant.m, "k_cantilever": cant.k, "damping": cant.c, "natural_period": T_n,
        "drive_period": cant.T_drive, "t_end": cant.t_end, "z_min": cant.z_lo,
        "z_max": cant.z_lo + 2.0 * cant.amplitude,
        "me_events": me.events, "me_steps": me.steps, "me_rhs_calls": me.rhs_calls,
        "a_max_over_R": max(smp[4] for smp in me.samples) / mat.R,
        "x_max": max(smp[1] for smp in me.samples),
        "me_rtol": me_rtol, "me_self_error": self_error,
        "law_critical_inputs": law_critical_inputs(mat),
        "cs_runs": runs, "fit_steps": [r["h"] for r in fine],
        "order_max": observed_order([r["h"] for r in fine], [r["error_max"] for r in fine]),
        "order_rms": observed_order([r["h"] for r in fine], [r["error_rms"] for r in fine]),
    }
    files = _write(out, summary, me, shown, cant, mat, show)
    return finish_run(summary, files, elapsed, verbose, print_summary)


def _compare(cs: dict[str, Any], me: MESolution, k: int) -> dict[str, Any]:
    err = np.abs(cs["x"] - me.state(cs["t"])[0])
    row = {"steps_per_period": k, "h": cs["h"], "steps": len(cs["t"]) - 1,
           "error_max": float(np.max(err)), "error_rms": float(np.sqrt(np.mean(err ** 2))),
           "events": [e[0] for e in cs["events"]]}
    for kind in ("jump_in", "pull_off"):
        t_cs = [e[1] for e in cs["events"] if e[0] == kind]
        t_me = [e["t"] for e in me.events if e["kind"] == kind]
        row[f"t_{kind}"] = float(t_cs[0]) if t_cs else math.nan
        row[f"dt_{kind}"] = float(t_cs[0] - t_me[0]) if t_cs and t_me else math.nan
    return row


#: The key in :func:`law_critical_inputs` of each event kind's critical input.
_CRITICAL_INPUT = {"jump_in": "touch", "pull_off": "pull_off", "strain_exceeded": "strain_limit",
                   "strain_restored": "strain_limit"}


def print_summary(s: dict[str, Any]) -> None:
    print(f"Model Exchange vs co-simulation (native FMU): m = {s['mass']:.4g} kg, "
          f"k_c = {format_si(s['k_cantilever'], 'N/m')}, c = {s['damping']:.3g} N·s/m, "
          f"T_n = {format_si(s['natural_period'], 's')}, ω = {s['omega']:g}")
    crit = s["law_critical_inputs"]
    rows = [[KIND_LABELS[e["kind"]], "+".join(e["indicators"]), format_si(e["t"], "s"),
             f"{e['x']:.17g}", f"{crit[_CRITICAL_INPUT[e['kind']]]:.17g}",
             format_si(e["F_before"], "N"), format_si(e["F_after"], "N"),
             f"{e['a_before'] / s['R']:.6f} → {e['a_after'] / s['R']:.6f}",
             f"{e['small_strain_ok_before']!s:.1} → {e['small_strain_ok']!s:.1}",
             f"{e['t_bracket']:.1e}"]
            for e in s["me_events"]]
    print_table(f"  ME events ({s['me_steps']} DOP853 steps at rtol {s['me_rtol']:g}, "
                f"{s['me_rhs_calls']} force calls; its error vs rtol/100: "
                f"{format_si(s['me_self_error'], 'm')}):",
                ["event", "indicator", "t", "x = δ at event [m]", "law's critical δ [m]",
                 "F before", "F after", "a/R before → after", "small_strain_ok",
                 "bracket [s]"], rows)
    if not any(e["kind"].startswith("strain") for e in s["me_events"]):
        print(f"  no small-strain event: the radius stays below R/5 (max a/R = "
              f"{s['a_max_over_R']:.4f} < 0.2; max x = {format_si(s['x_max'], 'm')}, the "
              f"law's a = R/5 is at δ = {format_si(crit['strain_limit'], 'm')}), so "
              "small_strain_ok stays true")
    rows = [[f"T_n/{r['steps_per_period']}", format_si(r["h"], "s"), str(r["steps"]),
             format_si(r["error_max"], "m"), format_si(r["error_rms"], "m"),
             f"{r['dt_jump_in'] / r['h']:.3f}", f"{r['dt_pull_off'] / r['h']:.3f}"]
            for r in s["cs_runs"]]
    print_table("  co-simulation (explicit coupling, force held over h) against ME:",
                ["h", "h [s]", "steps", "max |x_CS − x_ME|", "RMS", "Δt jump-in / h",
                 "Δt pull-off / h"], rows)
    print(f"  observed order over the {len(s['fit_steps'])} finest h: "
          f"{s['order_max']:.2f} (max error), {s['order_rms']:.2f} (RMS); expected 1 (the "
          "held force lags by h/2; CS takes an event at the first communication point past "
          "it, so 0 < Δt ≤ h at the jump-in, where the motion before it is exact)")
    print(f"  ({s['seconds']:.1f} s)")


# ----------------------------------------------------------------------------------------
# Output
# ----------------------------------------------------------------------------------------
def _write(out: Path, s: dict[str, Any], me: MESolution, shown: list, cant: Cantilever,
           mat: Material, show: bool) -> list[Path]:
    t, x, v, F, a, inc, ok, ev = (np.array(c) for c in zip(*me.samples))
    z = cant.z(t)
    comments = [
        "sphere on a cantilever (host: m x'' = k_c (z - x) - c x' - F) + ContactFMUNative.fmu",
        f"m = {cant.m} kg, k_c = {cant.k} N/m, c = {cant.c} N s/m, T_n = {s['natural_period']} s;"
        f" R = {mat.R} m, mu = {mat.mu} Pa, sigma = {mat.sigma} N/m, W = {mat.W} J/m^2"]
    files = [write_csv(out / f"{NAME}.csv", {
        "t [s]": t, "z [m]": z, "x [m]": x, "v [m/s]": v, "F [N]": F,
        "spring_force [N]": cant.k * (z - x), "a [m]": a, "in_contact [1]": inc.astype(bool),
        "small_strain_ok [1]": ok.astype(bool), "events [1]": ev.astype(int)},
        comments=comments + ["Model Exchange (DOP853, events located in the step)"])]
    cs_cols: dict[str, list] = {}
    for cs in shown:
        for key, col in (("h [s]", np.full(len(cs["t"]), cs["h"])), ("t [s]", cs["t"]),
                         ("x [m]", cs["x"]), ("v [m/s]", cs["v"]), ("F [N]", cs["F"]),
                         ("in_contact [1]", cs["in_contact"])):
            cs_cols.setdefault(key, []).extend(col.tolist())
    files.append(write_csv(out / f"{NAME}_cs.csv", cs_cols,
                           comments=comments + ["Co-Simulation, explicit coupling (F held "
                                                "over each communication step h)"]))
    keys = ("steps_per_period", "h", "steps", "error_max", "error_rms", "t_jump_in",
            "dt_jump_in", "t_pull_off", "dt_pull_off")
    units = ("1", "s", "1", "m", "m", "s", "s", "s", "s")
    files.append(write_csv(out / f"{NAME}_convergence.csv",
                           {f"{k} [{u}]": [r[k] for r in s["cs_runs"]]
                            for k, u in zip(keys, units)}))
    summ = {f"{k} [{u}]": [s[k]] for k, u in (
        ("mass", "kg"), ("k_cantilever", "N/m"), ("damping", "N s/m"),
        ("natural_period", "s"), ("order_max", "1"), ("order_rms", "1"),
        ("me_self_error", "m"), ("a_max_over_R", "1"))}
    seen: dict[str, int] = {}
    for e in s["me_events"]:
        seen[e["kind"]] = n = seen.get(e["kind"], 0) + 1
        name = e["kind"] if n == 1 else f"{e['kind']}_{n}"
        summ[f"{name}_t [s]"] = [e["t"]]
        summ[f"{name}_x [m]"] = [e["x"]]
    files.append(write_csv(out / f"{NAME}_summary.csv", summ))
    files.append(_plot_time(out, s, me, shown, cant, show))
    files.append(_plot_convergence(out, s, show))
    return files


def _plot_time(out, s, me, shown, cant, show) -> Path:
    T = np.linspace(0.0, cant.t_end, 6001)
    xm = me.state(T)[0]
    t_s, F_s = (np.array([smp[j] for smp in me.samples]) for j in (0, 3))
    contact = [e for e in me.events if e["kind"] in ("jump_in", "pull_off")]
    strain = [e for e in me.events if e not in contact]
    st, ut = si_unit(T, "s")
    sx, ux = si_unit(np.r_[xm, cant.z(T)], "m")
    sF, uF = si_unit(F_s, "N")
    fig = _figure(show, (11, 8))
    gs = fig.add_gridspec(3, 2, height_ratios=(1.2, 1.0, 1.1))
    ax = fig.add_subplot(gs[0, :])
    bx = fig.add_subplot(gs[1, :], sharex=ax)
    zooms = [fig.add_subplot(gs[2, j]) for j in range(2)]
    colours = ("C1", "C2")
    ax.plot(T / st, cant.z(T) / sx, color="0.6", lw=1.0, label="cantilever base z(t)")
    ax.plot(T / st, xm / sx, color="k", lw=1.3, zorder=3, label="sphere x(t), Model Exchange")
    bx.plot(t_s / st, F_s / sF, color="k", lw=1.2, zorder=3,
            label="contact load F, Model Exchange")
    for cs, col in zip(shown, colours):
        lab = f"co-simulation, h = T_n/{int(round(s['natural_period'] / cs['h']))}"
        ax.plot(cs["t"] / st, cs["x"] / sx, color=col, lw=0.9, label=lab)
        bx.step(cs["t"] / st, cs["F"] / sF, where="post", color=col, lw=0.9, label=lab)
    for a in (ax, bx):
        a.axhline(0.0, color="k", lw=0.5)
        for e in contact:
            a.axvline(e["t"] / st, color="k", ls=":", lw=0.8)
        for e in strain:
            a.axvline(e["t"] / st, color="C3", ls="--", lw=0.8)
    for e in contact:
        ax.annotate(KIND_LABELS[e["kind"]], (e["t"] / st, e["x"] / sx),
                    xytext=(-52, 8) if e["kind"] == "jump_in" else (6, 8),
                    textcoords="offset points", fontsize=9)
    if strain:
        x5 = s["law_critical_inputs"]["strain_limit"]
        ax.axhline(x5 / sx, color="C3", lw=0.6, ls="--",
                   label=f"δ where the law's a = R/5 ({format_si(x5, 'm', 3)})")
        for e in strain:
            ax.annotate(KIND_LABELS[e["kind"]], (e["t"] / st, e["x"] / sx), color="C3",
                        xytext=(-44, 8) if e["kind"] == "strain_exceeded" else (4, 8),
                        textcoords="offset points", fontsize=9)
        note = (f"dashed red: small-strain events (indicator z[1]): a crosses R/5, "
                f"small_strain_ok flips (max a/R = {s['a_max_over_R']:.3f})")
    else:
        note = (f"no small-strain event: max a/R = {s['a_max_over_R']:.3f} < 0.2, so "
                "small_strain_ok stays true")
    bx.set_title(note, fontsize=9)
    label_axes(ax, None, f"position [{ux}] (> 0 into the substrate)",
               f"Sphere on a cantilever, native FMU: Model Exchange vs co-simulation "
               f"(ω = {s['omega']:g}, T_n = {format_si(s['natural_period'], 's', 3)})",
               legend=True)
    label_axes(bx, f"time t [{ut}]", f"force [{uF}]", legend=True)
    for zx, e in zip(zooms, contact):
        w = 0.6 * s["natural_period"]
        sel = (T > e["t"] - 0.5 * w) & (T < e["t"] + w)
        zx.plot(T[sel] / st, xm[sel] / sx, color="k", lw=1.3, zorder=3, label="Model Exchange")
        for cs, col in zip(shown, colours):
            sc = (cs["t"] > e["t"] - 0.5 * w) & (cs["t"] < e["t"] + w)
            zx.plot(cs["t"][sc] / st, cs["x"][sc] / sx, ".-", color=col, lw=0.8, ms=4,
                    label=f"CS, h = T_n/{int(round(s['natural_period'] / cs['h']))}")
            for kind, tc, xc in cs["events"]:
                if kind == e["kind"]:
                    zx.plot([tc / st], [xc / sx], "o", mfc="none", mec=col, ms=9)
        zx.axvline(e["t"] / st, color="k", ls=":", lw=0.8)
        zx.axhline(e["x"] / sx, color="k", lw=0.5,
                   label="δ = 0 (touch)" if e["kind"] == "jump_in" else "δ = δ_c (branch end)")
        label_axes(zx, f"time t [{ut}]", f"x [{ux}]",
                   f"{KIND_LABELS[e['kind']]}: ME event at {format_si(e['t'], 's', 5)}; "
                   "circles: CS takes it", legend=True)
    return finish_figure(fig, out / f"{NAME}_time.png", show)


def _plot_convergence(out, s, show) -> Path:
    runs = s["cs_runs"]
    h = np.array([r["h"] for r in runs])
    fit_h = np.array(s["fit_steps"])
    fit = np.isin(h, fit_h)
    fig = _figure(show, (11, 4.6))
    ax, bx = fig.subplots(1, 2)
    for key, mk, lab in (("error_max", "o", "max"), ("error_rms", "s", "RMS")):
        e = np.array([r[key] for r in runs])
        order = s["order_max" if key == "error_max" else "order_rms"]
        ax.loglog(h, e, mk + "-", ms=5, label=f"{lab} |x_CS − x_ME| (observed order {order:.2f})")
        c = np.polyfit(np.log(h[fit]), np.log(e[fit]), 1)
        ax.loglog(fit_h, np.exp(np.polyval(c, np.log(fit_h))), color="k", lw=0.7, ls="--")
    ax.text(0.98, 0.03, f"dashed: least-squares fits over the {fit.sum()} finest h\n"
            f"ME's own error (rtol {s['me_rtol']:g} vs {s['me_rtol'] / 100:g}): "
            f"{format_si(s['me_self_error'], 'm', 2)}", transform=ax.transAxes, ha="right",
            va="bottom", fontsize=8)
    label_axes(ax, "communication step h [s]", "error in sphere position x [m]",
               "Co-simulation converges to Model Exchange", legend=True)
    for kind, mk, col in (("jump_in", "^", "C3"), ("pull_off", "v", "C2")):
        dt = np.array([r[f"dt_{kind}"] for r in runs])
        bx.loglog(h, np.abs(dt), "-", color=col, lw=1.0)
        late = dt >= 0
        bx.loglog(h[late], dt[late], mk, color=col, ms=7,
                  label=f"{kind.replace('_', '-')}: t_CS − t_ME")
        if np.any(~late):
            bx.loglog(h[~late], -dt[~late], mk, mfc="none", mec=col, ms=7,
                      label=f"{kind.replace('_', '-')}: t_ME − t_CS (CS early)")
    bx.loglog(h, h, color="k", lw=0.8, ls="--", label="Δt = h")
    label_axes(bx, "communication step h [s]", "event time difference |Δt| [s]",
               "CS takes each event up to about one step late", legend=True)
    for a in (ax, bx):
        a.grid(True, which="both", lw=0.3, alpha=0.5)
    return finish_figure(fig, out / f"{NAME}_convergence.png", show)


def _figure(show: bool, figsize):
    if show:
        import matplotlib.pyplot as plt

        return plt.figure(figsize=figsize)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


main = demo_main(run, NAME, __doc__)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

"""Demo 4: dynamic co-simulation — fmpy steps the FMU together with a mass–spring–damper.

The sphere (mass m) hangs on a spring k_s (with a dashpot c) from a support that is moved
towards the substrate and back; gravity is left out (it only shifts the support).  All
positions are measured along the indentation direction (> 0 towards/into the substrate):
x [m] is the sphere's position, equal to the indentation δ (x < 0 is a gap), z_s(t) [m] the
support's.  The FMU runs in displacement control with input ``delta = x``; its output
``F`` [N] is the load the sphere exerts on the substrate (> 0 compressive), so the
substrate pushes back on the sphere with −F.  The master (this module) integrates

    m ẍ = k_s (z_s − x) − c ẋ + F_contact,    F_contact = −F,

by velocity Verlet (the dashpot implicit in the second half-kick): x_{n+1} from the
half-step velocity, then ``setReal(delta = x_{n+1})``, ``doStep`` (commits the hysteresis
state — the law has no internal time dependence) and ``getReal(F)`` by direct feedthrough.
Quasi-statically, F = k_s (z_s − x): the compliant-support law of the AFM demo.

Dynamics add what the quasi-static law cannot show: at first touch (x = 0) the adhesive
force snaps the sphere in and it rings about its equilibrium; on retraction the sphere
stays stuck past the quasi-static instability (dz/da = 0) until it reaches the
displacement-controlled end of the branch δ_c and snaps out, after which it rings on the
spring.  The energy balance W_support = ΔKE + ΔU_spring + D_dashpot + W_ext (W_ext the
FMU's ∫F dδ) checks the master's integration.

Written to ``out_dir``: ``dynamic_cosim.csv``, ``dynamic_cosim_summary.csv``,
``dynamic_cosim_time.png`` (x(t), z_s(t), F(t)), ``dynamic_cosim_F_delta.png`` (F vs x on
the static branch).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from .. import theory
from ..law import ContactLaw, ContactParameters
from .common import (DEFAULT_MATERIAL, FMUSession, Material, finish_figure, format_si,
                     material_for_omega, new_figure, print_table, demo_main, finish_run, label_axes,
                     material_summary, start_run, si_unit, stable_depth_at_load, write_csv)

NAME = "dynamic_cosim"


def sphere_mass(radius: float, density: float) -> float:
    """Mass of a solid sphere [kg]; ``radius`` [m], ``density`` [kg/m³]."""
    return density * 4.0 / 3.0 * math.pi * radius ** 3


def run(out_dir: str | os.PathLike = "out", show: bool = False, *,
        fmu: str | os.PathLike | None = None, omega: float = 1.0,
        material: Material = DEFAULT_MATERIAL, density: float = 2500.0,
        k_spring: float = 0.1, damping_ratio: float = 0.05, P_max_hat: float = 2.0,
        drive_periods: float = 30.0, steps_per_period: int = 60, cycles: int = 2,
        event_location: bool = True, verbose: bool = True) -> dict[str, Any]:
    """Run the dynamic co-simulation; return the summary dict (SI units).

    Parameters
    ----------
    out_dir, show, fmu, material, verbose
        As :func:`contact_fmu.demos.approach_retract.run`.
    omega : float
        ω (29a) [1] (σ is set from it).
    density : float
        Density of the sphere [kg/m³] (glass: 2500); m = ρ·4πR³/3.
    k_spring : float
        Stiffness k_s of the spring from the support [N/m].
    damping_ratio : float
        ζ of the free oscillator [1]; c = 2ζ√(k_s m) [N·s/m].
    P_max_hat : float
        Quasi-static peak load of the cycle in units of 3πRW/2 [1] (sets the stroke).
    drive_periods : float
        Duration of one support cycle in free-oscillation periods T_n = 2π√(m/k_s) [1].
    steps_per_period : int
        Communication steps per T_n (h = T_n/steps_per_period [s]).
    cycles : int
        Number of support cycles (≥ 1).
    event_location : bool
        Locate each snap-in / snap-out inside its step (bisection on the sub-step with
        direct-feedthrough reads) and step exactly to it, as an event-aware master does;
        without it the force jumps over a whole step and the energy balance is only O(h).

    Returns
    -------
    dict
        Mass [kg], c [N·s/m], step h [s], per event the time [s], support position [m],
        sphere position [m] and force [N] (``snap_ins``, ``snap_outs``), the quasi-static
        pull-off support position of the compliant law [m], energies [J] and the relative
        energy-balance residual, ``files``, ``seconds``.
    """
    if cycles < 1:
        raise ValueError(f"cycles must be >= 1 (got {cycles})")
    if not (k_spring > 0 and density > 0 and damping_ratio >= 0 and steps_per_period >= 4
            and drive_periods > 0):
        raise ValueError("k_spring, density, drive_periods must be > 0, damping_ratio >= 0, "
                         f"steps_per_period >= 4 (got {k_spring}, {density}, {drive_periods}, "
                         f"{damping_ratio}, {steps_per_period})")
    elapsed, out, fmu_path = start_run(out_dir, fmu, verbose)
    mat = material_for_omega(float(omega), material)
    cp = theory.critical_points(mat.omega)
    m = sphere_mass(mat.R, density)
    ks = float(k_spring)
    c = 2.0 * damping_ratio * math.sqrt(ks * m)
    T_n = 2.0 * math.pi * math.sqrt(m / ks)
    h = T_n / steps_per_period
    T_d = drive_periods * T_n
    n_steps = int(round(cycles * T_d / h))
    # support stroke: quasi-static peak load P_max_hat·P_s, retraction beyond any pull-off
    k_hat = ks * mat.delta_s / mat.P_s
    z_hi = (stable_depth_at_load(P_max_hat, mat.omega) + P_max_hat / k_hat) * mat.delta_s
    z_lo = (1.1 * (cp.delta_c + cp.P_off / k_hat) - 0.2) * mat.delta_s
    amp = 0.5 * (z_hi - z_lo)

    def z_s(t):
        return z_lo + amp * (1.0 - np.cos(2.0 * np.pi * t / T_d))

    def zdot(t):
        return amp * 2.0 * np.pi / T_d * np.sin(2.0 * np.pi * t / T_d)

    # quasi-static reference: the same spring as a compliant support
    p = ContactParameters(radius=mat.R, shear_modulus=mat.mu, surface_tension=mat.sigma,
                          work_of_adhesion=mat.W, poisson_ratio=mat.nu)
    qs = ContactLaw(p, control="compliant", support_stiffness=ks).critical_inputs()

    rows: list[tuple] = []
    with FMUSession(fmu_path) as session:
        inst = session.instance(mat, control="displacement")
        state = (0.0, float(z_s(0.0)), 0.0)      # t, x, v: at rest on the unstretched spring
        o = inst.peek(state[1])

        def record(st, out):
            rows.append((st[0], float(z_s(st[0])), st[1], st[2], out["F"], out["a"],
                         out["k_contact"], out["in_contact"], out["events"], out["W_ext"],
                         out["E_released"]))

        def trial(st, F, dt):
            """Position after a step dt (the drift of velocity Verlet) and the acceleration."""
            t, x, v = st
            acc = (ks * (z_s(t) - x) - c * v - F) / m
            return x + dt * (v + 0.5 * dt * acc), acc

        def advance(st, F, dt):
            """One velocity-Verlet step of size dt: drift, commit the FMU at the new x (one
            doStep), read F (direct feedthrough), kick with the dashpot taken implicitly."""
            t, x, v = st
            x1, acc = trial(st, F, dt)
            out = inst.step(x1, dt)
            v_half = v + 0.5 * dt * acc
            v1 = (v_half + 0.5 * dt * (ks * (z_s(t + dt) - x1) - out["F"]) / m) \
                / (1.0 + 0.5 * dt * c / m)
            return (t + dt, x1, v1), out

        record(state, o)
        for n in range(n_steps):
            F = o["F"]
            dt = (n + 1) * h - state[0]          # keep the grid: t_n = n h
            n0 = inst.committed_events
            if event_location and inst.events_at(trial(state, F, dt)[0]) > n0:
                # an event inside the step: bisect on the sub-step (uncommitted reads), then
                # step to just before it, across it in a tiny step (the force jumps at fixed
                # position, as in the law), and on to the grid point
                lo, hi = inst.bisect(0.0, dt, lambda tau: inst.events_at(
                    trial(state, F, tau)[0]) > n0, 1e-9 * h)
                for sub in (lo, hi - lo):
                    if sub > 0.0:
                        state, o = advance(state, o["F"], sub)
                        record(state, o)
                dt = (n + 1) * h - state[0]
                F = o["F"]
                if dt <= 0.0:
                    continue
            state, o = advance(state, F, dt)
            record(state, o)
    cols = dict(zip(("t", "z_s", "x", "v", "F", "a", "k_contact", "in_contact", "events",
                     "W_ext", "E_released"), map(np.array, zip(*rows))))
    summary = _analyse(cols, mat, ks, c, m, h, T_n, T_d, zdot, qs, cp)
    summary.update(fmu=str(fmu_path),
                   **material_summary(mat, "omega", "sigma", "R", "mu", "W", "P_s"),
                   amplitude=amp, z_min=z_lo, z_max=z_hi, steps=n_steps, cycles=cycles)
    return finish_run(summary, _write(out, cols, summary, mat, show), elapsed, verbose,
                      print_summary)


def _analyse(cols, mat, ks, c, m, h, T_n, T_d, zdot, qs, cp) -> dict[str, Any]:
    t, z, x, v, F = (cols[k] for k in ("t", "z_s", "x", "v", "F"))
    inc, ev = cols["in_contact"].astype(bool), cols["events"].astype(int)
    snap_ins, snap_outs = [], []     # in time order
    for i in np.nonzero(np.diff(ev) > 0)[0] + 1:
        item = {"t": float(t[i]), "z_s": float(z[i]), "x": float(x[i]), "v": float(v[i]),
                "F_before": float(F[i - 1]), "F_after": float(F[i])}
        (snap_ins if inc[i] else snap_outs).append(item)
    spring = ks * (z - x)
    zd = zdot(t)

    def trap(y):
        return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))

    W_support = trap(spring * zd)
    D = trap(c * v * v)
    dKE = 0.5 * m * (v[-1] ** 2 - v[0] ** 2)
    dU = 0.5 * ks * ((z[-1] - x[-1]) ** 2 - (z[0] - x[0]) ** 2)
    W_ext = float(cols["W_ext"][-1] - cols["W_ext"][0])
    residual = W_support - (dKE + dU + D + W_ext)
    k_max = float(np.max(np.maximum(cols["k_contact"], 0.0)))
    finite = all(np.all(np.isfinite(cols[k])) for k in ("x", "v", "F", "a", "W_ext",
                                                       "E_released"))
    return {
        "demo": NAME, "mass": m, "k_spring": ks, "damping": c, "step": h,
        "natural_period": T_n, "drive_period": T_d,
        "max_h_omega": h * math.sqrt((ks + k_max) / m),
        "snap_ins": snap_ins, "snap_outs": snap_outs,
        "quasi_static_pull_off_z": float(qs["pull_off"]),
        "quasi_static_pull_off_force": float(qs["pull_off_force"]),
        "displacement_control_pull_off_depth": cp.delta_c * mat.delta_s,
        "max_support_speed": float(np.max(np.abs(zd))),
        "most_tensile_force": float(np.min(F)), "max_force": float(np.max(F)),
        "E_released": float(cols["E_released"][-1]), "W_ext": W_ext,
        "W_support": W_support, "D_dashpot": D, "dKE": dKE, "dU_spring": dU,
        "energy_residual": residual,
        "energy_residual_relative": abs(residual) / max(abs(W_ext) + D, 1e-300),
        "finite": bool(finite),
    }


def print_summary(s: dict[str, Any]) -> None:
    print(f"dynamic co-simulation: m = {s['mass']:.4g} kg, "
          f"k_s = {format_si(s['k_spring'], 'N/m')}, c = {s['damping']:.3g} N·s/m, "
          f"T_n = {format_si(s['natural_period'], 's')}, h = {format_si(s['step'], 's')} "
          f"(max h·ω = {s['max_h_omega']:.3f}), ω = {s['omega']:g}, {s['steps']} steps")
    events = sorted([("snap-in", e) for e in s["snap_ins"]]
                    + [("snap-out", e) for e in s["snap_outs"]], key=lambda ke: ke[1]["t"])
    rows = [[kind, format_si(e["t"], "s"), format_si(e["z_s"], "m"), format_si(e["x"], "m"),
             format_si(e["F_before"], "N"), format_si(e["F_after"], "N")]
            for kind, e in events]
    print_table("  events (F before → after the step):",
                ["event", "t", "support z_s", "sphere x = δ", "F before", "F after"], rows)
    print("  quasi-static (compliant law) pull-off at z = "
          f"{format_si(s['quasi_static_pull_off_z'], 'm')} with F = "
          f"{format_si(s['quasi_static_pull_off_force'], 'N')}; the dynamic snap-out happens "
          f"at δ_c = {format_si(s['displacement_control_pull_off_depth'], 'm')}")
    print(f"  energies: W_support = {format_si(s['W_support'], 'J')}, W_ext (FMU) = "
          f"{format_si(s['W_ext'], 'J')}, E_released (FMU) = {format_si(s['E_released'], 'J')}, "
          f"dashpot = {format_si(s['D_dashpot'], 'J')}, balance residual = "
          f"{s['energy_residual_relative']:.2e} of W_ext + dashpot")
    print(f"  ({s['seconds']:.1f} s)")


def _write(out: Path, cols, s, mat: Material, show: bool) -> list[Path]:
    spring = s["k_spring"] * (cols["z_s"] - cols["x"])
    files = [write_csv(out / f"{NAME}.csv", {
        "t [s]": cols["t"], "z_s [m]": cols["z_s"], "x [m]": cols["x"], "v [m/s]": cols["v"],
        "F [N]": cols["F"], "spring_force [N]": spring, "a [m]": cols["a"],
        "k_contact [N/m]": cols["k_contact"], "in_contact [1]": cols["in_contact"],
        "events [1]": cols["events"], "W_ext [J]": cols["W_ext"],
        "E_released [J]": cols["E_released"]}, comments=[
        "mass-spring-damper (master, velocity Verlet) + ContactFMU.fmu in displacement control",
        f"m = {s['mass']} kg, k_s = {s['k_spring']} N/m, c = {s['damping']} N s/m, "
        f"h = {s['step']} s; R = {mat.R} m, mu = {mat.mu} Pa, sigma = {mat.sigma} N/m, "
        f"W = {mat.W} J/m^2",
        "m x'' = k_s (z_s - x) - c x' - F  (F > 0 pushes the sphere into the substrate)"])]
    keys = ("mass", "k_spring", "damping", "step", "natural_period", "W_support", "W_ext",
            "E_released", "D_dashpot", "energy_residual", "quasi_static_pull_off_z")
    units = ("kg", "N/m", "N s/m", "s", "s", "J", "J", "J", "J", "J", "m")
    summ = {f"{k} [{u}]": [s[k]] for k, u in zip(keys, units)}
    summ["snap_ins [1]"] = [len(s["snap_ins"])]
    summ["snap_outs [1]"] = [len(s["snap_outs"])]
    summ["first_snap_out_z_s [m]"] = [s["snap_outs"][0]["z_s"] if s["snap_outs"] else math.nan]
    files.append(write_csv(out / f"{NAME}_summary.csv", summ))

    t = cols["t"]
    st, ut = si_unit(t, "s")
    sx, ux = si_unit(np.r_[cols["z_s"], cols["x"]], "m")
    sF, uF = si_unit(np.r_[cols["F"], spring], "N")
    fig, (ax, bx) = new_figure(show, 2, 1, figsize=(9, 6.5), sharex=True)
    ax.plot(t / st, cols["z_s"] / sx, color="0.5", lw=1, label="support z_s(t)")
    ax.plot(t / st, cols["x"] / sx, color="C0", lw=1.2, label="sphere x(t) = δ")
    ax.axhline(0.0, color="k", lw=0.5)
    bx.plot(t / st, cols["F"] / sF, color="C3", lw=1.2, label="contact load F (FMU)")
    bx.plot(t / st, spring / sF, color="C2", lw=0.8, alpha=0.8, label="spring force k_s(z_s − x)")
    for kind, items, mk in (("snap-in", s["snap_ins"], "^"), ("snap-out", s["snap_outs"], "v")):
        for j, e in enumerate(items):
            ax.plot([e["t"] / st], [e["x"] / sx], mk, color="k", label=kind if j == 0 else None)
            bx.axvline(e["t"] / st, color="k", ls=":", lw=0.8)
    label_axes(ax, ylabel=f"position [{ux}] (> 0 into the substrate)",
               title=f"Mass–spring–damper + contact FMU: snap-in and snap-out "
                     f"(ω = {s['omega']:g})", legend=True)
    label_axes(bx, f"time t [{ut}]", f"force [{uF}]", legend=True)
    files.append(finish_figure(fig, out / f"{NAME}_time.png", show))

    fig, ax = new_figure(show)
    a_c = theory.critical_points(mat.omega).a_c
    ah = np.linspace(a_c, 1.05 * float(np.max(cols["a"])) / mat.a_s, 400)
    br = theory.branch(ah, mat.omega)
    ax.plot(br.delta * mat.delta_s / sx, br.P * mat.P_s / sF, color="0.6", lw=3, alpha=0.6,
            label="static branch (displacement-stable part)")
    inc = cols["in_contact"].astype(bool)
    ax.plot(cols["x"][inc] / sx, cols["F"][inc] / sF, ".", ms=2, color="C3",
            label="co-simulation, in contact")
    ax.plot(cols["x"] / sx, spring / sF, color="C2", lw=0.6, alpha=0.7,
            label="spring force k_s(z_s − x)")
    ax.axhline(0.0, color="k", lw=0.5)
    label_axes(ax, f"sphere position x = δ [{ux}]", f"force [{uF}]",
               "Contact load along the dynamic path vs the static branch", True)
    files.append(finish_figure(fig, out / f"{NAME}_F_delta.png", show))
    return files


main = demo_main(run, NAME, __doc__)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

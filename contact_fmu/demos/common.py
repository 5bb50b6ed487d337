"""Shared machinery of the demos: material presets, the fmpy FMU loop, CSV and PNG writing.

Units are SI everywhere (R [m], μ [Pa], σ [N/m], W [J/m²], forces [N], lengths [m], energies
[J]); normalized quantities follow Hui et al. (2015), (27), (29a), (33):
â = a/a_s, P̂ = P/P_s with P_s = 3πRW/2, δ̂ = δ/δ_s with δ_s = a_s²/(3R).

The FMU is driven by a hand-written :class:`fmpy.fmi2.FMU2Slave` loop (about three times
cheaper per step than ``simulate_fmu``).  Its outputs are direct feedthrough: ``getReal``
right after ``setReal`` returns the response to the new input *without* committing it, and
``doStep`` commits.  :meth:`FMUInstance.run_path` uses this to locate every jump-in and
pull-off by bisection on the input — no FMU-state rollback is needed — and commits the last
stable input before the jump, so the recorded curves end exactly at the instability.

Only relative imports of the package (the FMU build copies the package; see DESIGN.md), and
fmpy / matplotlib are imported where they are used.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from .. import theory

__all__ = [
    "Material", "DEFAULT_MATERIAL", "material_for_omega", "ensure_fmu", "ensure_native_fmu",
    "check_native_fmu", "FMUSession",
    "FMUInstance", "Trace", "REAL_OUTPUTS", "write_csv", "trace_columns", "new_figure",
    "finish_figure", "plot_with_jumps", "JUMP_GID", "stable_radius_at_load", "stable_depth_at_load",
    "segment_loop_area", "cycle_energies", "event_rows", "script_main",
    "si_unit", "format_si", "print_table", "demo_argument_parser", "timed",
    "label_axes", "material_summary", "cycle_rows", "finish_run", "demo_main", "start_run",
    "run_cases",
]

#: Real outputs of the FMU read after every step, in CSV column order.
REAL_OUTPUTS = ("F", "a", "depth", "k_contact", "W_ext", "E_released", "omega")
_BOOL_OUTPUTS = ("in_contact", "small_strain_ok")
#: Input variable of each control mode (the FMU's interface contract).
CONTROL_INPUT = {"displacement": "delta", "load": "F_applied", "compliant": "z"}


# ----------------------------------------------------------------------------------------
# Materials
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Material:
    """Sphere and substrate parameters (SI), named as the FMU parameters.

    R [m] sphere radius, mu [Pa] shear modulus, nu [1] Poisson ratio, sigma [N/m] substrate
    surface tension, W [J/m²] work of adhesion.
    """

    R: float = 1.0e-4
    mu: float = 1.0e3
    nu: float = 0.5
    sigma: float = 0.02
    W: float = 1.0e-4

    @property
    def mu_eff(self) -> float:
        """μ/(2(1 − ν)) [Pa] (paper section 5)."""
        return self.mu / (2.0 * (1.0 - self.nu))

    @property
    def omega(self) -> float:
        """ω (29a) [1]."""
        return theory.omega_from_si(self.R, self.mu_eff, self.sigma, self.W)

    @property
    def a_s(self) -> float:
        """JKR pull-off radius a_s (10a) [m]."""
        return theory.length_scale(self.R, self.mu_eff, self.W)

    @property
    def P_s(self) -> float:
        """|JKR pull-off load| 3πRW/2 (10b) [N]."""
        return theory.load_scale(self.R, self.W)

    @property
    def delta_s(self) -> float:
        """Depth scale a_s²/(3R) of (33) [m]."""
        return theory.depth_scale(self.R, self.mu_eff, self.W)

    @property
    def E_s(self) -> float:
        """Energy scale P_s δ_s [J]."""
        return self.P_s * self.delta_s

    def fmu_parameters(self) -> dict[str, float]:
        """The FMU parameter values {R, mu, nu, sigma, W}."""
        return {"R": self.R, "mu": self.mu, "nu": self.nu, "sigma": self.sigma, "W": self.W}


#: A soft gel (μ = 1 kPa) and a 100 µm sphere with weak adhesion, W/(μR) = 10⁻³: the FMU's
#: default parameters.  a_s ≈ 9.6 µm, P_s ≈ 47 nN, δ_s ≈ 0.31 µm.
DEFAULT_MATERIAL = Material()


def material_for_omega(omega: float, base: Material = DEFAULT_MATERIAL) -> Material:
    """``base`` with the surface tension σ [N/m] that gives ω (29a) [1] (R, μ, ν, W kept).

    ω is linear in σ, so σ = ω / ω(σ = 1 N/m).
    """
    if not (math.isfinite(omega) and omega >= 0.0):
        raise ValueError(f"omega must be finite and >= 0 (got {omega!r})")
    per_unit = theory.omega_from_si(base.R, base.mu_eff, 1.0, base.W)
    return Material(R=base.R, mu=base.mu, nu=base.nu, sigma=omega / per_unit, W=base.W)


def stable_radius_at_load(P_hat: float, omega: float) -> float:
    """â [1] on the load-stable branch of (28a) where P̂ = ``P_hat`` [1] (P_hat ≥ 0)."""
    from scipy.optimize import brentq

    if not P_hat >= 0.0:
        raise ValueError(f"P_hat must be >= 0 (got {P_hat!r})")
    a0 = theory.zero_load_radius(omega)
    if P_hat == 0.0:
        return float(a0)
    hi = a0
    while theory.load(hi, omega) < P_hat:
        hi *= 1.5
    return float(brentq(lambda x: theory.load(x, omega) - P_hat, a0, hi, xtol=1e-14))


def stable_depth_at_load(P_hat: float, omega: float) -> float:
    """δ̂ (33) [1] on the stable branch where P̂ (28a) = ``P_hat`` [1] (P_hat ≥ 0)."""
    return float(theory.depth(stable_radius_at_load(P_hat, omega), omega))


# ----------------------------------------------------------------------------------------
# The FMU
# ----------------------------------------------------------------------------------------
def ensure_fmu(out_dir: str | os.PathLike, fmu: str | os.PathLike | None = None,
               verbose: bool = True) -> Path:
    """Path of the FMU to drive: ``fmu`` if given, else build ``out_dir/ContactFMU.fmu``.

    The build (``contact-fmu build``) needs pythonfmu and matplotlib (the icon); it takes
    0.6 s here, plus about a second for the first import of matplotlib in a process.
    """
    if fmu is not None:
        from ..fmu.check import check_contact_fmu

        return check_contact_fmu(fmu)   # a one-line error for a file that is not one
    from ..fmu.build import build_fmu

    t0 = time.perf_counter()
    path = build_fmu(Path(out_dir) / "ContactFMU.fmu")
    if verbose:
        print(f"built {path} in {time.perf_counter() - t0:.1f} s")
    return path


def check_native_fmu(path: str | os.PathLike, *, option: str = "--fmu") -> Path:
    """:func:`contact_fmu.fmu.check.check_contact_fmu`, and the FMU must also have Model
    Exchange (the native FMU has it; the pythonfmu FMU is Co-Simulation only); else a
    one-line ValueError."""
    from fmpy import read_model_description

    from ..fmu.check import check_contact_fmu

    p = check_contact_fmu(path, option=option)
    if read_model_description(str(p), validate=False).modelExchange is None:
        raise ValueError(f"{option} {p}: not the native FMU (it has no Model Exchange "
                         "interface; build one with contact-fmu build --native)")
    return p


def ensure_native_fmu(out_dir: str | os.PathLike, fmu: str | os.PathLike | None = None,
                      verbose: bool = True) -> Path:
    """Path of the native FMU to drive: ``fmu`` if given (checked by
    :func:`check_native_fmu`), else build ``out_dir/ContactFMUNative.fmu`` with the system C
    compiler (:func:`contact_fmu.native.fmu_build.build_native_fmu`; about 4 s here).

    Raises :class:`contact_fmu.native.build.NoCompilerError` (one line: what to install)
    where there is no C compiler.
    """
    if fmu is not None:
        return check_native_fmu(fmu)
    from ..native.fmu_build import DEFAULT_NAME, build_native_fmu

    t0 = time.perf_counter()
    path = build_native_fmu(Path(out_dir) / f"{DEFAULT_NAME}.fmu")
    if verbose:
        print(f"built {path} in {time.perf_counter() - t0:.1f} s (native)")
    return path


class FMUSession:
    """One extraction of the FMU from which any number of instances are made.

    Use as a context manager; instances left open are freed and the extraction folder is
    removed on exit.
    """

    def __init__(self, fmu_path: str | os.PathLike):
        from fmpy import extract, read_model_description

        self.path = Path(fmu_path)
        self.md = read_model_description(str(self.path))
        self.unzipdir = extract(str(self.path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self._instances: list[FMUInstance] = []

    def instance(self, material: Material, control: str = "displacement",
                 k_support: float | None = None, name: str | None = None,
                 **extra: Any) -> "FMUInstance":
        """A new initialized instance with the given parameters (SI)."""
        params: dict[str, Any] = dict(material.fmu_parameters(), control=control, **extra)
        if control == "compliant":
            if k_support is None:
                raise ValueError("k_support is required for control='compliant'")
            params["k_support"] = float(k_support)
        inst = FMUInstance(self, name or f"demo{len(self._instances)}", params)
        self._instances.append(inst)
        return inst

    def close(self) -> None:
        for inst in self._instances:
            inst.close()
        self._instances.clear()
        shutil.rmtree(self.unzipdir, ignore_errors=True)

    def __enter__(self) -> "FMUSession":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Trace:
    """Committed samples of one run: input, outputs, event flags, time."""

    def __init__(self, input_name: str):
        self.input_name = input_name
        self.rows: list[dict[str, Any]] = []

    def append(self, row: dict[str, Any]) -> None:
        self.rows.append(row)

    def column(self, name: str) -> np.ndarray:
        return np.array([r[name] for r in self.rows])

    def __len__(self) -> int:
        return len(self.rows)


class FMUInstance:
    """A hand-written fmpy FMU2Slave loop around one FMU instance.

    ``peek(x)`` sets the input and reads the outputs without committing (direct
    feedthrough); ``step(x)`` sets the input, commits it with ``doStep`` and reads.
    """

    def __init__(self, session: FMUSession, name: str, params: Mapping[str, Any],
                 step_size: float = 1e-3):
        from fmpy.fmi2 import FMU2Slave

        self.session = session
        self.control = str(params.get("control", "displacement"))
        if self.control not in CONTROL_INPUT:
            raise ValueError(f"control must be one of {sorted(CONTROL_INPUT)} "
                             f"(got {self.control!r})")
        self.input_name = CONTROL_INPUT[self.control]
        vr = session.vr
        self._vx = [vr[self.input_name]]
        self._vreal = [vr[n] for n in REAL_OUTPUTS]
        self._vbool = [vr[n] for n in _BOOL_OUTPUTS]
        self._vev = [vr["events"]]
        self.h = step_size
        self.t = 0.0
        self.committed_events = 0
        self.fmu = FMU2Slave(guid=session.md.guid, unzipDirectory=session.unzipdir,
                             modelIdentifier=session.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate()
        self._open = True
        f = self.fmu
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        for key, value in params.items():
            ref = [vr[key]]
            if isinstance(value, bool):
                f.setBoolean(ref, [value])
            elif isinstance(value, str):
                f.setString(ref, [value])
            else:
                f.setReal(ref, [float(value)])
        f.exitInitializationMode()

    # --- primitive calls ---------------------------------------------------------------
    def read(self) -> dict[str, Any]:
        """All outputs for the input currently set."""
        f = self.fmu
        row = dict(zip(REAL_OUTPUTS, f.getReal(self._vreal)))
        row.update(zip(_BOOL_OUTPUTS, (bool(b) for b in f.getBoolean(self._vbool))))
        row["events"] = int(f.getInteger(self._vev)[0])
        return row

    def events_at(self, x: float) -> int:
        """Event count the FMU would report at input x (not committed)."""
        self.fmu.setReal(self._vx, [float(x)])
        return int(self.fmu.getInteger(self._vev)[0])

    def peek(self, x: float) -> dict[str, Any]:
        """Outputs at input x without committing it."""
        self.fmu.setReal(self._vx, [float(x)])
        return self.read()

    def step(self, x: float, h: float | None = None) -> dict[str, Any]:
        """Commit input x with one ``doStep`` of size h [s] and return the outputs."""
        h = self.h if h is None else h
        self.fmu.setReal(self._vx, [float(x)])
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h
        row = self.read()
        self.committed_events = row["events"]
        return row

    # --- driving a path with event location -----------------------------------------------
    def bisect(self, x_ok: float, x_bad: float, is_bad: Callable[[float], bool],
               tol: float) -> tuple[float, float]:
        """Bracket (x_ok, x_bad), |x_bad − x_ok| ≤ tol, of where ``is_bad(x)`` turns true
        between x_ok and x_bad.  Uses uncommitted reads only (direct feedthrough from the
        committed state)."""
        for _ in range(200):
            if abs(x_bad - x_ok) <= tol:
                break
            mid = 0.5 * (x_ok + x_bad)
            if is_bad(mid):
                x_bad = mid
            else:
                x_ok = mid
        return x_ok, x_bad

    def run_path(self, xs: Iterable[float], trace: Trace | None = None,
                 locate_tol: float | None = None, watch: str | None = None) -> Trace:
        """Commit the inputs ``xs`` in order, recording one row per committed input.

        With ``locate_tol`` (same unit as the input), a step that would trigger a jump-in
        or pull-off is first bisected to the last input before the event, and a step across
        which the output ``watch`` (e.g. ``"k_contact"``) changes sign on the same branch is
        bisected likewise; the two inputs bracketing the event (or the change) are committed
        and recorded before x (``located = True``), so that curves end and restart at it.
        Each row has the input ``x``, time ``t``, the outputs and ``new_events`` (this
        step's event count).
        """
        trace = trace or Trace(self.input_name)
        prev = trace.rows[-1] if trace.rows else None

        def record(x: float, located: bool) -> dict[str, Any]:
            n_before = self.committed_events
            row = self.step(x)
            row.update(x=float(x), t=self.t, new_events=row["events"] - n_before,
                       located=located)
            trace.append(row)
            return row

        def sign_changed(a: dict, b: dict) -> bool:
            return (a["in_contact"] and b["in_contact"]
                    and np.sign(a[watch]) * np.sign(b[watch]) < 0)

        for x in xs:
            x = float(x)
            if locate_tol is not None and prev is not None:
                n0 = self.committed_events
                brackets = []
                x_end = x           # the branch, as far as this step stays on it
                if self.events_at(x) > n0:
                    event = self.bisect(prev["x"], x, lambda v: self.events_at(v) > n0,
                                        locate_tol)
                    x_end = event[0]
                    brackets.append(event)
                if watch is not None and sign_changed(prev, self.peek(x_end)):
                    p0 = prev
                    brackets.insert(0, self.bisect(prev["x"], x_end,
                                                   lambda v: sign_changed(p0, self.peek(v)),
                                                   locate_tol))
                done = {prev["x"], x}
                for xl in (v for b in brackets for v in b):
                    if xl not in done:
                        record(xl, True)
                        done.add(xl)
            prev = record(x, False)
        return trace

    def close(self) -> None:
        if self._open:
            self._open = False
            try:
                self.fmu.terminate()
            finally:
                self.fmu.freeInstance()


# ----------------------------------------------------------------------------------------
# Analysis helpers
# ----------------------------------------------------------------------------------------
def segment_loop_area(x: np.ndarray, F: np.ndarray, events: np.ndarray) -> float:
    """∫F dx by the trapezoid rule over consecutive samples with no event between them.

    Independent of the FMU's own ``W_ext``: across a jump the force changes at fixed input
    and does no work in displacement control, so jump steps are left out.
    """
    same = np.diff(events) == 0
    return float(np.sum((0.5 * (F[1:] + F[:-1]) * np.diff(x))[same]))


def cycle_energies(trace: Trace, depth: np.ndarray, force: np.ndarray) -> list[dict]:
    """Per closed cycle of the input (cycles end at its lower turning points and at the
    end): increments of ``E_released`` and ``W_ext`` [J] and the trapezoid area of the
    samples, ∮F d(depth) [J] (:func:`segment_loop_area`)."""
    x, ev = trace.column("x"), trace.column("events")
    E, W = trace.column("E_released"), trace.column("W_ext")
    ends = [i for i in range(1, len(x) - 1) if x[i] < x[i - 1] and x[i] <= x[i + 1]]
    out, start = [], 0
    for end in ends + [len(x) - 1]:
        sl = slice(start, end + 1)
        out.append({"E_released": float(E[end] - E[start]), "W_ext": float(W[end] - W[start]),
                    "loop_area_samples": segment_loop_area(depth[sl], force[sl], ev[sl])})
        start = end
    return out


def event_rows(trace: Trace) -> list[tuple[int, str]]:
    """[(row index, "jump_in" | "pull_off")] for every event recorded in the trace."""
    out = []
    for i, r in enumerate(trace.rows):
        if r["new_events"]:
            out.append((i, "jump_in" if r["in_contact"] else "pull_off"))
    return out


_INPUT_UNIT = {"delta": "m", "F_applied": "N", "z": "m"}


def trace_columns(runs: Sequence[tuple[Mapping[str, Any], Trace]],
                  normalized: bool = True) -> dict[str, list]:
    """CSV columns of several traces: the run labels (e.g. ``{"omega [1]": 1.0}``), time,
    input, every FMU output, event bookkeeping and (``normalized``) â, P̂, δ̂ of (27), (33)
    in the scales of each run's material, given as the labels' ``"material"`` entry."""
    cols: dict[str, list] = {}

    def put(key, value):
        cols.setdefault(key, []).append(value)

    for labels, tr in runs:
        mat = labels.get("material")
        for r in tr.rows:
            for k, v in labels.items():
                if k != "material":
                    put(k, v)
            put("t [s]", r["t"])
            put(f"{tr.input_name} [{_INPUT_UNIT[tr.input_name]}]", r["x"])
            for k, unit in (("F", "N"), ("a", "m"), ("depth", "m"), ("k_contact", "N/m"),
                            ("W_ext", "J"), ("E_released", "J")):
                put(f"{k} [{unit}]", r[k])
            for k in ("in_contact", "small_strain_ok", "events", "new_events", "located"):
                put(f"{k} [1]", r[k])
            if normalized and mat is not None:
                put("a_hat [1]", r["a"] / mat.a_s)
                put("P_hat [1]", r["F"] / mat.P_s)
                put("delta_hat [1]", r["depth"] / mat.delta_s)
    return cols


# ----------------------------------------------------------------------------------------
# Output: CSV, figures, printing
# ----------------------------------------------------------------------------------------
def write_csv(path: str | os.PathLike, columns: Mapping[str, Sequence[Any]],
              comments: Iterable[str] = ()) -> Path:
    """Write equal-length ``columns`` as CSV (header line first; ``comments`` as # lines).

    Column names carry their unit in brackets, e.g. ``F [N]``.  Written to a temporary
    name, then renamed.
    """
    path = Path(path)
    names = list(columns)
    n = {len(columns[k]) for k in names}
    if len(n) > 1:
        lengths = {k: len(columns[k]) for k in names}
        raise ValueError(f"columns must have equal lengths (got {lengths})")
    tmp = path.with_name(path.name + ".partial")
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        for line in comments:
            fh.write(f"# {line}\n")
        w = csv.writer(fh)
        w.writerow(names)
        for row in zip(*(columns[k] for k in names)):
            w.writerow([_fmt(v) for v in row])
    os.replace(tmp, path)
    return path


def _fmt(v: Any) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "1" if v else "0"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)


def new_figure(show: bool, nrows: int = 1, ncols: int = 1, figsize=(6.4, 4.8), **kw):
    """(figure, axes): pyplot when ``show``, else an Agg figure not managed by pyplot."""
    if show:
        import matplotlib.pyplot as plt

        return plt.subplots(nrows, ncols, figsize=figsize, **kw)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, **kw)
    return fig, axes


def finish_figure(fig, path: str | os.PathLike, show: bool) -> Path:
    """Save the figure as PNG (tight layout, 120 dpi) and show it if asked."""
    path = Path(path)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    if show:
        import matplotlib.pyplot as plt

        plt.show()
        plt.close(fig)
    return path


def label_axes(ax, xlabel: str | None = None, ylabel: str | None = None,
               title: str | None = None, legend: bool = False) -> None:
    """Set the given axis labels and title of a demo axes; ``legend`` adds the legend in the
    demos' common small font (fontsize 8), with an entry explaining the jump arrows when
    :func:`plot_with_jumps` drew any on these axes."""
    if xlabel is not None:
        ax.set_xlabel(xlabel)
    if ylabel is not None:
        ax.set_ylabel(ylabel)
    if title is not None:
        ax.set_title(title)
    if legend:
        handles, labels = ax.get_legend_handles_labels()
        if any(a.get_gid() == JUMP_GID for a in ax.get_children()):
            handles.append(_JumpKey())
            labels.append("dashed arrow: jump")
        ax.legend(handles, labels, fontsize=8, handler_map={_JumpKey: _JumpKeyHandler()})


class _JumpKey:
    """Legend proxy of the jump arrows of :func:`plot_with_jumps`."""


class _JumpKeyHandler:
    """Draws :class:`_JumpKey` as a grey dashed arrow (matplotlib legend handler protocol)."""

    def legend_artist(self, legend, orig_handle, fontsize, handlebox):
        from matplotlib.lines import Line2D
        from matplotlib.patches import FancyArrowPatch

        x0, y0 = handlebox.xdescent, handlebox.ydescent
        w, h = handlebox.width, handlebox.height
        ym = y0 + 0.5 * h
        line = Line2D([x0, x0 + w], [ym, ym], color="0.35", lw=1.2, ls=(0, (_DASH, _DASH)),
                      transform=handlebox.get_transform())
        head = FancyArrowPatch((x0, ym), (x0 + w, ym), arrowstyle="-|>", mutation_scale=12,
                               color="0.35", lw=0.0, shrinkA=0.0, shrinkB=0.0,
                               transform=handlebox.get_transform())
        handlebox.add_artist(line)
        handlebox.add_artist(head)
        return line


#: gid of the artists :func:`plot_with_jumps` draws for jumps (read by :func:`label_axes`).
JUMP_GID = "contact_fmu-jump"
#: Length [points] of one dash of a jump arrow; ``cases`` curves interleave their dashes.
_DASH = 3.5


def plot_with_jumps(ax, x, y, new_events, *, case: int = 0, cases: int = 1, **kw):
    """Plot y(x) solid along continuous segments and each jump as a dashed arrow.

    Rows with ``new_events`` > 0 start a new segment; the jump is the arrow from the row
    before (the last state on the old branch) to that row, in the curve's colour.  Jumps of
    several cases often share a line (every jump-in of displacement control lies on δ = 0):
    case number ``case`` of ``cases`` draws its dashes at its own phase of a common pattern,
    so overlapping arrows interleave their colours instead of hiding each other, and each
    arrow head marks where that case lands.  :func:`label_axes` adds the legend entry.
    Returns the first line (for its colour).
    """
    from matplotlib.patches import FancyArrowPatch

    x, y = np.asarray(x, float), np.asarray(y, float)
    cut = [0] + [i for i in range(1, len(x)) if new_events[i]] + [len(x)]
    first = None
    n = max(int(cases), 1)
    off = _DASH * (n - 1) if n > 1 else _DASH
    dashes = ((int(case) % n) * _DASH, (_DASH, off))
    for i0, i1 in zip(cut[:-1], cut[1:]):
        if first is None:
            first, = ax.plot(x[i0:i1], y[i0:i1], **kw)
            kw = {k: v for k, v in kw.items() if k != "label"}
            kw["color"] = first.get_color()
        else:
            ax.plot(x[i0:i1], y[i0:i1], **kw)
        if i1 < len(x) and (x[i1 - 1], y[i1 - 1]) != (x[i1], y[i1]):   # the jump itself
            color = first.get_color()
            start, end = (x[i1 - 1], y[i1 - 1]), (x[i1], y[i1])
            # shaft: a dashed line (a dashed FancyArrowPatch would dash its head too) ...
            ax.plot([start[0], end[0]], [start[1], end[1]], color=color, lw=1.2,
                    ls=dashes, gid=JUMP_GID)
            # ... and a solid head at the landing point (an artist, not a patch: it must not
            # change the data limits)
            ax.add_artist(FancyArrowPatch(start, end, arrowstyle="-|>", mutation_scale=12,
                                          color=color, lw=0.0, shrinkA=0.0, shrinkB=0.0,
                                          gid=JUMP_GID, zorder=3))
    return first


_PREFIXES = ((1e-15, "f"), (1e-12, "p"), (1e-9, "n"), (1e-6, "µ"), (1e-3, "m"), (1.0, ""))


def si_unit(values, unit: str) -> tuple[float, str]:
    """(scale, label) so that ``values/scale`` is of order 1–1000 in ``label`` (e.g. nN)."""
    m = float(np.nanmax(np.abs(np.asarray(values, float)))) if np.size(values) else 0.0
    scale, prefix = 1.0, ""
    if m > 0.0 and math.isfinite(m):
        for s, p in _PREFIXES:
            if m < 1000.0 * s:
                scale, prefix = s, p
                break
    return scale, prefix + unit


def format_si(value: float, unit: str, digits: int = 4) -> str:
    """``value`` [unit] with an SI prefix, e.g. format_si(4.7e-8, "N") -> '47.12 nN'."""
    if not math.isfinite(value) or value == 0.0:
        return f"{value:g} {unit}"
    scale, label = si_unit([value], unit)
    return f"{value / scale:.{digits}g} {label}"


def print_table(title: str, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    """Print an aligned text table (cells already formatted as strings)."""
    cells = [list(map(str, header))] + [[str(c) for c in r] for r in rows]
    width = [max(len(r[j]) for r in cells) for j in range(len(header))]
    print(title)
    for k, r in enumerate(cells):
        print("  " + "  ".join(c.rjust(w) for c, w in zip(r, width)))
        if k == 0:
            print("  " + "  ".join("-" * w for w in width))


def timed() -> Callable[[], float]:
    """Start a wall-clock timer; the returned callable gives the elapsed seconds."""
    t0 = time.perf_counter()
    return lambda: time.perf_counter() - t0


def material_summary(material: Material, *fields: str) -> dict[str, Any]:
    """The named attributes of ``material`` (SI units, as :class:`Material` holds them), for a
    demo's summary dict."""
    return {f: getattr(material, f) for f in fields}


def cycle_rows(summary: Mapping[str, Any],
               row: Callable[[Mapping[str, Any], Mapping[str, Any]], list]) -> list[list]:
    """Table rows of a multi-run demo summary: ``row(run, first_cycle)`` for each run."""
    return [row(r, r["cycles"][0]) for r in summary["runs"]]


def start_run(out_dir: str | os.PathLike, fmu: str | os.PathLike | None,
              verbose: bool) -> tuple[Callable[[], float], Path, Path]:
    """Common start of an FMU demo: a wall-clock timer (:func:`timed`), the output folder
    (created) and the FMU to drive (:func:`ensure_fmu`)."""
    elapsed = timed()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return elapsed, out, ensure_fmu(out, fmu, verbose)


def run_cases(fmu_path: str | os.PathLike, control: str,
              cases: Iterable[tuple[Material, np.ndarray, Mapping[str, Any]]],
              analyse: Callable[[Trace, Material], dict]) -> tuple[list[dict], list]:
    """Drive one fresh FMU instance per ``(material, input path, run_path options)`` case in
    ``control`` mode; return the ``analyse(trace, material)`` results and the
    ``(material, trace)`` pairs, in case order."""
    runs, traces = [], []
    with FMUSession(fmu_path) as session:
        for mat, xs, kw in cases:
            inst = session.instance(mat, control=control)
            trace = inst.run_path(xs, **kw)
            inst.close()
            runs.append(analyse(trace, mat))
            traces.append((mat, trace))
    return runs, traces


def finish_run(summary: dict[str, Any], files: Iterable[Path], elapsed: Callable[[], float],
               verbose: bool, printer: Callable[[dict[str, Any]], None]) -> dict[str, Any]:
    """Complete a demo's summary with the files it wrote and its wall time [s] (from
    :func:`timed`), print it with ``printer`` if ``verbose``, and return it."""
    summary["files"] = [str(f) for f in files]
    summary["seconds"] = elapsed()
    if verbose:
        printer(summary)
    return summary


def demo_argument_parser(prog: str, description: str) -> argparse.ArgumentParser:
    """Common command line of the demo scripts: --out, --show, --fmu."""
    p = argparse.ArgumentParser(prog=prog, description=description)
    p.add_argument("--out", default="out", help="output folder (default: %(default)s)")
    p.add_argument("--show", action="store_true", help="show the figures on screen")
    p.add_argument("--fmu", default=None,
                   help="existing ContactFMU.fmu to drive (default: build one into --out)")
    return p


def script_main(run: Callable[..., dict], prog: str, description: str,
                needs_fmu: bool = True, argv: Sequence[str] | None = None) -> int:
    """Entry point shared by the demo modules: parse the common options and run."""
    p = demo_argument_parser(prog, description)
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    kw: dict[str, Any] = {"show": args.show}
    if needs_fmu:
        kw["fmu"] = args.fmu
    run(out, **kw)
    return 0


def demo_main(run: Callable[..., dict], name: str, doc: str | None,
              needs_fmu: bool = True) -> Callable[[Sequence[str] | None], int]:
    """The ``main(argv)`` of demo module ``contact_fmu.demos.<name>``: :func:`script_main`
    with the module's program name and the first line of its docstring as description."""
    def main(argv: Sequence[str] | None = None) -> int:
        return script_main(run, f"python -m contact_fmu.demos.{name}",
                           doc.splitlines()[0] if doc else "", needs_fmu, argv)

    main.__doc__ = f"Command line of ``python -m contact_fmu.demos.{name}``."
    return main

"""Sweep specifications: parse and validate a TOML (or YAML) file, expand it into cases.

A spec names the parameters of the FMU (SI units, as in its model description) and the
approach–retract cycle each case runs::

    [sweep]                     # optional
    name = "fig10"              # default: the file's stem (output folder out/<name>)
    samples = 20                # random draws per grid point (required if any key is sampled)
    seed = 0                    # numpy default_rng seed
    max_cases = 100000          # refuse a spec of more cases (default MAX_CASES)

    [parameters]                # R, mu, sigma, W required; nu = 0.5, control = "displacement",
    R = ...                     # jkr_fast_path = true by default; k_support required if a
    ...                         # case is compliant

    [cycle]                     # approach, retract, steps required
    units = "jkr"               # "jkr": depth and z in δ_s = a_s²/(3R), load in P_s = 3πRW/2
                                # (the JKR pull-off scales); "si": m and N
    start = -2.0                # first input (default: retract)
    approach = 4.0              # turning point of the input (δ, F_applied or z by control)
    retract = -4.0              # last input
    steps = 60                  # points per leg
    dt = 1e-3                   # communication step [s] (the law is quasi-static)

    [output]                    # optional, all true by default
    theory = true               # cross-check columns from the law's theory
    refine = true               # solve jump-in, F = 0 and pull-off between steps
    plots = true

    [fmu]                       # optional
    path = "ContactFMU.fmu"     # relative to the spec; default: build one into the output

Every value in [parameters] and of start/approach/retract/steps is a scalar (fixed), a
list (a grid axis), or a one-key table::

    R       = { logspace = [3e-6, 30e-6, 12] }   # 12 values, geometric spacing, ends included
    mu      = { linspace = [1e3, 5e3, 5] }       # 5 values, linear spacing
    sigma   = [0.0, 0.02]                        # a grid axis (same as { values = [...] })
    W       = { loguniform = [0.01, 0.1] }       # random, log-uniform on [lo, hi]
    nu      = { uniform = [0.3, 0.5] }           # random, uniform on [lo, hi]
    control = { choice = ["load", "displacement"] }   # random pick

The cases are the Cartesian product of the grid axes (in the order of :data:`PARAMETERS`,
then :data:`CYCLE`), each repeated ``[sweep] samples`` times with fresh random draws
(numpy ``default_rng(seed)``, one vectorized draw per sampled key in that same order), so
case ids ``c000000, c000001, …`` and values are deterministic functions of the spec.

Physical validity (μ > 0, …) is *not* checked here: an invalid value becomes a case that
fails in the FMU and is recorded with its error; a work of adhesion beyond Young–Dupré's
W <= 2σ (σ > 0) runs, with a warning in :attr:`SweepSpec.warnings`.  Structure is checked
strictly: unknown sections or keys, wrong types, empty or inverted ranges, non-finite or
overflowing cycle inputs and times, and missing fields raise :class:`SpecError` naming the
key.

A spec that cannot run is refused here too, before anything is allocated, with the memory
it would need: more than ``max_cases`` cases (:data:`MAX_CASES` unless the spec's
``[sweep] max_cases`` or the caller raises it; the grid sizes are multiplied before any
axis is built), more cases than this machine's memory holds whatever the limit, or more
than :data:`MAX_STEPS` steps per leg.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["SpecError", "SweepSpec", "Param", "PARAMETERS", "CYCLE", "CONTROL_MODES",
           "load_spec", "parse_spec", "SPEC_FORMAT", "MAX_CASES", "MAX_STEPS"]

#: Bumped when the meaning of a spec (and so of its hash) changes.
SPEC_FORMAT = "contact_fmu-sweep-spec-1"

CONTROL_MODES = ("displacement", "load", "compliant")
_REQUIRED = object()

#: Default limit on the cases of one sweep (``[sweep] max_cases``, ``--max-cases`` raise it):
#: about 250 MB of memory at :data:`CASE_MEMORY_BYTES` a case.
MAX_CASES = 100_000
#: Cap on ``cycle.steps`` (communication steps per leg): a case at the cap holds ~48 MB of
#: input samples and makes 2·10⁶ FMU steps (about a minute).
MAX_STEPS = 1_000_000
#: Memory a sweep holds per case (measured: its expanded case ~0.6 kB, and its row read back
#: to sort the table and draw the plots ~1.6 kB, plus the resume index).
CASE_MEMORY_BYTES = 2_500
#: Bytes of CSV table per case (measured: ~430 for an ok row with every column).
ROW_BYTES = 430
#: Peak bytes of input samples per step of a leg while a case runs (each leg's np.linspace,
#: their concatenation and its scaled copy: 8 + 8 + 16 + 16).
STEP_MEMORY_BYTES = 48


@dataclass(frozen=True)
class Param:
    """One sweepable quantity: its type, unit, CSV column and default."""

    name: str
    kind: str            # "real" | "int" | "bool" | "control"
    unit: str            # "" for dimensionless or non-numeric
    column: str          # CSV column name (unit in the name)
    default: Any
    description: str


#: FMU parameters, in case-ordering order (names as in the FMU's model description).
PARAMETERS = (
    Param("R", "real", "m", "R_m", _REQUIRED, "sphere radius"),
    Param("mu", "real", "Pa", "mu_Pa", _REQUIRED, "substrate shear modulus"),
    Param("nu", "real", "1", "nu", 0.5, "substrate Poisson ratio"),
    Param("sigma", "real", "N/m", "sigma_N_per_m", _REQUIRED, "substrate surface tension"),
    Param("W", "real", "J/m^2", "W_J_per_m2", _REQUIRED, "work of adhesion"),
    Param("control", "control", "", "control", "displacement",
          "control mode: displacement (input delta), load (F_applied) or compliant (z)"),
    Param("k_support", "real", "N/m", "k_support_N_per_m", None,
          "support stiffness (compliant control; required if it is used)"),
    Param("jkr_fast_path", "bool", "", "jkr_fast_path", True,
          "closed-form JKR law when sigma = 0 (FMU switch)"),
)
#: Sweepable cycle quantities (values in the units chosen by ``cycle.units``).
CYCLE = (
    Param("start", "real", "cycle", "start", None,
          "first input of the approach leg (default: retract)"),
    Param("approach", "real", "cycle", "approach", _REQUIRED,
          "turning point: deepest depth (displacement), largest load (load) or support "
          "displacement z (compliant)"),
    Param("retract", "real", "cycle", "retract", _REQUIRED, "last input of the retract leg"),
    Param("steps", "int", "", "steps", _REQUIRED, "communication steps per leg (>= 2)"),
)
_BY_NAME = {p.name: p for p in PARAMETERS + CYCLE}
#: ``cycle.units``: "jkr" — depths and z in δ_s = a_s²/(3R), loads in P_s = 3πRW/2 (the
#: JKR pull-off scales of (10), (33); need W > 0); "si" — metres and newtons.
CYCLE_UNITS = ("jkr", "si")

_SECTIONS = {
    "sweep": {"name", "samples", "seed", "max_cases"},
    "parameters": {p.name for p in PARAMETERS},
    "cycle": {p.name for p in CYCLE} | {"units", "dt"},
    "output": {"theory", "plots", "refine"},
    "fmu": {"path"},
}
_GRID_FORMS = ("values", "linspace", "logspace")
_RANDOM_FORMS = ("uniform", "loguniform", "choice")


class SpecError(ValueError):
    """The sweep spec is malformed; the message names the offending key."""


@dataclass
class SweepSpec:
    """A validated sweep: grid axes, sampled keys, fixed values and options.

    Attributes
    ----------
    name : str
        Sweep name (default: the spec file's stem).
    axes : dict
        Grid axes, key → list of values (ordered as :data:`PARAMETERS` + :data:`CYCLE`).
    sampled : dict
        Random keys, key → (form, args).
    fixed : dict
        Fixed values, key → value (defaults filled in; None where a key is unused).
    samples, seed : int
        Random draws per grid point, and the generator seed.
    units : str
        Cycle units, "jkr" or "si".
    dt : float
        Communication step size [s] (the law is quasi-static: it only labels time).
    theory, plots, refine : bool
        Output options: law-theory cross-check columns, PNG plots, and refinement of the
        jump-in, zero-load and pull-off points by peeking at the FMU's direct-feedthrough
        outputs between communication points.
    fmu_path : Path or None
        FMU to use (default: build one into the output folder).
    source : Path or None
        The file the spec was read from.
    max_cases : int
        The case limit this spec was checked against (not part of its hash).
    warnings : list of str
        Physically doubtful but runnable choices (a work of adhesion beyond Young–Dupré's
        2σ); ``contact-fmu sweep`` prints them.
    """

    name: str
    axes: dict[str, list]
    sampled: dict[str, tuple[str, list]]
    fixed: dict[str, Any]
    samples: int = 1
    seed: int = 0
    units: str = "jkr"
    dt: float = 1e-3
    theory: bool = True
    plots: bool = True
    refine: bool = True
    fmu_path: Path | None = None
    source: Path | None = None
    max_cases: int = MAX_CASES
    warnings: list[str] = field(default_factory=list, compare=False)
    _cases: list | None = field(default=None, repr=False, compare=False)

    # -------------------------------------------------------------------------------
    def canonical(self) -> dict:
        """The part of the spec that determines the result table (JSON-serializable)."""
        return {
            "format": SPEC_FORMAT,
            "axes": {k: v for k, v in self.axes.items()},
            "sampled": {k: [f, a] for k, (f, a) in self.sampled.items()},
            "fixed": self.fixed,
            "samples": self.samples, "seed": self.seed if self.sampled else None,
            "units": self.units, "dt": self.dt, "theory": self.theory, "refine": self.refine,
        }

    @property
    def sha256(self) -> str:
        """Hash of :meth:`canonical` (guards a resume against a changed spec)."""
        text = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    @property
    def n_cases(self) -> int:
        return math.prod(len(v) for v in self.axes.values()) * self.samples

    def cases(self) -> list[dict[str, Any]]:
        """All cases, in id order: dicts with ``case_id`` and every key of PARAMETERS+CYCLE."""
        if self._cases is None:
            self._cases = _expand(self)
        return list(self._cases)


# ----------------------------------------------------------------------------------------
# Reading
# ----------------------------------------------------------------------------------------
def load_spec(path: str | os.PathLike, *, max_cases: int | None = None) -> SweepSpec:
    """Read and validate a sweep spec (TOML; YAML if the file ends in .yaml/.yml).

    ``max_cases`` overrides the spec's ``[sweep] max_cases`` (default :data:`MAX_CASES`).

    Raises
    ------
    SpecError
        Malformed spec (the message names the file and key).
    FileNotFoundError
        No such file.
    """
    path = Path(path)
    text = path.read_bytes()
    where = path.name
    if path.suffix.lower() in (".yaml", ".yml"):
        try:
            import yaml
        except ImportError:
            raise SpecError(f"{where}: YAML specs need pyyaml (pip install pyyaml); "
                            "TOML works without it") from None
        try:
            data = yaml.load(text, Loader=_yaml_loader(yaml)) or {}
        except yaml.YAMLError as exc:
            raise SpecError(f"{where}: not valid YAML: {exc}") from None
    else:
        try:
            import tomllib
        except ImportError:             # Python < 3.11: the same parser, from PyPI
            try:
                import tomli as tomllib
            except ImportError:
                raise SpecError(f"{where}: reading TOML on Python < 3.11 needs tomli "
                                "(pip install tomli)") from None
        try:
            data = tomllib.loads(text.decode("utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise SpecError(f"{where}: not valid TOML: {exc}") from None
    spec = parse_spec(data, where=where, default_name=path.stem, max_cases=max_cases)
    spec.source = path
    if spec.fmu_path is not None and not spec.fmu_path.is_absolute():
        spec.fmu_path = (path.parent / spec.fmu_path).resolve()
    return spec


def _yaml_loader(yaml):
    """A safe loader that reads 1e3 and 3.0e-6 as floats (YAML 1.2; PyYAML follows 1.1,
    where an exponent needs a sign and a dot, and would silently give strings)."""
    import re

    class Loader(yaml.SafeLoader):
        pass

    Loader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                    |[-+]?\.(?:inf|Inf|INF)
                    |\.(?:nan|NaN|NAN))$""", re.X),
        list("-+0123456789."))
    return Loader


def parse_spec(data: dict, *, where: str = "spec", default_name: str = "sweep",
               max_cases: int | None = None) -> SweepSpec:
    """Validate a spec given as a dict (the parsed TOML/YAML); see the module docstring.

    ``max_cases`` overrides the spec's ``[sweep] max_cases`` (default :data:`MAX_CASES`): a
    spec of more cases is refused (:class:`SpecError`, with the memory it would need).
    """
    if not isinstance(data, dict):
        raise SpecError(f"{where}: the spec must be a table of sections (got {type(data).__name__})")
    for sec, val in data.items():
        if sec not in _SECTIONS:
            raise SpecError(f"{where}: unknown section [{sec}] (allowed: {', '.join(_SECTIONS)})")
        if not isinstance(val, dict):
            raise SpecError(f"{where}: [{sec}] must be a table (got {val!r})")
        for key in val:
            if key not in _SECTIONS[sec]:
                raise SpecError(f"{where}: unknown key {sec}.{key} "
                                f"(allowed: {', '.join(sorted(_SECTIONS[sec]))})")
    for sec in ("parameters", "cycle"):
        if sec not in data:
            raise SpecError(f"{where}: missing section [{sec}]")

    def err(key, msg):
        return SpecError(f"{where}: {key}: {msg}")

    sweep = data.get("sweep", {})
    name = sweep.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise err("sweep.name", f"must be a non-empty string (got {name!r})")
    seed = sweep.get("seed", 0)
    if not _is_int(seed) or seed < 0:
        raise err("sweep.seed", f"must be an integer >= 0 (got {seed!r})")
    if max_cases is None:
        max_cases = sweep.get("max_cases", MAX_CASES)
        if not _is_int(max_cases) or max_cases < 1:
            raise err("sweep.max_cases", f"must be an integer >= 1 (got {max_cases!r})")
    elif not _is_int(max_cases) or max_cases < 1:
        raise SpecError(f"{where}: the case limit must be an integer >= 1 (got {max_cases!r})")

    axes: dict[str, list] = {}
    sampled: dict[str, tuple[str, list]] = {}
    fixed: dict[str, Any] = {}
    for sec, params in (("parameters", PARAMETERS), ("cycle", CYCLE)):
        given = data[sec]
        for p in params:
            key = f"{sec}.{p.name}"
            if p.name not in given:
                if p.default is _REQUIRED:
                    raise err(key, "missing (required)")
                fixed[p.name] = p.default
                continue
            form, values = _parse_value(p, given[p.name], lambda m, k=key: err(k, m),
                                        limit=max_cases,
                                        too_many=lambda n, k=p.name: _too_many(
                                            where, {k: n}, n, max_cases, True))
            if form == "fixed":
                fixed[p.name] = values
            elif form in _GRID_FORMS:
                axes[p.name] = values
            else:
                sampled[p.name] = (form, values)

    cyc = data["cycle"]
    units = cyc.get("units", "jkr")
    if units not in CYCLE_UNITS:
        raise err("cycle.units", f"must be one of {', '.join(CYCLE_UNITS)} (got {units!r})")
    dt = cyc.get("dt", 1e-3)
    if not _is_real(dt) or not (math.isfinite(dt) and dt > 0.0):
        raise err("cycle.dt", f"must be a number > 0 [s] (got {dt!r})")

    if "samples" in sweep:
        samples = sweep["samples"]
        if not _is_int(samples) or samples < 1:
            raise err("sweep.samples", f"must be an integer >= 1 (got {samples!r})")
        if samples > 1 and not sampled:
            raise err("sweep.samples", f"is {samples} but no parameter is sampled "
                      "(uniform, loguniform or choice): the cases would repeat")
    elif sampled:
        raise err("sweep.samples", "missing: required when parameters are sampled "
                  f"({', '.join(sampled)})")
    else:
        samples = 1
    n_cases = math.prod(len(v) for v in axes.values()) * samples
    sizes = {k: len(v) for k, v in axes.items()}
    if samples > 1:
        sizes["samples"] = samples
    if n_cases > max_cases:
        raise _too_many(where, sizes, n_cases, max_cases)
    ram = physical_memory()
    if ram and n_cases * CASE_MEMORY_BYTES > ram:      # a raised limit cannot make it fit
        product = " x ".join(f"{k} {v}" for k, v in sizes.items())
        raise SpecError(f"{where}: {n_cases} cases ({product}) would hold "
                        f"~{_size(n_cases * CASE_MEMORY_BYTES)} of memory "
                        f"({CASE_MEMORY_BYTES} B a case), more than this machine's "
                        f"{_size(ram)}: split the sweep")

    # control modes used, and what they need
    modes = set(_all_values("control", fixed, axes, sampled))
    if "compliant" in modes and fixed.get("k_support", 0) is None and \
            "k_support" not in axes and "k_support" not in sampled:
        raise err("parameters.k_support", "missing: required when control includes 'compliant'")
    if units == "jkr":
        Ws = [w for w in _all_values("W", fixed, axes, sampled) if _is_real(w)]
        if any(w == 0.0 for w in Ws):
            raise err("cycle.units", "'jkr' scales the cycle by the JKR pull-off scales, "
                      "which vanish for W = 0: use units = 'si' for adhesionless cases")
    # the inputs span [min start/retract, max approach] and the clock runs to dt (2 steps - 1):
    # both must be finite numbers, or every case's inputs or times overflow
    ends = {k: _reach(k, fixed, axes, sampled) for k in ("start", "approach", "retract", "steps")}
    if ends["approach"]:
        top = max(ends["approach"])
        for k in ("start", "retract"):
            if ends[k] and not math.isfinite(top - min(ends[k])):
                raise err(f"cycle.{k}", f"the span from {min(ends[k])!r} to approach "
                          f"{top!r} overflows")
    if ends["steps"] and not math.isfinite(dt * (2 * max(ends["steps"]) - 1)):
        raise err("cycle.dt", f"{dt!r} s x (2 steps - 1) = inf: the cycle's end time "
                  "overflows")
    # a cycle must turn at 'approach': check wherever all three are fixed
    start = fixed.get("start")
    if all(k in fixed for k in ("approach", "retract")):
        a, r = fixed["approach"], fixed["retract"]
        s = r if start is None else start
        if s is not None and not (a > s and a > r):
            raise err("cycle.approach", f"must exceed start ({s!r}) and retract ({r!r}) "
                      f"(got {a!r})")

    out = data.get("output", {})
    opts = {}
    for k in ("theory", "plots", "refine"):
        v = out.get(k, True)
        if not isinstance(v, bool):
            raise err(f"output.{k}", f"must be true or false (got {v!r})")
        opts[k] = v
    fmu_path = data.get("fmu", {}).get("path")
    if fmu_path is not None:
        if not isinstance(fmu_path, str) or not fmu_path:
            raise err("fmu.path", f"must be a path string (got {fmu_path!r})")
        fmu_path = Path(fmu_path)

    return SweepSpec(name=name, axes=axes, sampled=sampled, fixed=fixed, samples=samples,
                     seed=int(seed), units=units, dt=float(dt), fmu_path=fmu_path,
                     max_cases=int(max_cases),
                     warnings=_young_dupre(where, fixed, axes, sampled), **opts)


def _young_dupre(where, fixed, axes, sampled) -> list[str]:
    """A warning if some case may have W > 2σ with σ > 0.

    Young–Dupré, W = σ + γ_RA − γ_RS = σ (1 − cos θ_p) (the paper's (5)–(6), θ_p the angle
    of the substrate's surface at the contact line), bounds the work of adhesion of a
    substrate with surface tension σ by 2σ (θ_p = π).  The law is
    defined beyond it, but no sphere–substrate pair has such values.  σ = 0 is JKR, where
    the substrate's tension is neglected on purpose: exempt.  Ranges count by their ends.
    """
    sigmas = [v for v in _reach("sigma", fixed, axes, sampled) if math.isfinite(v)]
    ranged = "sigma" in sampled and sampled["sigma"][0] != "choice"
    positive = [x for x in sigmas if x > 0.0] + ([sigmas[0]] if ranged else [])
    Ws = [v for v in _reach("W", fixed, axes, sampled) if math.isfinite(v)]
    if not positive or not Ws:
        return []
    s_min, W_max = min(positive), max(Ws)
    if not W_max > 2.0 * s_min:
        return []
    return [f"{where}: parameters.W: W up to {W_max!r} J/m^2 exceeds 2 sigma = "
            f"{2.0 * s_min!r} N/m for some case with sigma > 0: Young-Dupre "
            "(W = sigma (1 - cos theta_p) <= 2 sigma, eqs. (5)-(6)) admits no such sphere and "
            "substrate (sigma = 0, the JKR limit, is exempt)"]


def physical_memory() -> int | None:
    """This machine's physical memory [bytes], or None where the OS does not say."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        return None


def _size(n: float) -> str:
    """A byte count for a message: 3 significant digits, decimal units."""
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if n < 999.5 or unit == "PB":
            return f"{n:.3g} {unit}"
        n /= 1000.0
    raise AssertionError  # pragma: no cover


def _too_many(where: str, sizes: dict[str, int], n: int, limit: int,
              at_least: bool = False) -> SpecError:
    """The refusal of a spec of ``n`` > ``limit`` cases (``at_least``: ``n`` is one axis,
    refused before the others are read), with the memory and disk it needs."""
    product = " x ".join(f"{k} {v}" for k, v in sizes.items())
    return SpecError(
        f"{where}: {'at least ' if at_least else ''}{n} cases ({product}) exceed the limit "
        f"of {limit}: the sweep would hold "
        f"~{_size(n * CASE_MEMORY_BYTES)} of memory ({CASE_MEMORY_BYTES} B a case) and "
        f"write ~{_size(n * ROW_BYTES)} of table; split it, or raise the limit with "
        "[sweep] max_cases = N in the spec or --max-cases N")


def steps_refusal(steps: int) -> str | None:
    """Why ``steps`` points per leg cannot run (None if they can): above :data:`MAX_STEPS`,
    with the memory one case would need for its input samples."""
    if steps <= MAX_STEPS:
        return None
    return (f"{steps} steps per leg exceed the cap of {MAX_STEPS}: one case would need "
            f"~{_size(steps * STEP_MEMORY_BYTES)} of memory for its input samples "
            f"({STEP_MEMORY_BYTES} B a step) and {2 * steps - 1} FMU steps")


def _all_values(name, fixed, axes, sampled):
    if name in axes:
        return list(axes[name])
    if name in sampled:
        form, args = sampled[name]
        return list(args) if form == "choice" else []
    return [fixed.get(name)]


def _reach(name, fixed, axes, sampled) -> list:
    """The numbers a key takes in some case: its fixed, grid or choice values, or the ends
    of its random range."""
    if name in sampled and sampled[name][0] in ("uniform", "loguniform"):
        return list(sampled[name][1])
    return [v for v in _all_values(name, fixed, axes, sampled) if _is_real(v)]


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_real(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _scalar(p: Param, v, err):
    """Validate one scalar value of parameter p and return it normalized."""
    if p.kind == "real":
        if not _is_real(v):
            raise err(f"must be a number [{p.unit}] (got {v!r})")
        if p.unit == "cycle" and not math.isfinite(v):
            raise err(f"must be a finite number (got {v!r})")
        return float(v)
    if p.kind == "int":
        if not _is_int(v) or v < 2:
            raise err(f"must be an integer >= 2 (got {v!r})")
        why = steps_refusal(v)
        if why:
            raise err(why)
        return int(v)
    if p.kind == "bool":
        if not isinstance(v, bool):
            raise err(f"must be true or false (got {v!r})")
        return v
    if p.kind == "control":
        if v not in CONTROL_MODES:
            raise err(f"must be one of {', '.join(CONTROL_MODES)} (got {v!r})")
        return v
    raise AssertionError(p.kind)  # pragma: no cover


def _parse_value(p: Param, raw, err, limit: int, too_many) -> tuple[str, Any]:
    """(form, value): form "fixed" (value), a grid form (list) or a random form (args).
    A grid axis longer than ``limit`` raises ``too_many(n)`` before it is built."""
    if isinstance(raw, list):
        raw = {"values": raw}
    if not isinstance(raw, dict):
        return "fixed", _scalar(p, raw, err)
    if len(raw) != 1:
        raise err("a table value must have exactly one of "
                  f"{', '.join(_GRID_FORMS + _RANDOM_FORMS)} (got {sorted(raw)})")
    (form, args), = raw.items()
    if form in ("values", "choice"):
        if not isinstance(args, list) or not args:
            raise err(f"{form} must be a non-empty list (got {args!r})")
        if form == "values" and len(args) > limit:
            raise too_many(len(args))
        return form, [_scalar(p, v, err) for v in args]
    if form not in _GRID_FORMS + _RANDOM_FORMS:
        raise err(f"unknown form {form!r} (allowed: {', '.join(_GRID_FORMS + _RANDOM_FORMS)})")
    if p.kind != "real":
        raise err(f"{form} needs a real-valued parameter; give a list of values instead")
    if form in ("linspace", "logspace"):
        if not (isinstance(args, list) and len(args) == 3 and _is_real(args[0])
                and _is_real(args[1]) and _is_int(args[2])):
            raise err(f"{form} must be [start, stop, n] with n an integer (got {args!r})")
        lo, hi, n = float(args[0]), float(args[1]), int(args[2])
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise err(f"{form} ends must be finite (got {args!r})")
        if n < 1:
            raise err(f"{form} needs n >= 1 (got {n})")
        if n > limit:
            raise too_many(n)
        if n > 1 and lo == hi:
            raise err(f"{form} with n = {n} needs start != stop (got {args!r})")
        if form == "logspace":
            if lo <= 0.0 or hi <= 0.0:
                raise err(f"logspace ends must be > 0 (got {args!r})")
            vals = np.geomspace(lo, hi, n)
        else:
            vals = np.linspace(lo, hi, n)
        vals[0] = lo                   # exact ends, whatever the rounding inside
        vals[-1] = hi
        return form, [float(v) for v in vals]
    # uniform / loguniform
    if not (isinstance(args, list) and len(args) == 2 and all(_is_real(a) for a in args)):
        raise err(f"{form} must be [low, high] (got {args!r})")
    lo, hi = float(args[0]), float(args[1])
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise err(f"{form} needs finite low < high (got {args!r})")
    if form == "loguniform" and lo <= 0.0:
        raise err(f"loguniform needs low > 0 (got {args!r})")
    return form, [lo, hi]


# ----------------------------------------------------------------------------------------
# Expansion
# ----------------------------------------------------------------------------------------
def _expand(spec: SweepSpec) -> list[dict[str, Any]]:
    order = [p.name for p in PARAMETERS + CYCLE]
    axis_keys = [k for k in order if k in spec.axes]
    grid = list(itertools.product(*(spec.axes[k] for k in axis_keys)))
    n = len(grid) * spec.samples
    rng = np.random.default_rng(spec.seed)
    draws: dict[str, list] = {}
    for k in order:                      # one vectorized draw per sampled key, fixed order
        if k not in spec.sampled:
            continue
        form, args = spec.sampled[k]
        if form == "uniform":
            draws[k] = [float(v) for v in rng.uniform(args[0], args[1], n)]
        elif form == "loguniform":
            draws[k] = [float(v) for v in np.exp(rng.uniform(math.log(args[0]),
                                                             math.log(args[1]), n))]
        else:
            draws[k] = [args[i] for i in rng.integers(0, len(args), n)]
    cases = []
    width = max(6, len(str(n - 1)))
    for i in range(n):
        point = grid[i // spec.samples]
        case = {"case_id": f"c{i:0{width}d}"}
        for k in order:
            if k in spec.axes:
                case[k] = point[axis_keys.index(k)]
            elif k in draws:
                case[k] = draws[k][i]
            else:
                case[k] = spec.fixed.get(k)
        if case["start"] is None:
            case["start"] = case["retract"]
        cases.append(case)
    return cases

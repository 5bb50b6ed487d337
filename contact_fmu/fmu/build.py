"""Build the contact-law FMU (FMI 2.0 co-simulation, pythonfmu) and patch its model description.

The build

1. stages a copy of the run-time part of the ``contact_fmu`` package — the law
   (``law/``), the tables' evaluator and the theory it uses (``tables.py``, ``theory.py``,
   ``_roots.py``), none of which imports NumPy — with its tables as ``data/``: the bundle
   the FMU runs on (the solver, the generator and the tools that build, drive or
   benchmark the FMU stay out).  The table is checked and its digest pinned in the bundled
   ``tables.py`` (:func:`pin_bundled_table`), so that the FMU refuses any later edit of it;
2. rewrites the bundle's absolute references to ``contact_fmu`` into relative ones, so that
   it works when loaded under a private module name (the host may have another
   ``contact_fmu`` installed);
3. renders the slave script (:mod:`contact_fmu.fmu.slave`) with a unique module and class
   name derived from a hash of everything bundled, runs it on the staged bundle for a few
   steps (a bundle that cannot run fails the build), and lets pythonfmu package it;
4. rewrites ``modelDescription.xml``: units (UnitDefinitions with SI base-unit exponents
   and display units), bounds, version, and a complete ModelStructure (Outputs and InitialUnknowns with their
   dependencies), which pythonfmu 0.7 does not write;
5. adds the FMU's own documentation (FMI 2.0, section 2.2.1): ``documentation/index.html``
   (what it models, the variable table generated from the slave's PARAMETERS, INPUTS and
   OUTPUTS and the patched model description, control modes, hysteresis conventions,
   behaviour on bad calls, known limitations, the paper) and the icon ``model.png``, the
   force–depth loop of an approach–retract cycle computed with the law at the start values
   and drawn with matplotlib.  Both depend only on the sources (fixed zip timestamps, no
   PNG metadata).

Only the standard library is imported at module level; pythonfmu, matplotlib and the law are
imported when building.
"""

from __future__ import annotations

import ast
import base64
import hashlib
import html
import importlib.resources
import importlib.util
import io
import os
import re
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

DEFAULT_NAME = "ContactFMU"

#: Unit name -> SI base-unit exponents (FMI 2.0 BaseUnit attributes).
UNITS = {
    "m": {"m": 1},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "J/m2": {"kg": 1, "s": -2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "J": {"kg": 1, "m": 2, "s": -2},
    "1": {},
}
#: Display units of each unit, FMI 2.0 section 2.2.2 (value shown = factor × value in the
#: unit), so that tool GUIs show 250 nm rather than 2.5e-07 m: the prefixes that the
#: quantities of a soft contact (µm spheres and radii, nm depths, nN forces, fJ-aJ energies)
#: actually take.  ASCII names ("um"), as Modelica tools spell them.
DISPLAY_UNITS = {
    "m": {"nm": 1e9, "um": 1e6, "mm": 1e3},
    "Pa": {"kPa": 1e-3, "MPa": 1e-6},
    "N/m": {"mN/m": 1e3},
    "J/m2": {"mJ/m2": 1e3},
    "N": {"nN": 1e9, "uN": 1e6, "mN": 1e3},
    "J": {"aJ": 1e18, "fJ": 1e15, "pJ": 1e12},
}
#: The display unit a tool shows first for each variable (its start values' order of size).
DISPLAY_UNIT_OF = {
    "R": "um", "mu": "kPa", "sigma": "mN/m", "W": "mJ/m2", "k_support": "mN/m",
    "delta": "nm", "F_applied": "nN", "z": "nm",
    "F": "nN", "a": "um", "depth": "nm", "k_contact": "mN/m", "W_ext": "fJ",
    "E_released": "fJ",
}

# What the law imports at run time (plain Python: the FMU's host needs no NumPy); the solver,
# the table generator and the tools that build, drive or benchmark the FMU stay out.
RUNTIME_MODULES = ("__init__.py", "_roots.py", "tables.py", "theory.py", "law")
# Files of the tables folder the package reads (as its package data in pyproject.toml).
_DATA_FILES = ("*.json", "*.npz", "*.py")
_NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class BuildError(ValueError):
    """The FMU cannot be built as requested (bad name, missing tables, non-relocatable code)."""


# --- the bundle ---------------------------------------------------------------------------------
def default_sources() -> tuple[Path, Path]:
    """The ``contact_fmu`` package folder and its tables folder in this installation.

    Installed: the tables are the package ``contact_fmu.data``.  Source tree: the top-level
    ``tables/`` folder next to the package.
    """
    import contact_fmu

    package_dir = Path(contact_fmu.__file__).resolve().parent
    try:
        data_dir = Path(str(importlib.resources.files("contact_fmu.data")))
    except ModuleNotFoundError:
        data_dir = package_dir.parent / "tables"
    return package_dir, data_dir


def _keep_only(patterns):
    """copytree ignore-function keeping sub-folders and files matching ``patterns``."""
    import fnmatch

    def ignore(folder, names):
        return [n for n in names if n == "__pycache__" or (
            not (Path(folder) / n).is_dir()
            and not any(fnmatch.fnmatch(n, p) for p in patterns))]
    return ignore


def stage_bundle(dest: Path, package_dir: Path | None = None, data_dir: Path | None = None) -> Path:
    """Copy the package and its tables to ``dest/<BUNDLE_DIR>`` and return that folder.

    Parameters
    ----------
    dest : Path
        Existing folder (becomes the FMU's ``resources/``).
    package_dir, data_dir : Path, optional
        Sources; default :func:`default_sources`.
    """
    from .slave import BUNDLE_DIR

    default_pkg, default_data = default_sources()
    package_dir = Path(package_dir or default_pkg)
    own_tables = data_dir is None or Path(data_dir).resolve() == default_data.resolve()
    data_dir = Path(data_dir or default_data)
    if not (package_dir / "__init__.py").is_file():
        raise BuildError(f"package_dir is not a Python package: {package_dir}")
    if not data_dir.is_dir():
        raise BuildError(f"tables folder not found: {data_dir}")
    bundle = Path(dest) / BUNDLE_DIR
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.pyo")
    bundle.mkdir()
    for name in RUNTIME_MODULES:
        src = package_dir / name
        if src.is_dir():
            shutil.copytree(src, bundle / name, ignore=ignore)
        elif src.is_file():
            shutil.copy2(src, bundle / name)
        else:
            raise BuildError(f"run-time module {name} missing from {package_dir}")
    shutil.copytree(data_dir, bundle / "data", ignore=_keep_only(_DATA_FILES))
    if not (bundle / "data" / "__init__.py").exists():
        (bundle / "data" / "__init__.py").write_text('"""Tables bundled with the FMU."""\n')
    pin_bundled_table(bundle, own_tables)
    relocate_bundle(bundle)
    return bundle


_PIN = re.compile(r'^TABLE_SHA256 = "([0-9a-f]{64})"$', re.MULTILINE)


def pin_bundled_table(bundle: Path, own_tables: bool = True) -> str:
    """Check the bundled β-table and pin its digest in the bundled code; return the digest.

    The bundled ``tables.py`` refuses a default table whose digest is not its
    ``TABLE_SHA256``, so that a table edited inside the FMU with its checksum recomputed is
    refused at initialization.  The package's own tables (``own_tables``) must already have
    that digest (an edited source table fails the build); tables given explicitly
    (``data_dir``) are pinned: their digest is written into the bundled ``tables.py``.
    A table that fails its checks fails the build.
    """
    from ..tables import TABLE_FILE, TableFileError, read_table

    code = bundle / "tables.py"
    text = code.read_text(encoding="utf-8")
    pins = _PIN.findall(text)
    if len(pins) != 1:
        raise BuildError(f"bundled tables.py: expected one line TABLE_SHA256 = \"<sha256>\", "
                         f"found {len(pins)}")
    try:
        doc = read_table(bundle / "data" / TABLE_FILE,
                         expected_sha256=pins[0] if own_tables else None)
    except TableFileError as exc:
        raise BuildError(f"cannot bundle the β-tables: {exc}") from None
    digest = doc["sha256"]
    if digest != pins[0]:
        code.write_text(_PIN.sub(f'TABLE_SHA256 = "{digest}"', text), encoding="utf-8")
    return digest


_SELF = re.compile(r"^contact_fmu(\.|$)")


def _absolute_self_references(tree: ast.AST):
    """Yield (node, kind) for absolute references to ``contact_fmu`` in a module's AST."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import) and any(_SELF.match(a.name) for a in node.names):
            yield node, "import"
        elif (isinstance(node, ast.ImportFrom) and node.level == 0
              and _SELF.match(node.module or "")):
            yield node, "from"
        elif isinstance(node, ast.Call):
            for arg in node.args:
                if (isinstance(arg, ast.Constant) and isinstance(arg.value, str)
                        and _SELF.match(arg.value)):
                    yield arg, "string"


def relocate_bundle(bundle: Path) -> list[str]:
    """Make the bundled code refer to its own package relatively; return what was rewritten.

    Inside the FMU the package is imported as ``_contact_fmu_<tag>_…``, so an absolute
    ``from contact_fmu.x import y`` or a lookup such as ``files("contact_fmu.data")`` would
    pick up whatever version the host has installed (or fail).  Like a vendoring tool, the
    build rewrites these in the bundled copy only: ``from contact_fmu.x import y`` becomes
    ``from .x import y`` (dots by depth) and a string argument ``"contact_fmu.data"`` becomes
    ``(__name__.split(".")[0] + ".data")``.  A plain ``import contact_fmu…`` binds the
    absolute name and cannot be rewritten safely: it is a :class:`BuildError`.
    """
    done, problems = [], []
    for path in sorted(bundle.rglob("*.py")):
        rel = path.relative_to(bundle)
        depth = len(rel.parts) - 1
        raw = path.read_bytes()
        edits = []
        for node, kind in _absolute_self_references(ast.parse(raw, filename=str(path))):
            where = f"{rel.as_posix()}:{node.lineno}"
            if kind == "import":
                problems.append(f"{where}: {ast.unparse(node)!r}")
                continue
            if kind == "from":
                rest = node.module[len("contact_fmu"):].lstrip(".")
                new = ast.unparse(ast.ImportFrom(module=rest or None, names=node.names,
                                                 level=depth + 1))
            else:
                rest = node.value[len("contact_fmu"):]
                new = f'(__name__.split(".")[0] + {rest!r})'
            edits.append((node.lineno, node.col_offset, node.end_lineno, node.end_col_offset, new))
            done.append(f"{where}: {ast.unparse(node)} -> {new}")
        if not edits:
            continue
        lines = raw.splitlines(keepends=True)   # ast offsets are UTF-8 byte offsets
        for l0, c0, l1, c1, new in sorted(edits, reverse=True):
            head, tail = lines[l0 - 1][:c0], lines[l1 - 1][c1:]
            lines[l0 - 1:l1] = [head + new.encode() + tail]
        fixed = b"".join(lines)
        ast.parse(fixed, filename=str(path))   # the rewrite must stay valid Python
        path.write_bytes(fixed)
    if problems:
        raise BuildError("bundled code must import its own package relatively (from . import "
                         "…); absolute imports: " + "; ".join(problems))
    return done


def bundle_version(bundle: Path) -> str:
    """``__version__`` of the bundled package, read without importing it."""
    tree = ast.parse((bundle / "__init__.py").read_text(encoding="utf-8"))
    for node in tree.body:
        if (isinstance(node, ast.Assign) and len(node.targets) == 1
                and getattr(node.targets[0], "id", None) == "__version__"
                and isinstance(node.value, ast.Constant)):
            return str(node.value.value)
    return "unknown"


def build_tag(bundle: Path, name: str) -> str:
    """Hash of the model name, the slave template and every bundled file (12 hex digits).

    Builds that differ in anything they run on get different slave module and class names
    and a different private package name, so they cannot shadow each other in one process.
    """
    from . import slave

    h = hashlib.sha256()
    h.update(name.encode())
    h.update(Path(slave.__file__).read_bytes())
    for path in sorted(p for p in bundle.rglob("*") if p.is_file()):
        h.update(path.relative_to(bundle).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:12]


def render_slave(tag: str, name: str) -> str:
    """Source of the slave script for build ``tag``: unique class, BUILD_TAG and MODEL_NAME set."""
    from . import slave

    text = Path(slave.__file__).read_text(encoding="utf-8")
    for pattern, repl in (
        (r'^BUILD_TAG = "".*$', f'BUILD_TAG = "{tag}"'),
        (r'^MODEL_NAME = ".*"$', f'MODEL_NAME = "{name}"'),
        (r"^class ContactFMUSlave\(Fmi2Slave\):$", f"class ContactFMUSlave_{tag}(Fmi2Slave):"),
    ):
        text, n = re.subn(pattern, repl, text, flags=re.MULTILINE)
        if n != 1:
            raise BuildError(f"slave template: expected one line matching {pattern!r}, found {n}")
    return text


def check_bundle_runs(script: Path, resources: Path, tag: str) -> None:
    """Run the rendered slave on the staged resources, as the FMU will, for a few steps.

    A bundle that cannot run (missing tables, a module that fails to import, an absolute
    import the rewrite could not handle) fails the build here with the slave's own message,
    instead of shipping an FMU that fails in the importer.  The private modules it loads are
    removed from ``sys.modules`` afterwards.
    """
    spec = importlib.util.spec_from_file_location(f"_contact_fmu_build_check_{tag}", script)
    module = importlib.util.module_from_spec(spec)
    slave = None
    try:
        spec.loader.exec_module(module)
        slave = getattr(module, f"ContactFMUSlave_{tag}")(instance_name="build-check",
                                                          resources=str(resources))
        vr = {v.name: k for k, v in slave.vars.items()}
        outputs = [k for k, v in slave.vars.items() if v.causality.name == "output"]
        slave.enter_initialization_mode()
        slave.exit_initialization_mode()
        for k, x in enumerate((0.0, 1e-7, 0.0, -1e-6)):    # touch, indent, retract [m]
            slave.set_real([vr["delta"]], [x])
            if not slave.do_step(k * 1e-3, 1e-3):
                raise RuntimeError("doStep failed")
            for vref in outputs:
                getter = {"Real": slave.get_real, "Integer": slave.get_integer,
                          "Boolean": slave.get_boolean}[type(slave.vars[vref]).__name__]
                getter([vref])
    except Exception as exc:
        log = "; ".join(m.msg for m in getattr(slave, "log_queue", []))
        raise BuildError(f"the bundled contact_fmu does not run: {type(exc).__name__}: {exc}"
                         + (f" (FMU log: {log})" if log else "")) from exc
    finally:
        for key in [k for k in sys.modules if k.startswith(f"_contact_fmu_{tag}_")]:
            del sys.modules[key]


# --- model description ------------------------------------------------------------------------
def patch_model_description(xml: bytes, version: str) -> bytes:
    """Add units, bounds, version and a complete ModelStructure to pythonfmu's XML."""
    from .slave import INPUTS, OUTPUTS, PARAMETERS

    root = ET.fromstring(xml)
    spec = {v.name: v for v in PARAMETERS + INPUTS + tuple(v for v, _ in OUTPUTS)}
    root.set("version", version)
    tool = root.get("generationTool", "PythonFMU")
    root.set("generationTool", f"contact_fmu {version} with {tool}")

    # UnitDefinitions goes right after CoSimulation (FMI 2.0 schema order).
    units = ET.Element("UnitDefinitions")
    for unit, exponents in UNITS.items():
        u = ET.SubElement(units, "Unit", name=unit)
        ET.SubElement(u, "BaseUnit", {k: str(e) for k, e in exponents.items()})
        for shown, factor in DISPLAY_UNITS.get(unit, {}).items():
            ET.SubElement(u, "DisplayUnit", name=shown, factor=repr(factor))
    children = list(root)
    root.insert(children.index(root.find("CoSimulation")) + 1, units)

    index = {}
    for i, sv in enumerate(root.find("ModelVariables"), start=1):
        name = sv.get("name")
        v = spec.pop(name, None)
        if v is None:
            raise BuildError(f"model description: unexpected variable {name!r}")
        index[name] = i
        typed = sv.find(v.type)
        if v.unit is not None:
            if v.unit not in UNITS:
                raise BuildError(f"variable {name}: unit {v.unit!r} has no definition")
            typed.set("unit", v.unit)
            shown = DISPLAY_UNIT_OF.get(name)
            if shown is not None:
                if shown not in DISPLAY_UNITS.get(v.unit, {}):
                    raise BuildError(f"variable {name}: display unit {shown!r} is not one of "
                                     f"unit {v.unit!r}")
                typed.set("displayUnit", shown)
        if v.min is not None:
            typed.set("min", repr(float(v.min)))
        if v.max is not None:
            typed.set("max", repr(float(v.max)))
    if spec:
        raise BuildError(f"model description lacks variables {sorted(spec)}")

    def refs(names):
        return " ".join(str(k) for k in sorted(index[n] for n in names))

    inputs = [v.name for v in INPUTS]
    params = [v.name for v in PARAMETERS]
    omega_params = ["R", "mu", "nu", "sigma", "W"]
    structure = root.find("ModelStructure")
    structure.clear()
    outs = ET.SubElement(structure, "Outputs")
    init = ET.SubElement(structure, "InitialUnknowns")
    for v, _ in OUTPUTS:
        # Which input drives the law depends on `control`: declare all three (a superset).
        ET.SubElement(outs, "Unknown", index=str(index[v.name]),
                      dependencies="" if v.name == "omega" else refs(inputs))
    for v, _ in OUTPUTS:   # InitialUnknowns are listed in value-reference order too
        deps = omega_params if v.name == "omega" else inputs + params
        ET.SubElement(init, "Unknown", index=str(index[v.name]), dependencies=refs(deps))

    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


# --- documentation inside the FMU ---------------------------------------------------------------
#: Where FMI 2.0 (section 2.2.1) puts the FMU's documentation and its icon.
DOCUMENTATION_FILE = "documentation/index.html"
ICON_FILE = "model.png"
#: Width and height of the icon [pixels].
ICON_PIXELS = 256
#: The paper the FMU implements.
PAPER = ("C.-Y. Hui, T. Liu, T. Salez, E. Raphaël, A. Jagota, Indentation of a rigid sphere "
         "into an elastic substrate with surface tension and adhesion, Proc. R. Soc. A 471 "
         "(2015) 20140727")
PAPER_DOI = "10.1098/rspa.2014.0727"
#: Zip timestamp of the files the build adds: their bytes depend only on the sources.
_ADDED_DATE_TIME = (1980, 1, 1, 0, 0, 0)


def _added_entry(arcname: str) -> zipfile.ZipInfo:
    """Zip entry of a file the build adds: fixed timestamp, regular file, rw-r--r--."""
    info = zipfile.ZipInfo(arcname, date_time=_ADDED_DATE_TIME)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = 0o100644 << 16
    return info


def icon_cycle(steps: int = 400) -> tuple[list[list[tuple[float, float]]],
                                           list[tuple[tuple[float, float], tuple[float, float]]]]:
    """The icon's approach–retract cycle in displacement control at the FMU's start values.

    Imposed depth from a gap of 1.6 depth scales δ_s to 2 δ_s and back to 1.5 δ_c (beyond
    the pull-off depth δ_c < 0), stepped through :class:`contact_fmu.law.ContactLaw`.

    Returns
    -------
    segments : list of list of (δ/δ_s, F/P_s)
        The continuous pieces of the force–depth curve (normalized per (27), (33)).
    jumps : list of ((δ/δ_s, F/P_s), (δ/δ_s, F/P_s))
        Start and end of each jump (jump-in at δ = 0, pull-off at δ_c).
    """
    from .. import theory
    from ..law import ContactLaw, ContactParameters
    from .slave import PARAMETERS

    start = {v.name: v.start for v in PARAMETERS}
    params = ContactParameters(radius=start["R"], shear_modulus=start["mu"],
                               surface_tension=start["sigma"], work_of_adhesion=start["W"],
                               poisson_ratio=start["nu"])
    law = ContactLaw(params, control="displacement")
    d_s, P_s = params.delta_scale, params.P_scale
    d_c = theory.critical_points(params.omega).delta_c
    corners = (-1.6, 2.0, 1.5 * d_c)
    path = [corners[0] + (corners[1] - corners[0]) * k / steps for k in range(steps + 1)]
    path += [corners[1] + (corners[2] - corners[1]) * k / steps for k in range(1, steps + 1)]
    segments: list[list[tuple[float, float]]] = [[]]
    jumps = []
    prev = None
    for x in path:
        out = law.step(x * d_s)
        point = (out.depth / d_s, out.force / P_s)
        if out.step_events and prev is not None:
            jumps.append((prev, point))
            segments.append([])
        segments[-1].append(point)
        prev = point
    return segments, jumps


def render_icon(pixels: int = ICON_PIXELS) -> bytes:
    """``model.png``: the force–depth loop of :func:`icon_cycle`, ``pixels`` square.

    The branch is solid, the jumps are dashed arrows and the energy released per cycle (the
    loop between the branch and F = 0) is shaded.  No text and no PNG metadata, so the bytes
    depend only on the law and the matplotlib version.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import FancyArrowPatch

    segments, jumps = icon_cycle()
    fig = Figure(figsize=(pixels / 100.0, pixels / 100.0), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.06, 0.06, 0.88, 0.88))
    ax.set_axis_off()
    blue, red = "#1f5fa8", "#d1495b"
    # the loop: along the branch from the pull-off depth up to δ = 0, closed by F = 0
    branch = max(segments, key=len)
    loop = [p for p in branch if p[0] <= 0.0]
    if loop:
        xs = [p[0] for p in loop]
        ys = [p[1] for p in loop]
        ax.fill_between(xs, ys, 0.0, color=blue, alpha=0.18, lw=0)
    ax.axhline(0.0, color="0.55", lw=1.5, zorder=1)
    ax.axvline(0.0, color="0.55", lw=1.5, zorder=1)
    for seg in segments:
        ax.plot([p[0] for p in seg], [p[1] for p in seg], color=blue, lw=4.5,
                solid_capstyle="round", zorder=2)
    for (x0, y0), (x1, y1) in jumps:
        ax.plot([x0, x1], [y0, y1], color=red, lw=3.0, ls=(0, (2.0, 1.2)), zorder=3)
        ax.add_artist(FancyArrowPatch((x0, y0), (x1, y1), arrowstyle="-|>",
                                      mutation_scale=pixels / 8.0, color=red, lw=0.0,
                                      shrinkA=0.0, shrinkB=0.0, zorder=4))
    xs = [p[0] for seg in segments for p in seg]
    ys = [p[1] for seg in segments for p in seg]
    pad_x, pad_y = 0.06 * (max(xs) - min(xs)), 0.06 * (max(ys) - min(ys))
    ax.set_xlim(min(xs) - pad_x, max(xs) + pad_x)
    ax.set_ylim(min(ys) - pad_y, max(ys) + pad_y)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
    return buf.getvalue()


_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Helvetica, Arial, sans-serif;
       max-width: 60em; margin: 2em auto; padding: 0 1.2em; line-height: 1.5; color: #222; }
header { display: flex; align-items: center; gap: 1.5em; }
header img { width: 128px; height: 128px; border: 1px solid #ddd; border-radius: 8px; }
h1 { font-size: 1.6em; margin: 0.2em 0; }
h2 { font-size: 1.25em; margin-top: 1.8em; border-bottom: 1px solid #ccc; }
h3 { font-size: 1.05em; margin-bottom: 0.3em; }
code, pre { font-family: ui-monospace, Menlo, Consolas, monospace; font-size: 0.92em; }
pre { background: #f5f5f5; padding: 0.7em 1em; overflow-x: auto; border-radius: 4px; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.93em; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: left; vertical-align: top; }
th { background: #eef2f7; }
tr.parameter td.causality { color: #555; }
tr.input td.causality { color: #1f5fa8; font-weight: 600; }
tr.output td.causality { color: #2e7d32; font-weight: 600; }
.meta { color: #555; font-size: 0.95em; }
.note { background: #fff8e1; border-left: 4px solid #f0b400; padding: 0.5em 1em; }
""".strip()


def _variable_rows(root: ET.Element) -> list[dict[str, str]]:
    """One row per variable of the slave's PARAMETERS, INPUTS and OUTPUTS (in that order),
    with value reference, variability and unit read from the model description ``root``
    (a mismatch with the slave's definitions is a :class:`BuildError`)."""
    from .slave import INPUTS, OUTPUTS, PARAMETERS

    in_md = {}
    for sv in root.find("ModelVariables"):
        typed = next(iter(sv))
        in_md[sv.get("name")] = (sv, typed)
    rows = []
    for v in PARAMETERS + INPUTS + tuple(v for v, _ in OUTPUTS):
        if v.name not in in_md:
            raise BuildError(f"documentation: variable {v.name!r} not in the model description")
        sv, typed = in_md[v.name]
        unit = typed.get("unit")
        if typed.tag != v.type or sv.get("causality") != v.causality or unit != v.unit:
            raise BuildError(f"documentation: variable {v.name!r} differs between the slave "
                             "and the model description")
        if v.start is None:
            start = ""
        elif v.type == "Boolean":
            start = "true" if v.start else "false"
        elif v.type == "Real":
            start = f"{float(v.start):g}"
        else:
            start = str(v.start)
        rows.append({
            "name": v.name, "vr": sv.get("valueReference"), "causality": v.causality,
            "type": v.type, "variability": sv.get("variability", "continuous"),
            "unit": unit or "", "start": start,
            "min": "" if v.min is None else f"{float(v.min):g}",
            "max": "" if v.max is None else f"{float(v.max):g}",
            "description": v.description or "",
        })
    return rows


def documentation_html(model_description: bytes, icon: bytes | None = None,
                       tag: str = "") -> bytes:
    """``documentation/index.html`` of the FMU (UTF-8; self-contained, icon inlined).

    Parameters
    ----------
    model_description : bytes
        The patched ``modelDescription.xml`` (name, version, variables and their units).
    icon : bytes, optional
        ``model.png``, shown in the header as a data URI.
    tag : str
        Build tag (:func:`build_tag`), printed with the version.
    """
    from .slave import CONTROL_INPUT

    root = ET.fromstring(model_description)
    esc = html.escape
    name = root.get("modelName", DEFAULT_NAME)
    version = root.get("version", "unknown")
    tool = root.get("generationTool", "")
    exp = root.find("DefaultExperiment")
    rows = _variable_rows(root)

    table = ["<table id=\"variables\">",
             "<tr><th>Name</th><th>Causality</th><th>Type</th><th>Variability</th>"
             "<th>Unit</th><th>Start</th><th>Min</th><th>Max</th><th>Value ref.</th>"
             "<th>Meaning</th></tr>"]
    for r in rows:
        table.append(
            f"<tr id=\"var-{esc(r['name'])}\" class=\"{esc(r['causality'])}\">"
            f"<td class=\"name\"><code>{esc(r['name'])}</code></td>"
            f"<td class=\"causality\">{esc(r['causality'])}</td>"
            f"<td class=\"type\">{esc(r['type'])}</td>"
            f"<td class=\"variability\">{esc(r['variability'])}</td>"
            f"<td class=\"unit\">{esc(r['unit'])}</td>"
            f"<td class=\"start\">{esc(r['start'])}</td>"
            f"<td class=\"min\">{esc(r['min'])}</td>"
            f"<td class=\"max\">{esc(r['max'])}</td>"
            f"<td class=\"vr\">{esc(r['vr'] or '')}</td>"
            f"<td class=\"description\">{esc(r['description'])}</td></tr>")
    table.append("</table>")

    units = ["<table id=\"units\">", "<tr><th>Unit</th><th>SI base units</th></tr>"]
    for unit, exps in UNITS.items():
        base = " ".join(f"{b}<sup>{e}</sup>" if e != 1 else b for b, e in exps.items())
        units.append(f"<tr><td><code>{esc(unit)}</code></td><td>{base or '1 (dimensionless)'}"
                     "</td></tr>")
    units.append("</table>")

    experiment = ""
    if exp is not None:
        experiment = (f"The default experiment runs from {esc(exp.get('startTime', '0'))} s to "
                      f"{esc(exp.get('stopTime', '?'))} s with a step of "
                      f"{esc(exp.get('stepSize', '?'))} s.  ")
    img = ""
    if icon:
        img = ("<img alt=\"force–depth loop of an approach–retract cycle\" "
               f"src=\"data:image/png;base64,{base64.b64encode(icon).decode('ascii')}\" />")
    modes = "".join(
        f"<li><code>{esc(mode)}</code>: input <code>{esc(x)}</code></li>"
        for mode, x in CONTROL_INPUT.items())
    doi = f"https://doi.org/{PAPER_DOI}"

    body = f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8" />
<meta name="viewport" content="width=device-width, initial-scale=1" />
<title>{esc(name)}: adhesive sphere contact with surface tension (FMI 2.0 co-simulation)</title>
<style>
{_CSS}
</style>
</head>
<body>
<header>
{img}
<div>
<h1>{esc(name)}</h1>
<p>A rigid sphere pressed into, and pulled off, a soft elastic substrate with
<strong>surface tension</strong> and <strong>adhesion</strong>: a force law with the real
hysteresis (jump-in, pull-off), as an FMI 2.0 co-simulation FMU.</p>
<p class="meta">Version {esc(version)}{f" (build {esc(tag)})" if tag else ""} · {esc(tool)}</p>
</div>
</header>

<nav><p><a href="#model">What it models</a> · <a href="#variables-section">Variables</a> ·
<a href="#modes">Control modes</a> · <a href="#hysteresis">Hysteresis conventions</a> ·
<a href="#stepping">Stepping</a> · <a href="#usage">Using it</a> ·
<a href="#bad-calls">Bad calls</a> · <a href="#limitations">Known limitations</a> ·
<a href="#reference">Reference</a></p></nav>

<h2 id="model">What it models</h2>
<p>A rigid sphere of radius <i>R</i> on an incompressible elastic half-space of shear modulus
<i>μ</i> whose free surface carries a tension <i>σ</i>, with work of adhesion <i>W</i>
(Hui, Liu, Salez, Raphaël &amp; Jagota 2015).  Given the imposed indentation, the applied
load or the displacement of a compliant support, the FMU returns the contact force, the
contact radius, the indentation, the contact state and the energies.  In contact the state
lies on the adhesive equilibrium branch (energy release rate <i>G</i> = <i>W</i>):</p>
<pre>P̂ = P̄_H(β) â³ − 2 √(â³/Λ(β))            (28a)
δ̂ = 3 â² δ̄_H(β) − 4 φ(β) √(â/Λ(β))       (33)
β = ω/â,   ω = σ / [(μR)^(2/3) (9πW/4)^(1/3)]   (29a)</pre>
<p>with P̂ = P/(3πRW/2), â = a/[½ (9πW/4μ)^(1/3) R^(2/3)] and δ̂ = δ/(a_s²/3R), where
a_s is that radius scale (the JKR pull-off radius).  P̄_H, δ̄_H, φ and Λ are the Hertz-like
load, depth, compliance factor and Λ = φ + βφ′ of the paper's integral equation (16),
evaluated from validated tables bundled in <code>resources/</code>.  <i>σ</i> = 0 is exactly
JKR (pull-off −3πRW/2 under load control); <i>ω</i> → ∞ is the liquid-like limit (−πRW);
<i>W</i> = 0 is the adhesionless Hertz-like contact (no hysteresis; the output
<code>omega</code> is then +∞ when <i>σ</i> &gt; 0, its scale having <i>W</i> in the
denominator; the law then scales lengths by <i>R</i>, with β = <i>σ</i>/(2<i>μa</i>)).  A
compressible
substrate (<i>ν</i> &lt; 0.5) uses <i>μ</i>/(2(1 − <i>ν</i>)) (paper §5).</p>
<p>Signs: <i>δ</i> &gt; 0 is indentation into the substrate; a force <i>F</i> &gt; 0 pushes the
sphere into the substrate (compressive), <i>F</i> &lt; 0 is tensile (adhesion holds the sphere).
The theory is small-strain: <code>small_strain_ok</code> turns false when a/R &gt; 0.2.
Time does not enter the law: it is quasi-static, and its state changes only in
<code>fmi2DoStep</code>.</p>

<h2 id="variables-section">Variables</h2>
<p>Parameters have variability <i>fixed</i> (set them before leaving initialization mode);
Real inputs and outputs are <i>continuous</i>, Integer and Boolean outputs <i>discrete</i>.
Only the input of the selected control mode is used; the others are ignored.  Every output
depends on the inputs and the parameters (direct feedthrough), except <code>omega</code>,
which depends on the parameters only.  {experiment}The start values are a soft gel
(μ = 1 kPa, σ = 0.02 N/m) and a 100 µm sphere with weak adhesion (ω ≈ 1.04), which stays
within small strain over an approach–retract cycle like the icon's.</p>
{chr(10).join(table)}
<h3>Units</h3>
{chr(10).join(units)}

<h2 id="modes">Control modes</h2>
<p>The String parameter <code>control</code> selects what drives the contact:</p>
<ul>{modes}</ul>
<table>
<tr><th>Mode</th><th>Input</th><th>Out of contact</th><th>Jump-in (approach)</th>
<th>Pull-off (retraction)</th></tr>
<tr><td><code>displacement</code></td><td><code>delta</code> [m], imposed indentation</td>
<td><code>F</code> = 0, <code>a</code> = 0, <code>depth</code> = <code>delta</code>
(a gap while negative)</td>
<td>at <code>delta</code> ≥ 0, to the stable root of (33); the force turns tensile at once</td>
<td>at the end of the displacement-stable branch, <i>δ</i>_c (dδ/da = 0), where
<i>F</i> jumps back to 0</td></tr>
<tr><td><code>load</code></td><td><code>F_applied</code> [N], dead load</td>
<td><code>F</code> = 0 (no contact force), <code>a</code> = 0, <code>depth</code> = 0
(the level at which the next approach touches)</td>
<td>at <code>F_applied</code> ≥ 0 (touch), to the stable root of (28a): a = a₀ at zero load</td>
<td>when <code>F_applied</code> &lt; P_off, the end of the load-stable branch
(dP/da = 0)</td></tr>
<tr><td><code>compliant</code></td><td><code>z</code> [m], support displacement
(<code>k_support</code> [N/m])</td>
<td>the sphere follows the support: <code>depth</code> = <code>z</code>, <code>F</code> = 0</td>
<td>at <code>z</code> ≥ 0, to the stable root of z(a) = δ(a) + P(a)/k</td>
<td>where dz/da = 0, between the load- and displacement-controlled limits</td></tr>
</table>

<h2 id="hysteresis">Hysteresis conventions</h2>
<ul>
<li><b>Jump-in on approach at input 0.</b> Out of contact, the sphere touches when the
active input reaches 0 from below (<code>delta</code> ≥ 0, <code>F_applied</code> ≥ 0 or
<code>z</code> ≥ 0) and lands at once on the stable branch: adhesion pulls it in, so in
displacement control the force jumps to a tensile value and the contact radius to a finite
one.</li>
<li><b>Pull-off at the branch end.</b> In contact the state follows the stable branch in both
directions (no hysteresis along it); retracting past the end of the branch that is stable
for the control mode, the contact is lost: <code>F</code> → 0, <code>a</code> → 0.  Under
displacement control the most tensile force on the way (P_off, where dF/dδ = 0) is passed
before the pull-off at δ_c.  With <i>W</i> = 0 there are no jumps: contact starts and
ends at input 0.</li>
<li><b>Load control.</b> <code>F_applied</code> is the load on the sphere; in contact the
contact force <code>F</code> balances it.  A free sphere's position is not fixed by a dead
load, so out of contact <code>F</code>, <code>a</code> and <code>depth</code> are 0.  A
load below P_off pulls the sphere off; it touches again only when the load reaches 0.</li>
<li><b>Compliant support.</b> The support of stiffness <code>k_support</code> is displaced
by <code>z</code>; the force on the contact is <i>P</i> = <i>k</i> (<i>z</i> − <i>δ</i>), with
<i>δ</i> = <code>depth</code>.  Stiff supports tend to displacement control, soft ones to
load control.</li>
<li><b>Bookkeeping.</b> <code>events</code> counts jump-ins plus pull-offs;
<code>E_released</code> accumulates the energy released at the jumps;
<code>W_ext</code> = ∫F d(depth) is the external work, computed independently.  Over every
closed cycle the two increase by the same amount (the loop area).  In load control a dead
load would release unbounded energy at the pull-off, so the pull-off books the contact's
own separation energy at the pull-off depth instead, and that is <i>negative</i> for
ω &lt; 1.009 (−0.80 E<sub>s</sub> for JKR, E<sub>s</sub> = P<sub>s</sub>δ<sub>s</sub>):
<code>E_released</code> drops at such a pull-off.  Over the whole cycle it is positive
and equals <code>W_ext</code>.</li>
</ul>

<h2 id="stepping">Stepping: direct feedthrough and doStep</h2>
<p>Outputs are direct feedthrough: <code>fmi2GetReal</code> right after
<code>fmi2SetReal</code> of the active input returns the law's response to the new input
from the committed state, without changing it (computed when read, cached per input).
<code>fmi2DoStep</code> commits that input: a jump happens in the first step whose input
crosses the threshold, whatever the step size.  A master can therefore locate a jump by
bisection on the input with reads alone, then commit the last input before it.  The FMU
state (<code>canGetAndSetFMUstate</code>, <code>canSerializeFMUstate</code>) includes the
hidden hysteresis state.</p>

<h2 id="usage">Using it</h2>
<p>With its inputs at their start values — just out of contact: <code>delta</code> =
−10 nm, <code>F_applied</code> = −1 nN, <code>z</code> = −10 nm (a fresh
contact touches, and jumps in, at 0) — the default experiment stays out of contact and the
outputs are flat (F = a = 0, no event); drive <code>delta</code> through a cycle.  With fmpy's command line and an input file (CSV
with a <code>time</code> [s] column and a <code>delta</code> [m] column, linearly
interpolated; the contact_fmu repository ships
<code>demos/approach_retract_input.csv</code>, a cycle over the default experiment):</p>
<pre>fmpy simulate {esc(name)}.fmu --input-file approach_retract_input.csv \\
    --output-interval 1e-3 --output-file result.csv</pre>
<p>For co-simulation fmpy uses <code>--output-interval</code> (<code>output_interval</code>
of <code>simulate_fmu</code>) as the communication step; it ignores the step size.  fmpy
warns that the unused inputs <code>F_applied</code> and <code>z</code> are missing from the
file; they keep their start value 0.  A row of the result at time t<sub>k+1</sub> is the
response to the input applied at t<sub>k</sub>.</p>

<h2 id="bad-calls">Behaviour on bad calls</h2>
<ul>
<li><b>Invalid parameters</b> (a radius or shear modulus that is not positive, a negative
surface tension or work of adhesion, a Poisson ratio outside [0, 0.5], values outside the
law's verified range, a non-finite value, an unknown <code>control</code>): leaving
initialization mode (or an output read during it, which builds the law) fails, with a log
message (category error) that names the parameter,
e.g. <code>invalid parameter R: radius must be &gt; 0 (got -1.0 m)</code>; the call returns
<code>fmi2Fatal</code> (see below).</li>
<li><b>A parameter changed after initialization</b> (to a different value) is refused the
same way; setting the same value again is accepted.</li>
<li><b>A NaN or infinite input</b>: Real outputs read NaN and the Integer/Boolean outputs
report the committed state; <code>fmi2DoStep</code> returns <code>fmi2Discard</code> with a
message (<code>input delta must be finite (got nan); state unchanged</code>) and keeps the
state, so a later finite input continues from it.  An input beyond the law's representable
range (more than 10<sup>90</sup> of its scale) is treated alike, with a warning when read.</li>
<li><b>A value reference</b> that is not a variable of the called type (or not settable)
fails the call; the log lists the offending value references.  A set is all or nothing: a
call that fails sets none of its values.</li>
<li><b>A doStep the FMU cannot take</b> — before <code>fmi2ExitInitializationMode</code>,
after <code>fmi2Terminate</code>, with a step size that is not finite and &gt; 0, a
non-finite communication point or end <i>t</i> + <i>h</i>, or a communication time that
goes backwards — returns
<code>fmi2Discard</code> with a message at category error and changes nothing.</li>
<li><b><code>fmi2SetupExperiment</code> after <code>fmi2EnterInitializationMode</code></b>
fails (FMI allows it only before initialization) and leaves the clock as it was.</li>
<li><b>A corrupt FMU state</b> is refused as a whole by <code>fmi2SetFMUstate</code>
(<code>fmi2Fatal</code>; nothing of it is applied): any blob that is not a state this
instance can be in — unreadable, truncated, nested or longer than any state, a field
missing, unknown, of the wrong type or out of range (an Integer beyond 32 bits, a negative
radius, a value not finite) — with a message naming what is wrong.
<code>fmi2DeSerializeFMUstate</code> accepts any blob (it has no instance to report to).</li>
<li><b>A damaged table.</b> The β-table in <code>resources/</code> is loaded and verified
when the law is made (leaving initialization mode); its digest must be the one pinned in
the bundled code at build time, so any edit of it — even with its checksum recomputed —
makes <code>fmi2ExitInitializationMode</code> fail (<code>fmi2Fatal</code>) with a message
naming the file.</li>
<li><b>The event counter</b> <code>events</code> holds at most 2147483647 (an FMI
Integer): a step that would count one more jump is refused (<code>fmi2Discard</code>).</li>
<li><b>Log messages are printed as written.</b> FMI's logger takes each message as a
printf format; the FMU doubles every <code>%</code> in its messages (a user's
<code>control</code> string, a parameter value, an echoed FMU state), so that the importer
prints the text and reads no arguments.</li>
<li><b>A wrong GUID</b> cannot be refused: pythonfmu 0.7's <code>fmi2Instantiate</code>
neither compares it nor passes it to the slave.</li>
<li><b>pythonfmu 0.7's status mapping.</b> Every Python exception in the slave becomes
<code>fmi2Fatal</code> (the FMU logs the exception's message first, since pythonfmu loses
it); the FMI standard allows no further use of an instance after <code>fmi2Fatal</code>.
A refused <code>doStep</code> becomes <code>fmi2Discard</code> with
<code>fmi2GetBooleanStatus(fmi2Terminated)</code> = true, so masters such as fmpy's
<code>simulate_fmu</code> stop the run there.</li>
</ul>

<h2 id="limitations">Known limitations</h2>
<ul>
<li class="note"><b>Extraction path.</b> If the folder the FMU is extracted to contains a
non-ASCII character, <code>%</code> or <code>#</code>, pythonfmu 0.7's
<code>fmi2Instantiate</code> crashes.  Workaround: extract to a plain ASCII path, e.g.
<code>fmpy.extract(fmu, unzipdir="/tmp/contact_fmu")</code>, and load from that folder
(<code>FMU2Slave(unzipDirectory=...)</code>, or <code>fmpy simulate /tmp/contact_fmu</code>).</li>
<li><b>Host.</b> The FMU runs inside the importing process's Python interpreter
(<code>needsExecutionTool</code>), which must be <b>Python 3.9 or newer</b> with pythonfmu
installed (an older one is refused at <code>fmi2Instantiate</code> with a message saying
so); the bundled package needs only the standard library.
pythonfmu's binary does not link libpython: a host that is not itself Python must load
libpython first (e.g. <code>LD_PRELOAD</code>).</li>
<li><b>Exit of the host process.</b> pythonfmu 0.7's library writes into an already
destroyed object when the process exits, which corrupted the host's heap (an abort at exit
after the results were complete).  The FMU defuses it by running pythonfmu's own release
first, at exit, on live memory; Python and C hosts that return normally exit 0.  That
release is tied to each copy of the binary, so a copy the host closes (as
<code>fmpy.simulate_fmu</code> does with its fresh extraction on every call) is unmapped.</li>
<li><b>Co-simulation only</b> (pythonfmu 0.7 exports no Model Exchange); the FMU does not
interpolate inputs within a step.</li>
</ul>

<h2 id="reference">Reference</h2>
<p>{esc(PAPER)}, <a href="{doi}">doi:{PAPER_DOI}</a>.  Equation numbers on this page are the
paper's.</p>
</body>
</html>
"""
    return body.encode("utf-8")


# --- build --------------------------------------------------------------------------------------
def _output_path(output: str | os.PathLike | None, name: str) -> Path:
    if output is None:
        return Path.cwd() / f"{name}.fmu"
    out = Path(output)
    if out.is_dir() or out.suffix.lower() != ".fmu":
        if out.suffix and not out.is_dir():
            raise BuildError(f"output must be a folder or a .fmu file (got {out})")
        return out / f"{name}.fmu"
    return out


def build_fmu(output: str | os.PathLike | None = None, *, name: str = DEFAULT_NAME,
              package_dir: str | os.PathLike | None = None,
              data_dir: str | os.PathLike | None = None) -> Path:
    """Build the co-simulation FMU and return its path.

    Parameters
    ----------
    output : path, optional
        ``.fmu`` file to write, or an existing folder (the file is then ``<name>.fmu``).
        Default: ``./<name>.fmu``.  Parent folders are created.
    name : str
        Model name and FMI model identifier (a C identifier); default ``ContactFMU``.
    package_dir, data_dir : path, optional
        The ``contact_fmu`` package and tables to bundle; default: this installation.

    Returns
    -------
    Path
        The FMU written.
    """
    if not isinstance(name, str) or not _NAME_RE.fullmatch(name):
        raise BuildError(f"name must be a C identifier [A-Za-z_][A-Za-z0-9_]* (got {name!r})")
    out = _output_path(output, name)
    from pythonfmu import FmuBuilder

    with tempfile.TemporaryDirectory(prefix="contact_fmu_build_") as tmp:
        tmp = Path(tmp)
        src = tmp / "src"
        src.mkdir()
        bundle = stage_bundle(src, package_dir, data_dir)
        tag = build_tag(bundle, name)
        script = src / f"contact_fmu_slave_{tag}.py"
        script.write_text(render_slave(tag, name), encoding="utf-8")
        check_bundle_runs(script, src, tag)

        # pythonfmu imports the script from its folder and leaves both behind in sys.path and
        # sys.modules; undo that so a later load of the FMU imports its own extracted copy.
        saved_path = list(sys.path)
        try:
            raw = Path(FmuBuilder.build_FMU(
                script, dest=tmp / f"{name}.fmu", project_files=[bundle],
                canGetAndSetFMUstate=True, canSerializeFMUstate=True))
        finally:
            sys.path[:] = saved_path
            sys.modules.pop(script.stem, None)

        out.parent.mkdir(parents=True, exist_ok=True)
        partial = out.with_name(out.name + ".partial")
        icon = render_icon()
        with zipfile.ZipFile(raw) as zin, \
                zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                data = zin.read(item.filename)
                if item.filename == "modelDescription.xml":
                    data = patch_model_description(data, bundle_version(bundle))
                    docs = documentation_html(data, icon, tag)
                zout.writestr(item, data, compress_type=zipfile.ZIP_DEFLATED)
            for arcname, data in ((DOCUMENTATION_FILE, docs), (ICON_FILE, icon)):
                zout.writestr(_added_entry(arcname), data, compress_type=zipfile.ZIP_DEFLATED)
        os.replace(partial, out)
    return out

"""Build the contact-law FMU (FMI 2.0 co-simulation, pythonfmu) and patch its model description.

The build

1. stages a copy of the run-time part of the ``contact_fmu`` package — the law
   (``law/``), the tables' evaluator and the theory it uses (``tables.py``, ``theory.py``,
   ``_roots.py``), none of which imports NumPy — with its tables as ``data/``: the bundle
   the FMU runs on (the solver, the generator and the tools that build, drive or
   benchmark the FMU stay out);
2. rewrites the bundle's absolute references to ``contact_fmu`` into relative ones, so that
   it works when loaded under a private module name (the host may have another
   ``contact_fmu`` installed);
3. renders the slave script (:mod:`contact_fmu.fmu.slave`) with a unique module and class
   name derived from a hash of everything bundled, runs it on the staged bundle for a few
   steps (a bundle that cannot run fails the build), and lets pythonfmu package it;
4. rewrites ``modelDescription.xml``: units (UnitDefinitions with SI base-unit exponents),
   bounds, version, and a complete ModelStructure (Outputs and InitialUnknowns with their
   dependencies), which pythonfmu 0.7 does not write.

Only the standard library is imported at module level; pythonfmu is imported when building.
"""

from __future__ import annotations

import ast
import hashlib
import importlib.resources
import importlib.util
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
    relocate_bundle(bundle)
    return bundle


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
        with zipfile.ZipFile(raw) as zin, \
                zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                data = zin.read(item.filename)
                if item.filename == "modelDescription.xml":
                    data = patch_model_description(data, bundle_version(bundle))
                zout.writestr(item, data, compress_type=zipfile.ZIP_DEFLATED)
        os.replace(partial, out)
    return out

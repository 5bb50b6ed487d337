"""The pythonfmu slave: a thin FMI 2.0 co-simulation wrapper around :mod:`contact_fmu.law`.

No physics here.  The slave maps FMU variables to a :class:`~contact_fmu.law.ContactLaw`
(Hui et al. 2015 adhesive contact with substrate surface tension, SI units throughout):

* parameters ``R, mu, nu, sigma, W, control, k_support, jkr_fast_path`` build the law the
  first time it is needed (exiting initialization mode, or an output read during it);
* the active input (``delta``, ``F_applied`` or ``z``, chosen by ``control``) is the law's
  input x;
* outputs are direct feedthrough: they are the response ``law.respond(x)`` to the input
  currently set (computed on the first read, cached per input, never changing state);
* ``do_step`` commits the hysteresis state with ``law.advance(x)``.

Both return a law state that on the branch table is deferred (radius, force and depth
evaluated, stiffness and work when read), and a one-output getReal — the co-simulation
loop's usual call — reads it with ``law.reader(output)``; getReals of several outputs share
one whole ``law.output``.  Values are bit for bit those of ``law.peek`` / ``law.step``.

This file is both the module ``contact_fmu.fmu.slave`` (driven directly in tests, using the
host's ``contact_fmu``) and the template of the slave script inside a built FMU.  The build
(:mod:`contact_fmu.fmu.build`) rewrites the three marked lines below: it gives the class and
the module a per-build unique name and sets ``BUILD_TAG``, which makes the slave load the
law from the package copy bundled under ``resources/`` under a private module name — never
through ``import contact_fmu``, which in a host process may be another version.  Two builds
loaded in one process therefore each run their own code.

The file must stay importable as a top-level module: standard library and pythonfmu only,
no relative imports, and exactly one line ``class …(Fmi2Slave):`` — pythonfmu's binary
finds the slave class by matching that line in this file.

pythonfmu 0.7's ``findClass`` (run once per fmi2Instantiate, not on fmi2Reset) imports this
module, then executes the whole file *again* with the module's dict as globals and a fresh
dict as locals, only to learn the slave class's name; it then releases the module dict,
which it only borrowed, and leaks a list holding every class that execution defined (see
docs/pythonfmu-bugs.md).  The file detects that second execution (``globals() is not
locals()`` at module level, never true for an import) and (1) takes the one reference to
the module dict that findClass will drop, (2) at its end leaves in findClass's locals only
the module's own slave class, so that the leaked list keeps alive a class that lives anyway
instead of a fresh copy of it (about 66 kB per instantiation).
"""

from __future__ import annotations

import copy
import ctypes
import hashlib
import importlib
import importlib.util
import json
import math
import os
import struct
import sys
import threading
import weakref
from collections import deque, namedtuple
from pathlib import Path
from urllib.parse import unquote

#: The oldest Python the FMU runs in.  The host's interpreter runs the bundled law, which
#: needs 3.9 (math.gcd of many numbers: 3.8 fails with "gcd expected 2 arguments").
MIN_PYTHON = (3, 9)


def require_python(version=None) -> None:
    """Refuse, at instantiation, a host Python older than :data:`MIN_PYTHON` with a message
    that says so (pythonfmu reports the ImportError), instead of a TypeError later."""
    v = tuple(sys.version_info if version is None else version)
    if v[:2] < MIN_PYTHON:
        raise ImportError(
            f"the contact_fmu FMU (pythonfmu) runs in the host's Python, which must be "
            f"{MIN_PYTHON[0]}.{MIN_PYTHON[1]} or newer; this host runs Python "
            f"{'.'.join(str(p) for p in v[:3])}")


# First, before pythonfmu and anything else that may fail on an old Python.  (Only there can
# it raise, and there the module's import by findClass fails before findClass re-executes
# it, so the reference taken below for that re-execution is never missing.)
require_python()

from pythonfmu import (Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave,  # noqa: E402
                       Fmi2Variability, Integer, Real, String)
from pythonfmu.enums import Fmi2Status  # noqa: E402

if globals() is not locals():
    # pythonfmu's findClass is re-executing this file (see the module docstring) and will
    # Py_DECREF the module dict, which it only borrowed, once it is done: give it that
    # reference now, exactly once per findClass call.  (Here, before anything that could
    # raise: an extra reference only leaks the dict; a missing one frees a live dict.)
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))

# --- lines rewritten by the build (keep each on one line, exactly this form) ---------------
BUILD_TAG = ""  # empty: running from a source tree (tests); a built FMU has a unique tag
MODEL_NAME = "ContactFMU"
# -------------------------------------------------------------------------------------------

#: Folder under the FMU's resources/ that holds the bundled contact_fmu package.  The hyphen
#: keeps it from ever being importable by name from sys.path (pythonfmu puts resources/ first).
BUNDLE_DIR = "contact_fmu-bundle"

Var = namedtuple("Var", "name type causality unit start min max description")

#: The FMU interface, in value-reference order.  The build reads this table to write the
#: units, bounds and ModelStructure into modelDescription.xml.  Start values: a soft gel
#: (μ = 1 kPa, σ = 0.02 N/m) and a 100 µm sphere with weak adhesion, W/(μR) = 1e-3, so that
#: ω = σ/[(μR)^{2/3}(9πW/4)^{1/3}] ≈ 1.04 and the contact stays small-strain (a/R <= 0.2)
#: around zero load (the JKR zero-load radius alone is a/R = (9πW/(8μR))^{1/3} ≈ 0.15).
PARAMETERS = (
    Var("R", "Real", "parameter", "m", 1.0e-4, 1.0e-12, 1.0e3,
        "Radius of the rigid sphere (accepted 1e-12 ... 1e3 m)"),
    Var("mu", "Real", "parameter", "Pa", 1.0e3, 1.0e-6, 1.0e15,
        "Shear modulus of the elastic substrate (accepted 1e-6 ... 1e15 Pa)"),
    Var("nu", "Real", "parameter", "1", 0.5, 0.0, 0.5,
        "Poisson ratio of the substrate; nu < 0.5 uses mu/(2(1-nu)) (paper section 5)"),
    Var("sigma", "Real", "parameter", "N/m", 0.02, 0.0, 1.0e9,
        "Surface tension of the substrate (0 ... 1e9 N/m; 0 gives JKR)"),
    Var("W", "Real", "parameter", "J/m2", 1.0e-4, 0.0, 1.0e9,
        "Work of adhesion (0, the non-adhesive Hertz-like contact, or 1e-15 ... 1e9 J/m2)"),
    Var("control", "String", "parameter", None, "displacement", None, None,
        "Control mode: displacement (input delta), load (input F_applied) or "
        "compliant (input z, support of stiffness k_support)"),
    # FMI's min is inclusive: the smallest positive normal double stands for "> 0".
    Var("k_support", "Real", "parameter", "N/m", 0.1, sys.float_info.min, None,
        "Stiffness of the compliant support (> 0, within 1e-16 ... 1e16 times the contact's "
        "stiffness scale P_s/delta_s; used when control = compliant)"),
    Var("jkr_fast_path", "Boolean", "parameter", None, True, None, None,
        "Use the closed-form JKR law when sigma = 0 (switch off to exercise the general path)"),
)
#: Start values of the inputs: just out of contact, in every mode and for any parameters (a
#: fresh law touches, and jumps in, at delta = 0, F = 0 or z = 0), so that an FMU run with
#: its inputs left unconnected stays out of contact — no force, no event — rather than
#: adhering at a contact it was never driven into.
INPUTS = (
    Var("delta", "Real", "input", "m", -1.0e-8, None, None,
        "Imposed indentation, > 0 into the substrate (control = displacement; start -10 nm: "
        "just out of contact)"),
    Var("F_applied", "Real", "input", "N", -1.0e-9, None, None,
        "Applied load, > 0 pushes the sphere into the substrate (control = load; start -1 nN: "
        "out of contact)"),
    Var("z", "Real", "input", "m", -1.0e-8, None, None,
        "Displacement of the support, > 0 towards the substrate (control = compliant; start "
        "-10 nm: out of contact)"),
)
#: Outputs: (variable, LawOutput attribute).
OUTPUTS = (
    (Var("F", "Real", "output", "N", None, None, None,
         "Contact force, > 0 compressive (pushes the sphere into the substrate)"), "force"),
    (Var("a", "Real", "output", "m", None, None, None, "Contact radius"), "radius"),
    (Var("depth", "Real", "output", "m", None, None, None,
         "Indentation, > 0 into the substrate (equals delta in displacement control)"), "depth"),
    (Var("in_contact", "Boolean", "output", None, None, None, None,
         "True while the sphere is in adhesive contact"), "in_contact"),
    (Var("events", "Integer", "output", None, None, None, None,
         "Number of jump-ins and pull-offs so far"), "events"),
    (Var("k_contact", "Real", "output", "N/m", None, None, None,
         "Contact stiffness dF/d(depth) along the current branch (0 out of contact)"), "stiffness"),
    (Var("W_ext", "Real", "output", "J", None, None, None,
         "External work on the contact, integral of F d(depth)"), "external_work"),
    (Var("E_released", "Real", "output", "J", None, None, None,
         "Energy released at jump-ins and pull-offs so far (a load-controlled pull-off books "
         "the contact's own separation energy, which can be negative; over a closed cycle it "
         "equals W_ext)"), "energy_released"),
    (Var("omega", "Real", "output", "1", None, None, None,
         "Elasto-capillary number sigma/[(mu R)^(2/3) (9 pi W/4)^(1/3)], eq. (29a); +inf "
         "when W = 0 < sigma (no adhesion scale), 0 when sigma = 0"), "omega"),
    (Var("small_strain_ok", "Boolean", "output", None, None, None, None,
         "True while a/R <= 0.2 (the small-strain theory applies)"), "small_strain_ok"),
)

#: Which input drives the law in each control mode.
CONTROL_INPUT = {"displacement": "delta", "load": "F_applied", "compliant": "z"}
#: Position of each input's value in ``ContactFMUSlave._inputs`` (INPUTS order).
INPUT_INDEX = {v.name: i for i, v in enumerate(INPUTS)}
#: Law keyword (as named in its ValueError messages) -> FMU parameter name.
LAW_NAMES = {
    "radius": "R", "shear_modulus": "mu", "poisson_ratio": "nu", "surface_tension": "sigma",
    "work_of_adhesion": "W", "support_stiffness": "k_support", "control": "control",
}
# Discrete outputs of the initial state (out of contact, no events).  While the input is not
# finite there is no response: Real outputs are NaN, discrete ones report the committed state.
_INITIAL_STATE = {"in_contact": False, "events": 0, "small_strain_ok": True}

#: largest finite float: ``-_BIG <= v <= _BIG`` is a finiteness test (false for NaN)
_BIG = sys.float_info.max
_CONVERT = {"Real": float, "Integer": int, "Boolean": bool, "String": str}
_STATE_FORMAT = "contact_fmu-fmu-state-1"
_UNSET = object()
_CAUSALITY = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
              "output": Fmi2Causality.output}
_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}


def _printf_literal(text: str) -> str:
    """``text`` as a printf format that prints it unchanged (every ``%`` doubled)."""
    return text.replace("%", "%%")


def _printf_safe_exception(exc: BaseException) -> None:
    """Make the text pythonfmu logs for ``exc`` a printf format that prints it as it is.

    When an exception reaches pythonfmu 0.7 and nothing else has cleared it, pythonfmu logs
    ``"Fatal py exception encountered: ...\n" + repr(exc)`` through the importer's logger,
    where it is a printf format (see ``ContactFMUSlave.log``).  A builtin exception's repr
    is made of its arguments, so each argument whose repr holds a ``%`` is replaced by that
    text with every ``%`` doubled (a string argument keeps its own text).  Once per
    exception; the exception's type is kept.
    """
    if getattr(exc, "fmu_printf_safe", False):
        return
    args = exc.args
    if any("%" in repr(a) for a in args):
        exc.args = tuple(
            a if "%" not in repr(a) else _printf_literal(a if isinstance(a, str) else repr(a))
            for a in args)
    exc.fmu_printf_safe = True


#: Py_IncRef as a C-level callable (the GIL held, no bytecode run: no signal is handled
#: while it runs)
_INCREF = ctypes.PYFUNCTYPE(None, ctypes.py_object)(("Py_IncRef", ctypes.pythonapi))
#: References the slave adds for good once an exception has escaped it uncompensated (see
#: ``ContactFMUSlave.__del__``): each later one costs pythonfmu one of them.
_STANDING_CREDIT = 1024


def _add_references(objects, n: int = 1) -> None:
    """Add ``n`` references to each of ``objects``, in one C-level loop (all or none of them
    before a pending signal can raise KeyboardInterrupt)."""
    deque(map(_INCREF, [obj for obj in objects for _ in range(n)]), 0)


def _keep_alive_after_raise(slave) -> None:
    """Balance pythonfmu 0.7's extra releases when a Python call raises.

    Its C++ wrapper answers a Python exception with fmi2Fatal after releasing its references
    to the slave instance, its class and its log list — and releases them again in
    fmi2FreeInstance (and on every further exception), which frees live objects and crashes
    the host later.  One extra reference per exception makes those releases harmless; if the
    importer never frees the instance (the standard's rule after fmi2Fatal) it only leaks it.
    The three references are added together or not at all (an exception that escapes
    without them is caught by ``ContactFMUSlave.__del__``).
    """
    _add_references((slave, slave.__class__, slave.log_queue))


def _resources_dir(resources: str) -> Path:
    """The resources folder as a path (pythonfmu strips file:// but may leave %-escapes)."""
    path = Path(resources)
    if not path.exists() and Path(unquote(resources)).exists():
        path = Path(unquote(resources))
    return path


#: The exit-time releases scheduled in this process (see _schedule_pythonfmu_release): the
#: link-map handles of the loaded binaries that have one, and the resources folders that led
#: to one.  Both are valid only while the dynamic loader has unloaded nothing since they were
#: taken (a later copy may be loaded at a freed handle's address), so they are dropped when
#: its count of unloads moves; ``_EXIT_RELEASE_UNLOADS[0]`` is the count they were taken at.
_EXIT_RELEASE_SCHEDULED: set[int] = set()
_EXIT_RELEASE_RESOURCES: set[str] = set()
_EXIT_RELEASE_UNLOADS: list = [None]
#: handles of binaries pinned because their ``__dso_handle`` could not be found (fallback)
_EXIT_RELEASE_PINNED: set[int] = set()
_EXIT_RELEASE_LOCK = threading.Lock()


# No ctypes Structure or POINTER types here: findClass re-executes this file once per
# instantiation, and ctypes' type caches would keep every fresh copy of such a class alive.
# CFUNCTYPE of simple types is itself cached, so re-executing this line makes nothing new.
#: ``int (*)(struct dl_phdr_info *, size_t, void *)``, dl_iterate_phdr's callback
_PHDR_CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_size_t,
                                  ctypes.c_void_p)
#: ``struct dl_phdr_info`` (<link.h>, 64-bit) up to ``dlpi_subs``, the loader's count of
#: unloads: dlpi_addr, dlpi_name, dlpi_phdr, dlpi_phnum (padded), dlpi_adds, dlpi_subs
_PHDR_INFO = struct.Struct("<QQQH6xQQ")
_RTLD_DI_LINKMAP = 2
_PT_LOAD, _PF_W = 1, 2


#: the libc functions with their types, set up once per process (each ctypes.CDLL makes a
#: class of its own, so a CDLL per call would leave a class and its functions as garbage)
_LIBC: list = []


def _libc_functions():
    """dlopen, dlsym, dlclose, dlinfo, dl_iterate_phdr and __cxa_atexit with their types
    (dlinfo and dl_iterate_phdr None where the process does not have them: then the
    release falls back to pinning)."""
    if _LIBC:
        return _LIBC[0]
    libc = ctypes.CDLL(None)
    dlopen, dlsym, dlclose = libc.dlopen, libc.dlsym, libc.dlclose
    dlopen.restype, dlopen.argtypes = ctypes.c_void_p, [ctypes.c_char_p, ctypes.c_int]
    dlsym.restype, dlsym.argtypes = ctypes.c_void_p, [ctypes.c_void_p, ctypes.c_char_p]
    dlclose.restype, dlclose.argtypes = ctypes.c_int, [ctypes.c_void_p]
    dlinfo = getattr(libc, "dlinfo", None)
    if dlinfo is not None:
        dlinfo.restype = ctypes.c_int
        dlinfo.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p]
    iterate = getattr(libc, "dl_iterate_phdr", None)
    if iterate is not None:
        iterate.restype, iterate.argtypes = ctypes.c_int, [_PHDR_CALLBACK, ctypes.c_void_p]
    cxa_atexit = libc.__cxa_atexit
    cxa_atexit.restype = ctypes.c_int
    cxa_atexit.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    _LIBC.append((dlopen, dlsym, dlclose, dlinfo, iterate, cxa_atexit))
    return _LIBC[0]


def _loaded_objects(iterate, first_only: bool = False) -> list[tuple[int, int, int, int]]:
    """(dlpi_addr, dlpi_phdr, dlpi_phnum, dlpi_subs) of the loaded objects, in the loader's
    order (only the first if ``first_only``); dlpi_subs, the count of objects unloaded so
    far, is the same in all.  Empty where the layout read here (64-bit little-endian) does
    not apply."""
    found = []
    if iterate is None or ctypes.sizeof(ctypes.c_void_p) != 8 or sys.byteorder != "little":
        return found

    def visit(info, size, _data):
        if size >= _PHDR_INFO.size:
            addr, _name, phdr, phnum, _adds, subs = _PHDR_INFO.unpack(
                ctypes.string_at(info, _PHDR_INFO.size))
            found.append((addr, phdr, phnum, subs))
        return int(first_only)          # non-zero stops the iteration

    iterate(_PHDR_CALLBACK(visit), None)
    return found


def _loader_unloads(iterate) -> int | None:
    """The dynamic loader's count of objects unloaded so far (``dlpi_subs``), or None."""
    objects = _loaded_objects(iterate, first_only=True)
    return objects[0][3] if objects else None


def _writable_segments(iterate, base: int) -> list[tuple[int, int]]:
    """[start, end) of the writable PT_LOAD segments, as mapped, of the object at ``base``."""
    found = []
    for addr, phdr, phnum, _subs in _loaded_objects(iterate):
        if addr != base or not phdr:
            continue
        for i in range(phnum):       # Elf64_Phdr, 56 bytes
            p_type, p_flags, _off, p_vaddr, _pa, _fsz, p_memsz, _align = struct.unpack(
                "<IIQQQQQQ", ctypes.string_at(phdr + 56 * i, 56))
            if p_type == _PT_LOAD and p_flags & _PF_W:
                found.append((base + p_vaddr, base + p_vaddr + p_memsz))
    return found


def _elf_symbol_offset(path: bytes, name: bytes) -> int | None:
    """st_value of the first ``.symtab`` symbol ``name`` of a 64-bit little-endian ELF file.

    The ``.symtab`` (not the dynamic table) is searched, so it finds the local symbols of an
    unstripped build, such as ``__dso_handle``; None if the file has no such symbol.
    """
    with open(path, "rb") as f:
        head = f.read(64)
        if len(head) < 64 or head[:4] != b"\x7fELF" or head[4] != 2 or head[5] != 1:
            return None
        shoff, = struct.unpack_from("<Q", head, 0x28)
        shentsize, shnum = struct.unpack_from("<HH", head, 0x3A)
        if shentsize != 64 or not shoff or not shnum:
            return None
        f.seek(shoff)
        table = f.read(64 * shnum)
        sections = [struct.unpack_from("<IIQQQQIIQQ", table, 64 * i) for i in range(shnum)
                    if 64 * i + 64 <= len(table)]

        def read(section):
            f.seek(section[4])
            return f.read(section[5])

        for sec in sections:
            if sec[1] != 2 or sec[9] != 24 or sec[6] >= len(sections):    # SHT_SYMTAB
                continue
            strings, symbols = read(sections[sec[6]]), read(sec)
            for st_name, _info, _other, _shndx, st_value, _size in struct.iter_unpack(
                    "<IBBHQQ", symbols[:len(symbols) - len(symbols) % 24]):
                if strings[st_name:st_name + len(name) + 1] == name + b"\0":
                    return st_value
    return None


def _dso_handle(dlinfo, iterate, handle: int) -> int | None:
    """Address of the loaded object's ``__dso_handle``, the key glibc runs its handlers by.

    The C++ runtime registers each static destructor of a shared object with
    ``__cxa_atexit(fn, obj, &__dso_handle)``, and when the object is unloaded its
    ``__cxa_finalize(&__dso_handle)`` runs and drops exactly those handlers.  The symbol is
    local, so it is read from the file's ``.symtab``, and accepted only if the word there,
    in a writable segment of the mapped object, holds its own address (crtbegin's
    ``void *__dso_handle = &__dso_handle``).  None when that cannot be confirmed.
    """
    try:
        return _find_dso_handle(dlinfo, iterate, handle)
    except Exception:   # noqa: BLE001 -- unreadable file or layout: the caller falls back
        return None


def _find_dso_handle(dlinfo, iterate, handle: int) -> int | None:
    lm = ctypes.c_void_p()
    if dlinfo is None or ctypes.sizeof(lm) != 8 or sys.byteorder != "little":
        return None
    if dlinfo(handle, _RTLD_DI_LINKMAP, ctypes.byref(lm)) != 0 or not lm.value:
        return None
    # struct link_map (<link.h>) begins with l_addr (the load base) and l_name
    base, name = struct.unpack("<QQ", ctypes.string_at(lm.value, 16))
    path = ctypes.string_at(name) if name else b""
    offset = _elf_symbol_offset(path, b"__dso_handle") if path else None
    if offset is None:
        return None
    addr = base + offset
    if not any(lo <= addr and addr + 8 <= hi for lo, hi in _writable_segments(iterate, base)):
        return None
    return addr if ctypes.c_size_t.from_address(addr).value == addr else None


def _schedule_pythonfmu_release(resources: str | None) -> None:
    """Have this FMU binary's own release run before its destructors, at exit or unload.

    pythonfmu 0.7 keeps the embedded interpreter's state in a namespace-scope
    ``std::shared_ptr<PyState> pyState`` and releases it in ``finalizePythonInterpreter()``
    (``pyState = nullptr``), which its library destructor calls.  At process exit the
    shared_ptr's static destructor runs first (registered with __cxa_atexit when the
    library was loaded; it deletes the PyState, and with it finalizes Python if pythonfmu
    started it), and then the library destructor assigns to the destroyed shared_ptr and
    decrements a count inside the freed block: heap corruption that can abort a later
    free() (docs/pythonfmu-bugs.md).  exit() runs __cxa_atexit handlers last-registered
    first, so registering the exported ``finalizePythonInterpreter`` itself now, after the
    library was loaded, makes the release happen once, properly, before that destructor;
    both later calls then find an empty shared_ptr and do nothing.  Interpreter
    finalization thus comes before the C-level destructors of the libraries loaded since,
    as in any Python process.

    The handler is registered under the binary's own ``__dso_handle`` (:func:`_dso_handle`),
    like the binary's static destructors, so that it can never outlive its code: if the
    binary is unloaded (dlclose), its ``__cxa_finalize`` runs the handler then (harmless:
    at unload the library destructor has already released, in the right order) and drops
    it.  So nothing is pinned, and every fresh extraction (``fmpy.simulate_fmu`` extracts
    anew each call) is unmapped when the host closes it — except the first copy in a
    process, which glibc itself pins for its STB_GNU_UNIQUE symbols.  Only if
    ``__dso_handle`` cannot be found (a stripped build) is the binary pinned
    (RTLD_NODELETE) and the handler registered for exit() alone, as before.

    Linux only (pythonfmu's Windows library releases in DllMain before its destructors).
    Looks only at the already-loaded ``binaries/*/<model>.so`` of this FMU (RTLD_NOLOAD:
    nothing is loaded; the build's test instances find none) and does nothing if that is
    not a pythonfmu binary.  Once per loaded copy (again after the loader has unloaded
    anything, see ``_EXIT_RELEASE_SCHEDULED``); never raises.
    """
    if resources is None or not sys.platform.startswith("linux"):
        return
    try:
        with _EXIT_RELEASE_LOCK:
            _schedule_release_locked(resources)
    except Exception:   # noqa: BLE001 -- a missing guard must never fail the instantiation
        pass


def _schedule_release_locked(resources: str) -> None:
    dlopen, dlsym, dlclose, dlinfo, iterate, cxa_atexit = _libc_functions()
    unloads = _loader_unloads(iterate)
    if unloads is None or unloads != _EXIT_RELEASE_UNLOADS[0]:
        # something was unloaded since the records were taken: a handle may now be another
        # copy's (re-registering a binary that still has a handler only repeats a no-op)
        _EXIT_RELEASE_SCHEDULED.clear()
        _EXIT_RELEASE_RESOURCES.clear()
        _EXIT_RELEASE_PINNED.clear()
        _EXIT_RELEASE_UNLOADS[0] = unloads
    if resources in _EXIT_RELEASE_RESOURCES:
        return
    binaries = sorted((_resources_dir(resources).parent / "binaries").glob(f"*/{MODEL_NAME}.so"))
    for binary in binaries:
        path = os.fsencode(binary)
        handle = dlopen(path, os.RTLD_NOW | os.RTLD_NOLOAD)
        if not handle:
            continue                     # not loaded in this process (or loaded from a copy)
        try:
            release = dlsym(handle, b"finalizePythonInterpreter")
            if (handle not in _EXIT_RELEASE_SCHEDULED and release
                    and dlsym(handle, b"fmi2Instantiate")):
                dso = _dso_handle(dlinfo, iterate, handle)
                if dso is None:          # fallback: keep the code for the exit-time call
                    pin = dlopen(path, os.RTLD_NOW | os.RTLD_NOLOAD | os.RTLD_NODELETE)
                    if pin:
                        dlclose(pin)     # drops our reference only: the binary stays pinned
                        _EXIT_RELEASE_PINNED.add(handle)
                # void (*)(void) registered as void (*)(void *) with a NULL argument, as
                # glibc's own atexit() does; run at exit(), or at the binary's unload
                if (dso is not None or handle in _EXIT_RELEASE_PINNED) \
                        and cxa_atexit(release, None, dso) == 0:
                    _EXIT_RELEASE_SCHEDULED.add(handle)
            if handle in _EXIT_RELEASE_SCHEDULED:
                _EXIT_RELEASE_RESOURCES.add(resources)
        finally:
            dlclose(handle)              # drops our reference (taken by the NOLOAD dlopen)


_LOAD_LOCK = threading.RLock()


def _load_bundled_law(resources: str | None):
    """Return the law module this slave runs on.

    Built FMU: the package copy in ``resources/contact_fmu-bundle`` imported as
    ``_contact_fmu_<tag>_<dir hash>``; the per-folder suffix keeps instances extracted to
    different folders independent of each other's lifetime (fmpy deletes a folder when its
    instance is freed).  Entries whose folder has vanished are dropped first.  Source tree
    (``BUILD_TAG`` empty): the host's ``contact_fmu.law``.
    """
    if not BUILD_TAG:
        return importlib.import_module("contact_fmu.law")
    # Two instances initialised at once from different threads (a threaded co-simulation
    # master, a Dask worker with several threads) must not see the bundle half-imported.
    with _LOAD_LOCK:
        return _load_bundle(resources)


def _load_bundle(resources: str | None):
    if resources is None:
        raise RuntimeError("no resources folder: cannot locate the bundled contact_fmu package")
    bundle = (_resources_dir(resources) / BUNDLE_DIR).resolve()
    if not (bundle / "__init__.py").is_file():
        raise RuntimeError(f"bundled contact_fmu package not found in {bundle}")
    prefix = f"_contact_fmu_{BUILD_TAG}_"
    name = prefix + hashlib.sha1(str(bundle).encode()).hexdigest()[:10]
    law = sys.modules.get(name + ".law")
    if law is not None:
        return law
    for key in [k for k in sys.modules if k.startswith(prefix)]:
        root = sys.modules.get(key.split(".")[0])
        if root is None or not Path(root.__path__[0]).exists():
            del sys.modules[key]
    spec = importlib.util.spec_from_file_location(
        name, bundle / "__init__.py", submodule_search_locations=[str(bundle)])
    package = importlib.util.module_from_spec(spec)
    sys.modules[name] = package
    try:
        spec.loader.exec_module(package)
        return importlib.import_module(name + ".law")
    except BaseException:
        for key in [k for k in sys.modules if k == name or k.startswith(name + ".")]:
            del sys.modules[key]
        raise


def _check_tables(slave, law_module) -> None:
    """Load and verify the β-tables the law reads now, when a law is made (exiting
    initialization mode), not at the first step that needs them: a damaged table — one that
    fails its checksum, its layout checks or the digest pinned in the bundled code — is
    refused here with a message naming the file (fmi2Fatal).  Loaded once per process and
    bundle; later calls find the evaluator made."""
    package = law_module.__name__.rpartition(".")[0]
    tables = importlib.import_module(package + ".tables")
    try:
        tables.default_table()
    except tables.TableFileError as exc:
        slave._fail(f"{MODEL_NAME}: the bundled β-tables cannot be used: {exc}", RuntimeError)


# Accessor factories; `me` is a weak proxy of the slave (see ContactFMUSlave.__init__).
def _attribute_getter(me, name: str, type_name: str):
    convert = _CONVERT[type_name]
    return lambda: convert(getattr(me, name))


def _parameter_setter(me, name: str):
    def check(value):
        """Refuse (raise) a change of a parameter that is fixed after initialization."""
        if me._initialized and value != getattr(me, name):
            me._fail(f"parameter {name} is fixed after initialization "
                     f"(attempt to change it from {getattr(me, name)!r} to {value!r})",
                     RuntimeError)

    def set_parameter(value):
        check(value)
        if me._initialized:
            return     # re-setting the same value is harmless
        setattr(me, name, value)
        me._forget_law()    # rebuilt from the new values on next use
    set_parameter.check = check
    return set_parameter


def _input_getter(me, index: int):
    return lambda: float(me._inputs[index])


def _input_setter(me, index: int):
    def set_input(value):
        me._inputs[index] = value
    return set_input


def _output_getter(me, attr: str, type_name: str):
    if type_name == "Real":
        def get():
            out = me._response()
            return math.nan if out is None else getattr(out, attr)
    else:
        convert = _CONVERT[type_name]

        def get():
            out = me._response()
            if out is None:   # no response to a non-finite input: report the committed state
                out = me._committed()
                return _INITIAL_STATE[attr] if out is None else getattr(out, attr)
            return convert(getattr(out, attr))
    return get


class ContactFMUSlave(Fmi2Slave):
    """FMI 2.0 co-simulation slave exposing the adhesive contact law (see module docstring).

    Every method pythonfmu's binary calls is overridden here: the variable accessors use
    per-type lookup tables (cheaper than the generic ones), and any exception is logged with
    its message (pythonfmu's own report of it is lost) before it propagates as fmi2Fatal.
    """

    description = ("Rigid sphere on an elastic substrate with surface tension and adhesion "
                   "(Hui, Liu, Salez, Raphael & Jagota, Proc. R. Soc. A 2015): contact force law "
                   "with jump-in / pull-off hysteresis")
    author = "contact_fmu"
    license = "MIT"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=1.0e-3)

    def __init__(self, **kwargs):
        # Cheap and side-effect free: pythonfmu's build instantiates the class to write the
        # model description, and fmi2Reset re-instantiates it.  The law is built lazily.  (The
        # one side effect, inside a loaded FMU binary only: its exit-time release is
        # scheduled, once per binary.)
        super().__init__(**kwargs)
        self.modelName = MODEL_NAME
        _schedule_pythonfmu_release(self.resources)
        self._law = None            # ContactLaw, built from the parameters on first need
        self._initialized = False   # parameters are fixed once initialization mode is left
        self._xname = None          # name of the active input ...
        self._xi = None             # ... and its position in _inputs
        self._inputs = [float(v.start) for v in INPUTS]   # input values, INPUTS order
        self._cx = None             # input of the cached response ...
        self._cs = None             # ... the response state (LawState, maybe deferred) ...
        self._co = None             # ... and its LawOutput, made when first asked for
        self._last_x = None         # last committed input
        self._entered = False       # fmi2EnterInitializationMode was called
        self._terminated = False    # fmi2Terminate was called
        self._ready = False         # initialized and not terminated: doStep may step
        self._t_end = -math.inf     # end of the last step (first: the start time; -inf: none)
        self._h_last = 0.0          # size of the last step
        self._get = {t: {} for t in _TYPES}   # type -> value reference -> getter
        self._set = {t: {} for t in _TYPES}   # type -> value reference -> setter
        self._real_inputs = {}                # value reference -> position in _inputs
        self._real_outputs = {}               # value reference -> LawOutput attribute
        # Hot paths: the last one-element setReal of an input and getReal of a law output,
        # as [vr] lists (pythonfmu passes a fresh list each call; list == list is one C
        # compare) with the input position / LawOutput attribute they stand for.
        self._hot_set = self._hot_get = None
        self._hot_index = self._hot_attr = self._hot_read = None
        # The accessors reach the instance through a weak proxy: no reference cycle, so the
        # instance is freed as soon as the importer frees it, not at some later collection.
        me = weakref.proxy(self)
        for v in PARAMETERS:
            setattr(self, v.name, v.start)
            self._register(v, getter=_attribute_getter(me, v.name, v.type),
                           setter=_parameter_setter(me, v.name))
        for i, v in enumerate(INPUTS):
            vr = self._register(v, getter=_input_getter(me, i), setter=_input_setter(me, i))
            self._real_inputs[vr] = i
        for v, attr in OUTPUTS:
            getter = (lambda: me._omega()) if attr == "omega" else _output_getter(me, attr, v.type)
            vr = self._register(v, getter=getter)
            if v.type == "Real" and attr != "omega":
                self._real_outputs[vr] = attr

    # --- variables ---------------------------------------------------------------------------
    def _register(self, v: Var, getter, setter=None) -> int:
        kwargs = dict(causality=_CAUSALITY[v.causality], description=v.description,
                      getter=getter, setter=setter)
        if v.causality == "parameter":
            kwargs["variability"] = Fmi2Variability.fixed
        elif v.type in ("Integer", "Boolean"):
            kwargs["variability"] = Fmi2Variability.discrete
        var = _TYPES[v.type](v.name, **kwargs)
        self.register_variable(var)
        self._get[v.type][var.value_reference] = getter
        if setter is not None:
            self._set[v.type][var.value_reference] = setter
        return var.value_reference

    def _omega(self) -> float:
        return (self._law or self._make_law()).omega

    # pythonfmu's binary calls these with lists of value references.  Any exception is
    # reported by _raised() and propagates (pythonfmu turns it into fmi2Fatal).
    def get_real(self, vrs):
        try:
            # Hot path: the one law output read last time.  Only for a list (what pythonfmu
            # passes): an array's == would compare element-wise.
            if type(vrs) is list and vrs == self._hot_get:
                # _hot_get is set only once the law exists and cleared whenever it is
                # dropped or rebuilt (_forget_law, _make_law), so _xi and _hot_read (the
                # law's reader of that output) belong to the present law.
                x = self._inputs[self._xi]
                if x == self._cx:
                    st = self._cs
                elif -_BIG <= x <= _BIG:       # _state(), written out for a finite input
                    try:
                        st = self._law.respond(x)
                    except ValueError:
                        st = self._state()     # (reports the rejected input)
                    else:
                        self._cx, self._cs, self._co = x, st, None
                else:
                    st = None
                return [math.nan if st is None else self._hot_read(st, x)]
            # Law outputs share one response per call; others use their getter.
            outputs, out, attr = self._real_outputs, _UNSET, None
            values = []
            for vr in vrs:
                attr = outputs.get(vr)
                if attr is None:
                    values.append(self._get["Real"][vr]())
                else:
                    if out is _UNSET:
                        out = self._response()
                    values.append(math.nan if out is None else getattr(out, attr))
            if len(vrs) == 1 and attr is not None:
                self._hot_read = self._law.reader(attr)
                self._hot_get, self._hot_attr = list(vrs), attr
            return values
        except BaseException as exc:
            self._raised(exc, "Real", vrs)
            raise

    def get_integer(self, vrs):
        try:
            get = self._get["Integer"]
            return [get[vr]() for vr in vrs]
        except BaseException as exc:
            self._raised(exc, "Integer", vrs)
            raise

    def get_boolean(self, vrs):
        try:
            get = self._get["Boolean"]
            return [get[vr]() for vr in vrs]
        except BaseException as exc:
            self._raised(exc, "Boolean", vrs)
            raise

    def get_string(self, vrs):
        try:
            get = self._get["String"]
            return [get[vr]() for vr in vrs]
        except BaseException as exc:
            self._raised(exc, "String", vrs)
            raise

    # The setters are all or nothing: every value reference, every value's conversion and
    # every fixed-parameter check passes before the first value is set (a refused call,
    # fmi2Fatal, changes nothing).
    def set_real(self, vrs, values):
        try:
            if type(vrs) is list and vrs == self._hot_set:   # the input set last time
                for value in values:   # zip semantics: at most the first value
                    self._inputs[self._hot_index] = float(value)
                    break
                return
            inputs, put, i = self._real_inputs, self._set["Real"], None
            staged = [(vr, inputs.get(vr), float(value)) for vr, value in zip(vrs, values)]
            for vr, i, value in staged:
                if i is None:
                    put[vr].check(value)          # a parameter (KeyError: not settable)
            for vr, i, value in staged:
                if i is None:
                    put[vr](value)
                else:                             # an input
                    self._inputs[i] = value
            if len(vrs) == 1 and i is not None:
                self._hot_set, self._hot_index = list(vrs), i
        except BaseException as exc:
            self._raised(exc, "Real", vrs, "set")
            raise

    def set_integer(self, vrs, values):
        try:
            self._set_all("Integer", vrs, values, int)
        except BaseException as exc:
            self._raised(exc, "Integer", vrs, "set")
            raise

    def set_boolean(self, vrs, values):
        try:
            self._set_all("Boolean", vrs, values, bool)
        except BaseException as exc:
            self._raised(exc, "Boolean", vrs, "set")
            raise

    def set_string(self, vrs, values):
        try:
            self._set_all("String", vrs, values, str)
        except BaseException as exc:
            self._raised(exc, "String", vrs, "set")
            raise

    def _set_all(self, kind: str, vrs, values, convert) -> None:
        put = self._set[kind]
        staged = [(put[vr], convert(value)) for vr, value in zip(vrs, values)]
        for setter, value in staged:
            check = getattr(setter, "check", None)
            if check is not None:
                check(value)
        for setter, value in staged:
            setter(value)

    # --- errors ------------------------------------------------------------------------------
    def log(self, msg: str, status: Fmi2Status = Fmi2Status.ok, category: str | None = None,
            debug=None) -> None:
        """Queue ``msg`` for the importer's logger: the one place where the slave logs.

        FMI 2.0's ``fmi2CallbackLogger`` takes the message as a printf format (the standard's
        own example passes arguments after it) and pythonfmu passes the text on as that
        format; fmpy and libcosim both format it.  A ``%`` in the text (a user's control
        string, a parameter value, a state blob, a folder name) would make the host read
        arguments that were never passed: garbage, a crash, or with ``%n`` a write.  Every
        ``%`` is therefore doubled here, which the host's formatting turns back into one.
        """
        super().log(_printf_literal(str(msg)), status, category)

    def _fail(self, msg: str, kind=ValueError):
        """Log ``msg`` (the importer's only view of it) and raise ``kind(msg)``."""
        self.log(msg, Fmi2Status.error)
        exc = kind(msg)
        exc.fmu_logged = True
        try:
            raise exc
        finally:
            # This frame, in the exception's traceback, must not hold the exception: that
            # cycle would keep the instance alive until a collection, and an instance that
            # outlives pythonfmu's release of its log list is taken for one whose exception
            # escaped uncompensated (see __del__), and kept.
            del exc

    def _guard(self, call):
        """Run ``call``; on an exception report it (see _raised) and re-raise."""
        try:
            return call()
        except BaseException as exc:
            self._raised(exc)
            raise

    def _raised(self, exc: BaseException, kind: str | None = None, vrs=(), access="get"):
        """Keep pythonfmu's references valid (see _keep_alive_after_raise) and log an
        exception about to reach pythonfmu (which mostly loses its text).

        The references come first: anything after them may itself raise or be interrupted
        (a KeyboardInterrupt from Ctrl-C, a second one while logging), and an exception that
        leaves without them frees live objects.  Whatever then replaces ``exc`` reaches
        pythonfmu as the one exception they balance.
        """
        _keep_alive_after_raise(self)
        try:
            if isinstance(exc, KeyError) and kind is not None:
                table = self._get[kind] if access == "get" else self._set[kind]
                bad = [vr for vr in vrs if vr not in table]
                self.log(f"{access}{kind}: value references {bad} are not {kind} variables"
                         f"{' that can be set' if access == 'set' else ''}", Fmi2Status.error)
            elif not getattr(exc, "fmu_logged", False):
                self.log(f"{MODEL_NAME}: {type(exc).__name__}: {exc}", Fmi2Status.fatal)
        except Exception:   # noqa: BLE001 -- an unprintable exception still propagates
            pass
        _printf_safe_exception(exc)

    # --- interrupts at a call's first instruction --------------------------------------------
    def _get_log_queue(self):
        # pythonfmu takes its reference to the log list here, once per instance.
        self._queue_lent = True
        return self.log_queue

    def __del__(self):
        """Keep the instance alive if an exception escaped it without _raised.

        A signal that arrives while the host is in C (a Ctrl-C during fmpy's ctypes call)
        raises KeyboardInterrupt at the first instruction of the slave method pythonfmu
        calls next, before any ``try`` of it: pythonfmu then releases its references to the
        instance, its class and its log list uncompensated, and keeps using them.  Its
        releases come in the order class, instance, list; the escaped frame (in the
        exception's traceback) still holds the instance, which dies only when pythonfmu
        drops the exception, after the list.  In fmi2FreeInstance the instance dies before
        the list is released.  So an instance that dies while pythonfmu holds no reference
        to its list (the list's count: our dict, this local and getrefcount's argument)
        died of an escaped exception: it is resurrected with the reference pythonfmu will
        release at fmi2FreeInstance, and, since __del__ runs once per object, a standing
        credit for later escapes (the instance then lives on: a leak, only after a Fatal).
        """
        try:
            state = self.__dict__
            queue = state.get("log_queue")
            if state.get("_queue_lent") and queue is not None and sys.getrefcount(queue) <= 3:
                _add_references((self, self.__class__, queue), 1 + _STANDING_CREDIT)
        except BaseException:   # noqa: BLE001 -- a finalizer must not raise
            pass

    # --- the law -----------------------------------------------------------------------------
    def _make_law(self):
        law = self._new_law({v.name: getattr(self, v.name) for v in PARAMETERS})
        self._law = law
        self._xname = CONTROL_INPUT[self.control]
        self._xi = INPUT_INDEX[self._xname]
        self._cx = self._cs = self._co = None
        self._hot_get = None
        return law

    def _new_law(self, p: dict, context: str = ""):
        """A ContactLaw for the parameter values ``p`` (by FMU name), changing nothing here;
        invalid parameters or unusable bundled tables are refused with a message (that
        starts with ``context``)."""
        law_module = _load_bundled_law(self.resources)
        _check_tables(self, law_module)
        control = p["control"]
        if control not in CONTROL_INPUT:
            self._fail(f"{context}invalid parameter control: must be one of "
                       f"{', '.join(CONTROL_INPUT)} (got {control!r})")
        try:
            params = law_module.ContactParameters(
                radius=p["R"], shear_modulus=p["mu"], surface_tension=p["sigma"],
                work_of_adhesion=p["W"], poisson_ratio=p["nu"])
            law = law_module.ContactLaw(
                params, control=control,
                support_stiffness=p["k_support"] if control == "compliant" else None,
                jkr_fast_path=bool(p["jkr_fast_path"]))
        except ValueError as exc:
            text = str(exc)
            names = [fmu for law_name, fmu in LAW_NAMES.items() if law_name in text]
            where = f"parameter {names[0]}" if names else "parameters"
            self._fail(f"{context}invalid {where}: {text}")
        return law

    def _forget_law(self):
        """Drop the law (parameters changed or restored) and everything cached from it."""
        self._law = None
        self._cx = self._cs = self._co = None
        self._hot_get = None

    def _state(self):
        """The law's state for the current input (None if it is not finite); cached per
        input.  It may be deferred: read it through the law's readers."""
        law = self._law or self._make_law()
        x = self._inputs[self._xi]
        if x == self._cx:
            return self._cs
        if not math.isfinite(x):
            return None
        try:
            st = law.respond(x)
        except ValueError as exc:
            # An input the law rejects (e.g. beyond its representable range): no response,
            # like a non-finite one; doStep will refuse it.  Reported once per input value.
            self.log(f"input {self._xname} = {x!r}: {exc}", Fmi2Status.warning)
            st = None
        self._cx, self._cs, self._co = x, st, None
        return st

    def _response(self):
        """LawOutput for the current input (None if it is not finite); cached per input."""
        st = self._state()
        if st is None:
            return None
        out = self._co
        if out is None:
            out = self._co = self._law.output(st, self._cx)
        return out

    def _committed(self):
        """LawOutput of the committed state (None before the first step)."""
        if self._last_x is None:
            return None
        return (self._law or self._make_law()).peek(self._last_x)

    # --- FMI calls ---------------------------------------------------------------------------
    # What each refusal returns is decided in docs/fmu-status.md.  pythonfmu 0.7 can return
    # only fmi2OK, fmi2Discard (do_step returns False; it also sets fmi2Terminated) and
    # fmi2Fatal (any exception): a refused doStep is a Discard that changes nothing, its
    # message is logged at error category (libcosim shows no discard-category message).
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        try:
            if self._entered or self._initialized:
                # FMI 2.0 allows fmi2SetupExperiment only before initialization; later it
                # would reset the clock that the backwards-time check of doStep guards.
                self._fail(f"fmi2SetupExperiment refused: it must come before "
                           f"fmi2EnterInitializationMode (got startTime = {start_time!r} "
                           f"after it); the clock is unchanged (fmi2Reset starts afresh)",
                           RuntimeError)
            # The first doStep must not start before the start time.
            self._t_end = float(start_time) if math.isfinite(start_time) else -math.inf
            self._h_last = 0.0
        except BaseException as exc:
            self._raised(exc)
            raise

    def enter_initialization_mode(self):
        try:
            self._entered = True
        except BaseException as exc:
            self._raised(exc)
            raise

    def exit_initialization_mode(self):
        try:
            self._exit_initialization_mode()
        except BaseException as exc:
            self._raised(exc)
            raise

    def _exit_initialization_mode(self):
        law = self._law or self._make_law()
        self._initialized = True
        self._ready = not self._terminated
        package = sys.modules.get(law.__class__.__module__.split(".")[0])
        version = getattr(package, "__version__", "?")
        where = getattr(package, "__path__", ["?"])[0]
        self.log(f"{MODEL_NAME}: contact_fmu {version} loaded as "
                 f"{getattr(package, '__name__', '?')} from {where}; "
                 f"control = {self.control}, omega = {law.omega:.6g}", Fmi2Status.ok)

    def do_step(self, current_time: float, step_size: float) -> bool:
        try:
            # The usual step, with the checks of _do_step in one condition: initialized,
            # not terminated, h > 0, a finite end t + h (so h and t are finite too, with
            # t > -inf), t_end <= t (NaN fails each compare), a finite input; anything else
            # takes _do_step, which refuses it with a message (or accepts a t a rounding
            # error before t_end).
            law = self._law
            end = current_time + step_size
            if self._ready and law is not None and 0.0 < step_size and end <= _BIG \
                    and -_BIG <= current_time and self._t_end <= current_time:
                x = self._inputs[self._xi]
                if x == self._cx and law.commit(self._cs):   # the response just read
                    self._last_x = x
                    self._t_end, self._h_last = end, step_size
                    return True
                if -_BIG <= x <= _BIG:
                    try:
                        st = law.advance(x)
                    except ValueError:
                        return self._do_step(current_time, step_size)   # (refuses it)
                    self._cx, self._cs, self._co, self._last_x = x, st, None, x
                    self._t_end, self._h_last = end, step_size
                    return True
            return self._do_step(current_time, step_size)
        except BaseException as exc:
            self._raised(exc)
            raise

    def _refuse(self, current_time, why: str) -> bool:
        self.log(f"doStep at t = {current_time!r} refused: {why}; state unchanged (fmi2Discard)",
                 Fmi2Status.error)
        return False

    def _do_step(self, current_time: float, step_size: float) -> bool:
        if self._terminated:
            return self._refuse(current_time, "the instance is terminated (fmi2Terminate was "
                                "called; only fmi2Reset or fmi2FreeInstance may follow)")
        if not self._initialized:
            return self._refuse(current_time, "initialization is not complete (call "
                                "fmi2ExitInitializationMode first)")
        if not step_size > 0.0 or not math.isfinite(step_size):
            return self._refuse(current_time, f"communication step size must be finite and "
                                f"> 0 (got {step_size!r})")
        if not math.isfinite(current_time):
            return self._refuse(current_time, "communication point must be finite")
        if not math.isfinite(current_time + step_size):
            # The end of this step would be the next step's lower bound: an infinite one
            # would void the backwards-time check (inf - inf is NaN).
            return self._refuse(current_time, f"the step would end at t + h = "
                                f"{current_time + step_size!r} (h = {step_size!r}), beyond "
                                "the largest float")
        t_end = self._t_end
        if current_time < t_end - (1e-9 * self._h_last + 1e-12 * abs(t_end)):
            return self._refuse(current_time, f"communication time goes backwards (the "
                                f"previous step ended at t = {t_end!r}; restore an FMU state "
                                "to go back)")
        law = self._law or self._make_law()
        name = self._xname
        x = self._inputs[self._xi]
        if not math.isfinite(x):
            return self._refuse(current_time, f"input {name} must be finite (got {x})")
        try:
            st = law.advance(x)
        except ValueError as exc:
            return self._refuse(current_time, f"input {name}: {exc}")
        self._cx, self._cs, self._co, self._last_x = x, st, None, x
        self._t_end, self._h_last = current_time + step_size, step_size
        return True

    def terminate(self):
        try:
            self._terminated = True
            self._ready = False
        except BaseException as exc:
            self._raised(exc)
            raise

    # --- FMU state (fmi2Get/SetFMUstate, serialization) ---------------------------------------
    def _get_fmu_state(self) -> dict:
        """Everything needed to resume: parameters, inputs and the law's hidden state."""
        return self._guard(lambda: {
            "format": _STATE_FORMAT,
            "parameters": {v.name: getattr(self, v.name) for v in PARAMETERS},
            "inputs": {v.name: self._inputs[i] for i, v in enumerate(INPUTS)},
            "initialized": self._initialized,
            "last_input": self._last_x,
            "law": None if self._law is None else copy.deepcopy(self._law.get_state()),
        })

    def _set_fmu_state(self, state: dict) -> None:
        self._guard(lambda: self._restore(state))

    def _restore(self, state: dict) -> None:
        """Restore ``state`` completely or not at all: every field is checked (here and by
        the law's set_state) before anything changes; a refused state is logged and raised
        (fmi2Fatal) with the instance unchanged."""
        refused = "FMU state refused, the instance is unchanged: "
        try:
            params, inputs, initialized, last_x, law_state = _check_fmu_state(state)
        except ValueError as exc:
            self._fail(refused + str(exc))
        law = None
        if law_state is not None:
            same = self._law is not None and all(     # (bit for bit: -0.0 is not 0.0)
                getattr(self, k) == v and repr(getattr(self, k)) == repr(v)
                for k, v in params.items())
            # a law for the state's parameters, made aside (invalid ones are refused)
            law = self._law if same else self._new_law(params, context=refused)
            # the committed input is the law state's own (normalized as a step does)
            x_law = law_state.get("x")
            try:
                agree = (x_law is None if last_x is None else
                         isinstance(x_law, float) and x_law == law.normalized_input(last_x))
            except ValueError:
                agree = False
            if not agree:
                self._fail(f"{refused}last_input {last_x!r} is not the input of the law's "
                           f"state (x = {_brief(x_law)} input scales)")
            try:
                law.set_state(law_state)     # checks every field before it changes anything
            except ValueError as exc:
                self._fail(refused + str(exc))
        # accepted: from here on nothing can fail
        for k, v in params.items():
            setattr(self, k, v)
        if law is None:
            self._forget_law()    # captured before the law was built: rebuild lazily
        else:
            self._law = law
            self._xname = CONTROL_INPUT[params["control"]]
            self._xi = INPUT_INDEX[self._xname]
        self._inputs[:] = inputs
        self._initialized = initialized
        self._ready = initialized and not self._terminated
        self._last_x = last_x
        # A restored state sets the clock free: the master may resume it at any time (a
        # rewind, or a warm start of another instance); the time checks resume after its
        # first step.  (Time does not enter the quasi-static law.)
        self._t_end, self._h_last = -math.inf, 0.0
        self._cx = self._cs = self._co = None
        self._hot_get = None

    @staticmethod
    def _fmu_state_from_bytes(state: bytes):
        # Called on the class, with no instance to report to or to keep alive: an exception
        # here is fmi2Fatal with pythonfmu's references released, and the next call crashed
        # the host.  So nothing may escape: a blob that cannot be read (not UTF-8 JSON, too
        # long, nested too deep — json's RecursionError —, out of memory, even an interrupt)
        # becomes a marker that fmi2SetFMUstate refuses with its message.
        try:
            return _parse_state_blob(state)
        except BaseException as exc:  # noqa: BLE001 -- see above
            return _unreadable_state(f"{type(exc).__name__}: {_brief(exc)}")


#: Fields of an FMU state (``_get_fmu_state``), exactly
_STATE_KEYS = frozenset(("format", "parameters", "inputs", "initialized", "last_input", "law"))
#: A blob longer than this is refused unread (a real one is about 1 kB; only a control
#: string of that length, which no law accepts, would make one longer) ...
_STATE_MAX_BYTES = 1 << 20
#: ... and one nested deeper than this (a real one is 3 deep: state, law, fingerprint), before
#: anything recursive (repr, deepcopy, ==) walks it
_STATE_MAX_DEPTH = 6


def _brief(value) -> str:
    """A short repr of any value for a message that never fails: big ints (beyond the
    int-to-str limit), containers of more than 16 items and values whose repr fails (too
    deep) are described, not printed; at most 80 characters."""
    if type(value) is int and value.bit_length() > 128:
        return f"an integer of {value.bit_length()} bits"
    if isinstance(value, (list, dict, tuple, set)) and len(value) > 16:
        return f"a {type(value).__name__} of {len(value)} items"
    try:
        text = repr(value) if not isinstance(value, BaseException) else str(value)
    except Exception:   # noqa: BLE001 -- a value whose repr fails is described instead
        return f"a {type(value).__name__}"
    return text if len(text) <= 80 else text[:77] + "..."


def _unreadable_state(why: str) -> dict:
    return {"format": None, "error": f"cannot deserialize FMU state: {why}"}


def _too_deep(value, limit: int) -> bool:
    """Whether JSON data ``value`` nests lists/dicts more than ``limit`` deep (level by level,
    no recursion)."""
    level, depth = [value], 0
    while True:
        containers = [v for v in level if isinstance(v, (dict, list))]
        if not containers:
            return False
        depth += 1
        if depth > limit:
            return True
        level = [x for v in containers for x in (v.values() if isinstance(v, dict) else v)]


def _parse_state_blob(blob) -> dict:
    """The JSON document of a serialized FMU state, or an unreadable-state marker."""
    if not isinstance(blob, (bytes, bytearray, memoryview)):
        return _unreadable_state(f"a {type(blob).__name__}, not bytes")
    if len(blob) > _STATE_MAX_BYTES:
        return _unreadable_state(f"{len(blob)} bytes, more than an FMU state of this model "
                                 f"can have ({_STATE_MAX_BYTES})")
    try:
        doc = json.loads(bytes(blob).decode("utf-8"))
    except (ValueError, RecursionError) as exc:   # (UnicodeDecodeError is a ValueError)
        return _unreadable_state(_brief(exc))
    if _too_deep(doc, _STATE_MAX_DEPTH):
        return _unreadable_state(f"nested deeper than {_STATE_MAX_DEPTH} levels")
    return doc


def _state_real(where: str, value, finite: bool = False) -> float:
    """A JSON number as a float (a bool, a string or an int beyond float is refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where} must be a number (got {_brief(value)})")
    try:
        value = float(value)
    except OverflowError:
        raise ValueError(f"{where} must be finite (got {_brief(value)})") from None
    if finite and not -_BIG <= value <= _BIG:
        raise ValueError(f"{where} must be finite (got {value!r})")
    return value


#: the JSON type of a Boolean and a String variable's value in an FMU state
_STATE_TYPES = {"Boolean": (bool, "true or false"), "String": (str, "a string")}


def _check_fmu_state(state):
    """(parameters, inputs, initialized, last input, law state) of an FMU state, each field
    of the type and range the instance can hold; a ValueError naming the first that is not.
    The law state (a dict) is checked by the law's set_state."""
    if not isinstance(state, dict) or state.get("format") != _STATE_FORMAT:
        if isinstance(state, dict) and state.get("format") is None and "error" in state:
            error = state["error"]        # the marker of _fmu_state_from_bytes
            raise ValueError("not an FMU state of this model: "
                             + (error[:300] if type(error) is str else _brief(error)))
        what = (f"format {_brief(state.get('format'))}" if isinstance(state, dict)
                else _brief(state))
        raise ValueError(f"not an FMU state of this model ({what})")
    if _too_deep(state, _STATE_MAX_DEPTH):
        raise ValueError(f"not an FMU state of this model: nested deeper than "
                         f"{_STATE_MAX_DEPTH} levels")
    if set(state) != _STATE_KEYS:
        raise ValueError(f"not an FMU state of this model: fields "
                         f"{sorted(map(_brief, state))[:8]}, expected {sorted(_STATE_KEYS)}")
    groups = {}
    for group, variables in (("parameters", PARAMETERS), ("inputs", INPUTS)):
        values = state[group]
        names = [v.name for v in variables]
        if type(values) is not dict or set(values) != set(names):
            raise ValueError(f"{group} must be an object of exactly {', '.join(names)} "
                             f"(got {_brief(values)})")
        out = {}
        for v in variables:
            value, where = values[v.name], f"{group}.{v.name}"
            if v.type == "Real":
                out[v.name] = _state_real(where, value)
            else:
                kind, what = _STATE_TYPES[v.type]
                if type(value) is not kind:
                    raise ValueError(f"{where} must be {what} (got {_brief(value)})")
                out[v.name] = value
        groups[group] = out
    initialized, last_x, law = state["initialized"], state["last_input"], state["law"]
    if type(initialized) is not bool:
        raise ValueError(f"initialized must be true or false (got {_brief(initialized)})")
    if last_x is not None:
        last_x = _state_real("last_input", last_x, finite=True)
    if law is not None and type(law) is not dict:
        raise ValueError(f"law must be an object or null (got {_brief(law)})")
    # what an instance can be in: initialized, it has its law; it steps only then
    if (initialized or last_x is not None) and law is None:
        raise ValueError("an initialized (or stepped) state must hold the law's state")
    if last_x is not None and not initialized:
        raise ValueError("a state stepped before initialization is impossible")
    return (groups["parameters"], [groups["inputs"][v.name] for v in INPUTS], initialized,
            last_x, law)


def _findclass_locals(namespace: dict, module_globals: dict) -> None:
    """Reduce findClass's locals to the module's own slave class (see the module docstring).

    findClass keeps a list of every class it finds there (and so the class) for ever, and
    then takes the class it returns from the module, by name: that name must stay, bound to
    a subclass of Fmi2Slave.  Left unchanged if the module's class is not found.
    """
    own = {name: cls for name, cls in module_globals.items()
           if name in namespace and isinstance(cls, type) and issubclass(cls, Fmi2Slave)
           and cls is not Fmi2Slave and cls.__module__ == module_globals.get("__name__")}
    if own:
        namespace.clear()   # the fresh copies become garbage (collected with their cycles)
        namespace.update(own)


# Last statement: nothing after it may need a name from findClass's locals.
if globals() is not locals():
    _findclass_locals(locals(), globals())

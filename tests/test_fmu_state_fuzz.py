"""Fuzzing of FMU state blobs: any blob gives the documented status (docs/fmu-status.md).

The documented behaviour ("corrupt FMU state blob"): ``fmi2DeSerializeFMUstate`` never fails
(pythonfmu calls the class: a blob that cannot be read becomes a marker) and
``fmi2SetFMUstate`` either takes the state whole or refuses it — fmi2Fatal, an error message
``FMU state refused, the instance is unchanged: …`` and the instance exactly as before.  A
state it takes is one the instance can be in: it holds exactly what the blob said, every
output reads back with its type (an Integer within an FMI Integer, a radius >= 0), it
steps, and it round-trips into a fresh instance.

Blobs: real ones, captured over the life of instances in the three control modes (before
initialization, initialized, in contact on approach and on retraction, after pull-off,
with a NaN input; W = 0 and sigma = 0 too), and from them

* truncations and byte edits (flipped, inserted, deleted bytes);
* every field replaced by hostile values: integers beyond an FMI Integer or a float,
  negative and zero, non-finite, huge and tiny floats, other JSON types, containers and
  deep nesting;
* fields removed, fields added, objects replaced by other types;
* huge and deeply nested documents, non-UTF-8 bytes, not bytes at all.

Tier 1 drives the slave class in-process (every mutation); tier 2 the built FMU through
fmpy in a child process (a sample: a crash of the host would be a crash of that process,
reported here, not of the test session).  Mutations are drawn from a seeded generator, so
every run checks the same blobs.
"""

from __future__ import annotations

import json
import math
import random
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("pythonfmu")

from contact_fmu.fmu import slave as fmu_slave  # noqa: E402
from contact_fmu.fmu.slave import ContactFMUSlave  # noqa: E402
from contact_fmu.law import ContactParameters  # noqa: E402
from conftest import reference_law  # noqa: E402  (tests/ is on sys.path)

ROOT = Path(__file__).resolve().parent.parent
REFUSED = "FMU state refused, the instance is unchanged: "
INPUT = {"displacement": "delta", "load": "F_applied", "compliant": "z"}
INT_MIN, INT_MAX = -2 ** 31, 2 ** 31 - 1
REALS = [v.name for v, _ in fmu_slave.OUTPUTS if v.type == "Real"]
DISCRETE = {v.name: v.type for v, _ in fmu_slave.OUTPUTS if v.type != "Real"}

#: (control, parameters) of the instances whose states are captured
CONFIGS = (
    ("displacement", {}),
    ("load", {}),
    ("compliant", {"k_support": 0.1}),
    ("displacement", {"W": 0.0}),               # adhesionless: no jumps, contact for x > 0
    ("load", {"sigma": 0.0}),                   # JKR closed form
    ("compliant", {"W": 0.0, "k_support": 0.1}),
)

#: values put in place of a field: beyond an FMI Integer or a float, signs, non-finite,
#: extremes, other types, containers, nesting
HOSTILE = (10 ** 30, 2 ** 31, INT_MAX, INT_MIN - 1, 2 ** 63, 10 ** 400, -1, 0, 1, 7,
           True, False, None, "", "x", "%s%n%d", "none", "pull_off", [], {}, [1.0], {"a": 1},
           [[[[[[[[1]]]]]]]], {"a": {"b": {"c": {"d": {"e": {"f": {}}}}}}},
           1e308, -1e308, 5e-324, -5e-324, -0.0, -1.0, 0.5, 1.5, 1e90, -1e90, 1e91,
           math.nan, math.inf, -math.inf)

#: documents that are not states of this model, or not JSON, or not bytes
SPECIAL = (b"", b"null", b"[]", b"{}", b"0", b"NaN", b'"format"', b"\xff\xfe\x00",
           b"[" * 500 + b"]" * 500,                   # below json's recursion limit
           b"[" * 2000 + b"]" * 2000,                 # json: RecursionError
           b'{"a":' * 3000 + b"1" + b"}" * 3000,
           b"[" * 600000 + b"]" * 600000,             # longer than any state
           b"1" * 5000,                               # an int beyond the int-to-str limit
           b"\"" + b"x" * 2000000 + b"\"",           # (a JSON string, not a state)
           b'{"format": null, "error": ["%s"]}',      # a forged marker
           "a str, not bytes", None, 12345)


# --- instances and their states -----------------------------------------------------------
def input_scale(p: dict, control: str) -> float:
    cp = ContactParameters(radius=p["R"], shear_modulus=p["mu"], surface_tension=p["sigma"],
                           work_of_adhesion=p["W"], poisson_ratio=p["nu"])
    if p["W"] > 0.0:
        d, f = cp.delta_scale, cp.P_scale
    else:
        d, f = p["R"], 16.0 * cp.effective_shear_modulus * p["R"] ** 2 / 3.0
    return f if control == "load" else d


def new_slave(control="displacement", params=None, initialize=True):
    s = ContactFMUSlave(instance_name="fuzz", resources=None)
    s.vr = {v.name: vr for vr, v in s.vars.items()}
    s.control = control
    for name, value in (params or {}).items():
        s.set_real([s.vr[name]], [float(value)])
    s.set_string([s.vr["control"]], [control])
    s.setup_experiment(0.0, None, None)
    s.enter_initialization_mode()
    if initialize:
        s.exit_initialization_mode()
    s.t = 0.0
    return s


def step(s, x, h=1e-3) -> bool:
    s.set_real([s.vr[INPUT[s.control]]], [float(x)])
    ok = s.do_step(s.t, h)
    s.t += h
    return ok


def to_bytes(state) -> bytes:
    return ContactFMUSlave._fmu_state_to_bytes(state)


def real_blobs() -> list[tuple[str, bytes]]:
    """(label, blob) of states met in the life of instances in every CONFIG."""
    out = []
    for control, params in CONFIGS:
        p = {**{v.name: v.start for v in fmu_slave.PARAMETERS}, **params}
        s_in = input_scale(p, control)
        label = f"{control}{params}"
        s = new_slave(control, params, initialize=False)
        out.append((label + " before init", to_bytes(s._get_fmu_state())))
        s.exit_initialization_mode()
        out.append((label + " initialized", to_bytes(s._get_fmu_state())))
        ups = [-2.0, -0.5, 0.0, 0.7, 2.0]
        downs = [1.0, 0.0, -0.3, -0.8, -1.2, -2.0, -6.0]
        for k, x in enumerate(ups + downs):
            assert step(s, x * s_in)
            if k in (3, 7, 9, 11):      # in contact on approach, retraction, ..., off again
                out.append((f"{label} step {k}", to_bytes(s._get_fmu_state())))
        s.set_real([s.vr[INPUT[control]]], [math.nan])
        out.append((label + " NaN input", to_bytes(s._get_fmu_state())))
    return out


# --- mutations -------------------------------------------------------------------------------
def leaf_paths(doc, prefix=()):
    """Key paths of every value in the JSON document (containers included)."""
    for key, value in doc.items():
        yield prefix + (key,)
        if isinstance(value, dict):
            yield from leaf_paths(value, prefix + (key,))
        elif isinstance(value, list):
            for i in range(len(value)):
                yield prefix + (key, i)


def replaced(doc, path, value):
    new = json.loads(json.dumps(doc))
    target = new
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return new


def removed(doc, path):
    new = json.loads(json.dumps(doc))
    target = new
    for key in path[:-1]:
        target = target[key]
    del target[path[-1]]
    return new


def field_mutations(blob: bytes, rng: random.Random, per_path: int | None):
    """Documents with one field replaced (by each HOSTILE value, or ``per_path`` of them),
    removed, or a field added next to it."""
    doc = json.loads(blob)
    for path in leaf_paths(doc):
        values = HOSTILE if per_path is None else rng.sample(HOSTILE, per_path)
        for value in values:
            yield f"{path} = {value!r:.40}", json.dumps(replaced(doc, path, value)).encode()
        if isinstance(path[-1], str):
            yield f"del {path}", json.dumps(removed(doc, path)).encode()
            yield f"{path[:-1]} + extra", json.dumps(
                replaced(doc, path[:-1] + ("extra",), 0.0)).encode()


def byte_mutations(blob: bytes, rng: random.Random, n: int):
    """Truncations and single-byte edits."""
    cuts = sorted({0, 1, len(blob) - 1} | {rng.randrange(len(blob)) for _ in range(n)})
    for c in cuts:
        yield f"truncated at {c}", blob[:c]
    for _ in range(n):
        i = rng.randrange(len(blob))
        b = bytes([rng.randrange(256)])
        kind = rng.choice(("flip", "insert", "delete"))
        edit = {"flip": blob[:i] + b + blob[i + 1:], "insert": blob[:i] + b + blob[i:],
                "delete": blob[:i] + blob[i + 1:]}[kind]
        yield f"{kind} byte {i}", edit


#: the blobs whose every field gets every HOSTILE value: in contact on approach and on
#: retraction (hysteresis), W = 0 in contact
FULL = ("displacement{} step 3", "compliant{'k_support': 0.1} step 7",
        "displacement{'W': 0.0} step 3")


def mutations(blobs, seed=15, full=FULL, per_path=1, n_bytes=8):
    """(label, base blob, mutated blob): every HOSTILE value in every field of the blobs
    labelled ``full``, ``per_path`` random ones in the others, byte edits of all, SPECIAL."""
    rng = random.Random(seed)
    for label, blob in blobs:
        for what, bad in field_mutations(blob, rng, None if label in full else per_path):
            yield f"{label}: {what}", blob, bad
        for what, bad in byte_mutations(blob, rng, n_bytes):
            yield f"{label}: {what}", blob, bad
    for bad in SPECIAL:
        yield f"special {repr(bad)[:30]}", blobs[0][1], bad


# --- the invariants --------------------------------------------------------------------------
def same(a, b) -> bool:
    """JSON values equal, with NaN equal to NaN and an int equal to its nearest float."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if type(a) is not type(b):      # a Real given as a JSON int holds its nearest float
            a, b = float(a), float(b)
        return a == b or (a != a and b != b)
    return a == b


def snapshot(s) -> str:
    """Everything observable: the state and, once initialized, every output (json text: NaN
    compares).  (In initialization mode an output read builds the law from the parameters
    set so far, which may be invalid: that read is refused, docs/fmu-status.md.)"""
    outs = []
    if s._initialized:
        outs = s.get_real([s.vr[n] for n in REALS])
        outs += [s.get_integer([s.vr["events"]])[0]]
        outs += s.get_boolean([s.vr["in_contact"], s.vr["small_strain_ok"]])
    return json.dumps([s._get_fmu_state(), outs, s._t_end], sort_keys=True)


def check_outputs(s):
    """Every output reads back with its type; Integer within an FMI Integer; a >= 0."""
    reals = dict(zip(REALS, s.get_real([s.vr[n] for n in REALS])))
    assert all(type(v) is float for v in reals.values())
    assert not reals["a"] < 0.0
    (events,) = s.get_integer([s.vr["events"]])
    assert type(events) is int and 0 <= events <= INT_MAX
    flags = s.get_boolean([s.vr["in_contact"], s.vr["small_strain_ok"]])
    assert all(type(v) is bool for v in flags)
    return reals


def check_blob(s, base: bytes, blob, before: str | None = None) -> str:
    """Apply ``blob`` to the instance ``s`` (holding state ``base``, observed as ``before``):
    'refused' with the instance unchanged, or 'accepted' with a usable instance holding
    exactly that state.  Any other outcome fails.  ``s`` holds ``base`` again afterwards."""
    if before is None:
        before = snapshot(s)
    state = ContactFMUSlave._fmu_state_from_bytes(blob)        # never raises
    n_log = len(s.log_queue)
    try:
        s._set_fmu_state(state)
    except ValueError as exc:
        assert getattr(exc, "fmu_logged", False), exc
        msgs = [m for m in s.log_queue[n_log:] if m.status.name == "error"]
        assert msgs and msgs[-1].msg.startswith(REFUSED), [m.msg for m in msgs]
        assert snapshot(s) == before
        return "refused"
    # accepted: it holds exactly what the blob said, reads, round-trips and steps
    held = s._get_fmu_state()
    assert same(held, json.loads(blob)), (held, blob)
    fresh = new_slave(initialize=False)
    fresh._set_fmu_state(ContactFMUSlave._fmu_state_from_bytes(to_bytes(held)))
    assert snapshot(fresh) == snapshot(s)
    if s._initialized:
        check_outputs(s)
        events = s.get_integer([s.vr["events"]])[0]
        x = s._inputs[s._xi] if s._xi is not None else 0.0
        for k, f in enumerate((1.0, 0.5, -1.0, 2.0)):
            ok = step(s, x * f if math.isfinite(x) else 0.0)
            assert type(ok) is bool
            assert check_outputs(s) is not None
            assert s.get_integer([s.vr["events"]])[0] >= events
    s._set_fmu_state(ContactFMUSlave._fmu_state_from_bytes(base))
    return "accepted"


@pytest.fixture(scope="module")
def blobs():
    return real_blobs()


def test_real_states_round_trip_and_pass_every_check(blobs):
    """The checks refuse no state an instance was in (each config, each stage)."""
    for label, blob in blobs:
        s = new_slave(initialize=False)
        s._set_fmu_state(ContactFMUSlave._fmu_state_from_bytes(blob))
        assert to_bytes(s._get_fmu_state()) == blob, label


def test_the_reported_blobs_are_refused_and_leave_the_instance_usable(blobs):
    """The blobs of the report: deep nesting (json's RecursionError was fmi2Fatal in
    deSerialize, then a crash), events beyond an FMI Integer (a SystemError in the host's
    getInteger; -2^31 read back), a negative radius."""
    label, base = next((lb, b) for lb, b in blobs if lb.startswith("displacement{} step 3"))
    doc = json.loads(base)
    assert doc["law"]["in_contact"] and doc["law"]["events"] == 1
    s = new_slave()
    s._set_fmu_state(ContactFMUSlave._fmu_state_from_bytes(base))
    before = snapshot(s)
    for bad in (b"[" * 2000 + b"]" * 2000, json.dumps(replaced(doc, ("law", "events"), 10 ** 30)),
                json.dumps(replaced(doc, ("law", "events"), 2 ** 31)),
                json.dumps(replaced(doc, ("law", "a"), -1.0))):
        bad = bad.encode() if isinstance(bad, str) else bad
        assert check_blob(s, base, bad) == "refused"
    assert snapshot(s) == before
    assert s.log_queue[-1].msg.startswith(REFUSED) and "a must be >= 0" in s.log_queue[-1].msg


def test_fuzzed_blobs_give_the_documented_status(blobs):
    """Every mutation of every real blob, and the special documents: refused (unchanged)
    or accepted (a state the instance can be in).  Both outcomes occur."""
    counts = {"refused": 0, "accepted": 0}
    instances = {}
    for label, base, bad in mutations(blobs):
        if base not in instances:
            s = new_slave(initialize=False)
            s._set_fmu_state(ContactFMUSlave._fmu_state_from_bytes(base))
            instances[base] = s, snapshot(s)
        s, before = instances[base]
        try:
            counts[check_blob(s, base, bad, before)] += 1
        except AssertionError as exc:
            raise AssertionError(f"{label}: {exc}") from None
    assert counts["refused"] > 1000 and counts["accepted"] > 100, counts


# --- tier 2: the built FMU in fmpy, in a child process ------------------------------------------
_FMPY_FUZZ = r"""
import json, sys
sys.path[:0] = [sys.argv[2]]
import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE,
                       fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE)
from test_fmu_state_fuzz import REFUSED, mutations

fmu = sys.argv[1]
md = read_model_description(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
log = []
cb = fmi2CallbackFunctions()
cb.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, cat, msg: log.append(msg.decode()))
cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
f = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu),
              modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fuzz")
f.instantiate(callbacks=cb, loggingOn=True)
f.setupExperiment(startTime=0.0)
f.enterInitializationMode()
f.exitInitializationMode()
blobs, t = [], 0.0
for x in (-2e-7, 0.0, 3e-7, -5e-8):
    f.setReal([vr["delta"]], [x]); f.doStep(t, 1e-3); t += 1e-3
    st = f.getFMUstate()
    blobs.append((f"fmpy {len(blobs)}", bytes(f.serializeFMUstate(st))))
    f.freeFMUstate(st)
OUTS = [vr[n] for n in ("F", "a", "depth", "k_contact", "W_ext", "E_released")]

def observe():
    st = f.getFMUstate()
    b = bytes(f.serializeFMUstate(st))
    f.freeFMUstate(st)
    return b, repr(f.getReal(OUTS)), f.getInteger([vr["events"]]), f.getBoolean([vr["in_contact"]])

def restore(blob):
    st = f.deSerializeFMUstate(blob); f.setFMUstate(st); f.freeFMUstate(st)

out = {"refused": 0, "accepted": 0, "failures": []}
for k, (label, base, bad) in enumerate(mutations(blobs, seed=int(sys.argv[3]),
                                                 full=("fmpy 2",), per_path=2)):
    if k % 3 and not label.startswith("special"):
        continue                                       # a third of them, all special ones
    if not isinstance(bad, bytes):
        continue                                       # (fmpy passes only bytes)
    restore(base)
    before = observe()
    st = f.deSerializeFMUstate(bad)                    # OK for any blob
    n = len(log)
    try:
        f.setFMUstate(st)
    except FMICallException as exc:
        if exc.status != 4 or not any(m.startswith(REFUSED) for m in log[n:]):
            out["failures"].append([label, exc.status, log[n:]])
        elif observe() != before:
            out["failures"].append([label, "changed"])
        else:
            out["refused"] += 1
    else:
        o = observe()
        (events,) = o[2]
        if not 0 <= events < 2 ** 31:
            out["failures"].append([label, "events", events])
        out["accepted"] += 1
    f.freeFMUstate(st)
restore(blobs[1][1])                                   # just landed; go on from there
out["final"] = []
for x in (-5e-8, -1e-6):
    f.setReal([vr["delta"]], [x]); f.doStep(t, 1e-3); t += 1e-3
    out["final"].append(f.getReal(OUTS[:3]) + f.getInteger([vr["events"]]))
f.terminate(); f.freeInstance()
print(json.dumps(out))
"""


def test_fuzzed_blobs_in_fmpy_give_the_documented_status(built_fmu):
    pytest.importorskip("fmpy")
    res = subprocess.run([sys.executable, "-c", _FMPY_FUZZ, str(built_fmu),
                          str(ROOT / "tests"), "15"], cwd=ROOT, capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0, (res.returncode, res.stderr[-2000:])
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["failures"] == [], out["failures"][:5]
    assert out["refused"] > 100 and out["accepted"] > 10, out
    ref = reference_law()                 # the instance goes on as the law does
    for x in (-2e-7, 0.0):
        ref.step(x)
    assert out["final"] == [[o.force, o.radius, o.depth, o.events]
                            for o in (ref.step(-5e-8), ref.step(-1e-6))]
    assert out["final"][-1][-1] == 2      # (a pull-off)


# --- the law's own states ------------------------------------------------------------------------
def random_laws(rng: random.Random, n: int):
    """(law, input scale) over the three modes, both step paths, W = 0 and sigma = 0 too,
    support stiffnesses over 9 decades of the contact's."""
    from contact_fmu.law import ContactLaw
    for _ in range(n):
        W = rng.choice([1e-4, 1e-4, 0.0])
        sigma = rng.choice([0.0, 0.02, 2.0, 1e-6])
        p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=sigma,
                              work_of_adhesion=W)
        control = rng.choice(["displacement", "load", "compliant"])
        fmu = {"R": 1e-4, "mu": 1e3, "sigma": sigma, "W": W, "nu": 0.5}
        stiffness = input_scale(fmu, "load") / input_scale(fmu, "displacement")
        law = ContactLaw(p, control=control, branch_tables=rng.random() < 0.6,
                         support_stiffness=(10 ** rng.uniform(-6, 3) * stiffness
                                            if control == "compliant" else None))
        yield law, input_scale(fmu, control)


def test_every_state_a_law_passes_through_is_accepted():
    """No false refusal: on random walks (small steps, jumps to far inputs, back), every
    committed state restores into a fresh law, round-trips exactly and continues alike."""
    from contact_fmu.law import ContactLaw
    rng = random.Random(3)
    n_contact = 0
    for law, sc in random_laws(rng, 25):
        x = -2.0 * sc
        for _ in range(60):
            x = (sc * 10 ** rng.uniform(-3, 30) * rng.choice([1, -1]) if rng.random() < 0.1
                 else x + sc * rng.gauss(0.0, 0.7))
            law.step(x)
            saved = json.loads(json.dumps(law.get_state()))
            other = ContactLaw(law.params, control=law.control,
                               support_stiffness=law.support_stiffness,
                               branch_tables=law.branch_tables)
            other.set_state(saved)
            assert other.get_state() == saved
            nxt = x + sc * rng.gauss(0.0, 0.7)
            assert other.peek(nxt).as_dict() == law.peek(nxt).as_dict()
            n_contact += saved["in_contact"]
    assert n_contact > 300


def test_law_refuses_a_state_off_its_branch_and_keeps_its_own():
    """In contact, radius, force, depth, stiffness and work are those of the branch at the
    state's input: each nudged by 1e-9 (the stiffness 1e-7), or of another type, is refused,
    the law unchanged; a NumPy float naming the same value is accepted."""
    import numpy as np
    from contact_fmu.law import ContactLaw
    p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=0.02,
                          work_of_adhesion=1e-4)
    for control in ("displacement", "load", "compliant"):
        law = ContactLaw(p, control=control, support_stiffness=(
            0.3 * p.P_scale / p.delta_scale if control == "compliant" else None))
        sc = p.P_scale if control == "load" else p.delta_scale
        for x in (-1.0, 0.0, 1.3, 0.2):
            law.step(x * sc)
        good = law.get_state()
        assert good["in_contact"]
        for name in ("a", "P", "d", "S", "work"):
            nudge = 1e-7 if name == "S" else 1e-9     # (beyond each one's tolerance)
            for bad in (good[name] * (1.0 + nudge) + 1e-300, -good[name], str(good[name]),
                        True, None):
                with pytest.raises(ValueError, match="state"):
                    law.set_state(dict(good, **{name: bad}))
                assert law.get_state() == good
        law.set_state(dict(good, a=np.float64(good["a"])))
        assert law.get_state() == good


def test_the_event_counter_stops_at_an_fmi_integer():
    """A state may hold at most EVENTS_MAX events; a step that would count one more is
    refused (ValueError; the FMU: doStep Discard), never -2^31 or a host SystemError."""
    from contact_fmu.law import EVENTS_MAX
    from contact_fmu.law import ContactLaw
    assert EVENTS_MAX == INT_MAX
    p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=0.02,
                          work_of_adhesion=1e-4)
    law = ContactLaw(p)
    for x in (-1.0, 0.0, 1.0):
        law.step(x * p.delta_scale)
    full = dict(law.get_state(), events=EVENTS_MAX)
    law.set_state(full)
    assert law.step(0.5 * p.delta_scale).events == EVENTS_MAX      # along the branch: fine
    before = law.get_state()
    with pytest.raises(ValueError, match="event counter is full"):
        law.step(-10.0 * p.delta_scale)                            # a pull-off: one more
    assert law.get_state() == before
    with pytest.raises(ValueError, match="events"):
        law.set_state(dict(full, events=EVENTS_MAX + 1))
    # the FMU: restored with a full counter, the pull-off step is a refused doStep
    s = new_slave()
    state = s._get_fmu_state()
    step(s, 0.0)
    step(s, p.delta_scale)
    state = s._get_fmu_state()
    state["law"]["events"] = EVENTS_MAX
    s._set_fmu_state(state)
    assert not step(s, -10.0 * p.delta_scale)
    assert "event counter is full" in s.log_queue[-1].msg
    assert s.get_integer([s.vr["events"]]) == [EVENTS_MAX]
    assert s.get_boolean([s.vr["in_contact"]]) == [True]

"""Serialized FMU states of the native FMU (fmi2.c: fmi2SerializedFMUstateSize,
fmi2SerializeFMUstate, fmi2DeSerializeFMUstate), through fmpy.

- the blob: little-endian at fixed offsets, versioned, checksummed, the GUID, the law's own
  state blob (machine.c) inside, about 400 bytes (no branch table);
- a state serialized in one instance and restored in a fresh instance of another extracted
  copy continues bit for bit with the uninterrupted run, and with the Python law, on the FMU
  fuzz suite's walks (split after a step, with a response pending, or with an input set and
  not read), also where the restored instance must build branch-table chunks beyond the
  first that the original built before (or after) the state was taken; Model Exchange too;
- every flipped bit, truncation, extension, foreign blob, and every field changed behind a
  valid checksum that no instance could hold (a law state of another parameter set among
  them) is refused with fmi2Error and a logged message, the instance and a state passed to
  be overwritten unchanged; changes that make another state an instance can hold are taken
  whole (as tests/test_fmu_state_fuzz.py asks of the pythonfmu FMU).
"""

from __future__ import annotations

import math
import random
import struct

import pytest

pytest.importorskip("fmpy")

from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Model, FMU2Slave  # noqa: E402
from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from conftest import reference_law  # noqa: E402
from test_fmu_fuzz import INPUT, input_scale, parameter_sets, walks  # noqa: E402
from native_common import fuzz_inputs, host_pair, rows_after  # noqa: E402
from test_native_fmu import (SPECIAL, STATUS, Host, bits, law_row, native_fmu,  # noqa: E402,F401
                             same, settings_for)

#: the blob's fixed part (fmi2.c, "FMU state serialization"): tag, version, size, GUID,
#: nine flags, nine Reals, four inputs; then the law's blob, the control text, the checksum
HEAD = struct.Struct("<4sII40s9I9d4d")
LAW_AT, LAW_SIZE = HEAD.size, 180
CONTROL_AT = LAW_AT + LAW_SIZE
FLAGS = ("me", "phase", "event_mode", "jkr", "law", "committed", "peeked", "resp", "resp_ok")
REALS = ("R", "mu", "nu", "sigma", "W", "k_support", "delta", "F_applied", "z")
REFUSED = "fmi2DeSerializeFMUstate refused: "


def fnv1a(data: bytes) -> int:
    h = 14695981039346656037
    for b in data:
        h = ((h ^ b) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return h


def sealed(blob: bytes) -> bytes:
    """The blob with its checksum made valid again (and the law's inside, if any)."""
    b = bytearray(blob)
    law = bytes(b[LAW_AT:LAW_AT + LAW_SIZE])
    if law[:4] == b"CFLS":
        b[LAW_AT + LAW_SIZE - 8:LAW_AT + LAW_SIZE] = struct.pack("<Q", fnv1a(law[:-8]))
    b[-8:] = struct.pack("<Q", fnv1a(bytes(b[:-8])))
    return bytes(b)


def decode(blob: bytes) -> dict:
    v = HEAD.unpack_from(blob)
    n = struct.unpack_from("<I", blob, CONTROL_AT)[0]
    return {"tag": v[0], "version": v[1], "size": v[2], "guid": v[3].rstrip(b"\0"),
            **dict(zip(FLAGS, v[4:13])), **dict(zip(REALS, v[13:22])),
            "inputs": v[22:26], "law_blob": blob[LAW_AT:CONTROL_AT],
            "control": blob[CONTROL_AT + 4:CONTROL_AT + 4 + n],
            "checksum": struct.unpack_from("<Q", blob, len(blob) - 8)[0]}


def encode(d: dict) -> bytes:
    control = d["control"]
    head = HEAD.pack(d["tag"], d["version"], d["size"], d["guid"], *(d[k] for k in FLAGS),
                     *(d[k] for k in REALS), *d["inputs"])
    return sealed(head + d["law_blob"] + struct.pack("<I", len(control)) + control + b"\0" * 8)


def edited(blob: bytes, **changes) -> bytes:
    d = decode(blob)
    d.update(changes)
    if "control" in changes:
        d["size"] = HEAD.size + LAW_SIZE + 4 + len(d["control"]) + 8
    return encode(d)


# --- instances --------------------------------------------------------------------------------
def fresh(h: Host, kind=FMU2Slave) -> Host:
    """h with a newly instantiated (not initialized) instance of its extracted copy."""
    h.fmu.freeInstance()
    h.fmu = kind(guid=h.md.guid, unzipDirectory=h.dir,
                 modelIdentifier=h.md.coSimulation.modelIdentifier, instanceName="fresh")
    h.fmu.instantiate(callbacks=h.cb)
    h.messages.clear()
    return h


def blob_of(h: Host) -> bytes:
    s = h.fmu.getFMUstate()
    try:
        return bytes(h.fmu.serializeFMUstate(s))
    finally:
        h.fmu.freeFMUstate(s)


def restore(h: Host, blob: bytes) -> None:
    s = h.fmu.deSerializeFMUstate(blob)
    try:
        h.fmu.setFMUstate(s)
    finally:
        h.fmu.freeFMUstate(s)


@pytest.fixture(scope="module")
def pair(native_fmu):
    """Two hosts, each on its own extracted copy of the FMU."""
    yield from host_pair(Host, native_fmu)



# --- the blob ---------------------------------------------------------------------------------
def test_both_interfaces_say_they_serialize(native_fmu):
    from fmpy import read_model_description
    md = read_model_description(str(native_fmu))
    assert md.coSimulation.canSerializeFMUstate is True
    assert md.modelExchange.canSerializeFMUstate is True


def test_blob_is_little_endian_fixed_and_small(pair):
    a, _ = pair
    p = {"control": "compliant", "k_support": 0.25, "W": 2e-4}
    a.start(p)
    for x in (-1e-8, 2e-6, 1e-6):
        a.step(x)
    a.fmu.setReal(a.x_vr, [-3e-7])
    response = a.outputs()                     # a response pending at z = -3e-7
    blob = blob_of(a)
    d = decode(blob)
    assert (d["tag"], d["version"], d["size"]) == (b"CFFS", 1, len(blob))
    assert len(blob) == 384 + len(b"compliant") < 400      # no branch table in it
    assert d["guid"] == a.md.guid.encode() and d["control"] == b"compliant"
    assert d["checksum"] == fnv1a(blob[:-8])
    assert [d[k] for k in FLAGS] == [0, 2, 1, 1, 1, 1, 1, 1, 1]
    start = {v.name: v.start for v in a.md.modelVariables if v.name in REALS}
    expect = {**{k: float(v) for k, v in start.items()}, "k_support": 0.25, "W": 2e-4,
              "z": -3e-7}
    assert [bits(d[k]) for k in REALS] == [bits(expect[k]) for k in REALS]
    assert d["inputs"] == (-3e-7, -3e-7, -3e-7, 1e-6)       # peek, cache, its output's, commit
    assert d["law_blob"][:4] == b"CFLS" and struct.unpack_from("<I", d["law_blob"], 4) == (1,)
    # the bytes decode as written, re-encode to the same bytes, and restore as they were
    assert encode(d) == blob
    b = fresh(pair[1])
    restore(b, blob)
    b.x_vr = a.x_vr
    assert blob_of(b) == blob
    assert same(b.outputs(), response)


# --- restored, an instance goes on bit for bit ---------------------------------------------------
@settings_for(40)
@given(p=parameter_sets(), walk=walks,
       specials=st.lists(st.tuples(st.integers(0, 30), SPECIAL), max_size=2),
       where=st.integers(0, 40), how=st.sampled_from(["stepped", "read", "set"]))
def test_restored_in_another_copy_goes_on_bit_for_bit(pair, p, walk, specials, where, how):
    """Serialize after k steps of a fuzz walk (just stepped; the next input set and its
    response read; or set and not read), restore into a fresh instance of another extracted
    copy, and both go on alike, and as the law does (NaN/inf/far inputs refused alike)."""
    a, b = pair
    law, xs = fuzz_inputs(p, walk, specials)
    k = where % (len(xs) + 1)
    a.start(p)
    head = rows_after(a, xs[:k])
    pending = k < len(xs) and how != "stepped"
    if pending:
        a.fmu.setReal(a.x_vr, [xs[k]])
        if how == "read":
            a.outputs()
    blob = blob_of(a)
    fresh(b)
    restore(b, blob)
    b.x_vr = a.x_vr
    assert blob_of(b) == blob
    rest = xs[k:]
    if pending:          # the first move: doStep at the input already set
        first = []
        for h in (a, b):
            try:
                h.fmu.doStep(h.t, 1e-3)
                status = 0
            except FMICallException as exc:
                status = exc.status
            h.t += 1e-3
            first.append((status, [bits(v) for v in h.outputs()]))
        assert first[0] == first[1], xs[k]
        rest = xs[k + 1:]
    tail_a, tail_b = rows_after(a, rest), rows_after(b, rest)
    assert tail_a == tail_b
    # ... and the uninterrupted run is the law's
    for x, (status, row) in zip(xs, head + (first[:1] if pending else []) + tail_a):
        try:
            o = law.step(x)
        except ValueError:
            assert status == STATUS["discard"]
            continue
        assert status == 0 and same(row, law_row(law, o)), x


def chunks_after(native_core, p, xs):
    """The branch table's chunks built after the law runs the inputs xs (the FMU's law is
    this core's cf_Law)."""
    from test_native_machine import CLaw
    c = CLaw(native_core, {**{k: 1.0 for k in ("k_support",)}, "jkr_fast_path": True, **p})
    for x in xs:
        c.step(x)
    return c.tab.chunks


@pytest.mark.parametrize("control", ["displacement", "load", "compliant"])
def test_table_chunks_built_lazily_are_rebuilt_alike(pair, native_core, control):
    """A restored instance rebuilds its table from the parameters: from the first chunk up
    to the state's input at once, further chunks lazily later.  Taken high on the branch
    (many chunks built) or low (one), the restored instance goes on alike to inputs far up
    the branch (chunks built in the restored instance only) and down to the pull-off."""
    a, b = pair
    p = {"control": control, "R": 1e-4, "mu": 1e3, "nu": 0.5, "sigma": 0.02, "W": 1e-4,
         "k_support": 0.1}
    sc = input_scale(p, control)
    up = [u * sc for u in (-1.0, 0.0, 0.5, 3.0, 1e2, 1e4)]
    on = [u * sc for u in (1e6, 3e7, 1e3, 2.0, 0.1, -0.2, -5.0)]
    assert chunks_after(native_core, p, up[:3]) == 1
    assert chunks_after(native_core, p, up) >= 3
    assert chunks_after(native_core, p, up + on[:2]) > chunks_after(native_core, p, up)
    law = reference_law(control, **{k: v for k, v in p.items() if k != "control"})
    expect = [law_row(law, law.step(x)) for x in up + on]
    assert expect[-1][7] == 2                            # jumped in, pulled off
    for k in (3, len(up)):                               # taken low (1 chunk), high
        a.start(p)
        rows_after(a, up[:k])
        blob = blob_of(a)
        fresh(b)
        restore(b, blob)
        b.x_vr = a.x_vr
        tail_b = rows_after(b, (up + on)[k:])
        assert rows_after(a, (up + on)[k:]) == tail_b
        assert all(s == 0 and same(after, row) for (s, after), row
                   in zip(tail_b, expect[k:])), control


def test_model_exchange_state_goes_on_alike(native_fmu):
    """An ME state taken in Continuous-Time Mode restores into a fresh ME instance (of
    another copy): the same event indicators and the same jumps; into a CS instance it
    steps as CS (in Event Mode, as an in-memory state does)."""
    import ctypes
    me, other = Host(native_fmu, kind=FMU2Model), Host(native_fmu, kind=FMU2Model)
    cs = Host(native_fmu)
    try:
        me.start({"control": "load"})
        f = me.fmu
        xs = [-1e-9, 0.0, 5e-8, -2e-8, -4e-8, -1e-7, 3e-8]
        for x in xs[:3]:
            f.setReal(me.x_vr, [x])
            f.newDiscreteStates()
        f.enterContinuousTimeMode()
        blob = blob_of(me)
        assert decode(blob)["me"] == 1 and decode(blob)["event_mode"] == 0
        restore(fresh(other, FMU2Model), blob)
        other.x_vr = me.x_vr
        z = (ctypes.c_double * 2)()
        runs = []
        for h in (me, other):
            run = []
            for x in xs[3:]:
                h.fmu.setReal(h.x_vr, [x])
                h.fmu.fmi2GetEventIndicators(h.fmu.component, z, 2)
                h.fmu.enterEventMode()
                h.fmu.newDiscreteStates()
                h.fmu.enterContinuousTimeMode()
                run.append([bits(z[0])] + [bits(v) for v in h.outputs()])
            runs.append(run)
        assert runs[0] == runs[1]
        law = reference_law("load")
        expect = [law_row(law, law.step(x)) for x in xs][3:]
        assert all(same(r[1:], row) for r, row in zip(runs[0], expect))
        assert expect[-1][7] == 3                     # jump-in, pull-off, jump-in again
        restore(fresh(cs), blob)
        cs.x_vr = me.x_vr
        assert rows_after(cs, xs[3:])[-1][1] == runs[0][-1][1:]
    finally:
        for h in (me, other, cs):
            h.close()


# --- refusals ---------------------------------------------------------------------------------
def states(a: Host) -> dict[str, bytes]:
    """Real blobs: before initialization (a control text set), initialized, in contact with a
    response pending, after a pull-off, with a NaN input read, W = 0 in contact."""
    out = {}
    fresh(a)
    a.fmu.setupExperiment(startTime=0.0)
    a.fmu.setString([a.vr["control"]], ["%s stiff"])
    out["before init"] = blob_of(a)
    a.start({"control": "displacement"})
    out["initialized"] = blob_of(a)
    for x in (-1e-8, 0.0, 2e-6):
        a.step(x)
    a.fmu.setReal(a.x_vr, [1.5e-6])
    a.outputs()
    out["in contact, pending"] = blob_of(a)
    for x in (-1e-6, -2e-6):
        a.step(x)
    out["pulled off"] = blob_of(a)
    a.fmu.setReal(a.x_vr, [math.nan])
    a.outputs()
    out["NaN input"] = blob_of(a)
    a.start({"control": "load", "W": 0.0})
    a.step(1e-9)
    out["W = 0 in contact"] = blob_of(a)
    return out


@pytest.fixture(scope="module")
def blobs(pair):
    return states(pair[0])


def check_refused(h: Host, bad: bytes, before: bytes, overwrite=None) -> str:
    """bad is refused: fmi2Error, the message logged, h (and the state to overwrite, if any)
    unchanged.  Returns the message."""
    h.messages.clear()
    with pytest.raises(FMICallException) as info:
        h.fmu.deSerializeFMUstate(bad, overwrite)
    assert info.value.status == STATUS["error"]
    msgs = [m for s, c, m in h.messages if s == STATUS["error"] and c == "logStatusError"]
    assert len(msgs) == 1 and msgs[0].startswith(REFUSED) and "nothing was changed" in msgs[0]
    assert blob_of(h) == before
    return msgs[0]


def test_every_flipped_bit_truncation_and_extension_is_refused(pair, blobs):
    _, b = pair
    for label, blob in blobs.items():
        fresh(b)
        restore(b, blob)
        before = blob_of(b)
        assert before == blob, label
        held = b.fmu.getFMUstate()         # a state to overwrite: it stays as it was
        bads = [blob[:i] for i in range(len(blob))]
        bads += [blob + b"\0", blob + blob[-8:], blob + blob, b"\0" + blob]
        bads += [bytes(blob[:i] + bytes([blob[i] ^ (1 << j)]) + blob[i + 1:])
                 for i in range(len(blob)) for j in range(8)]
        for k, bad in enumerate(bads):
            check_refused(b, bad, before, held if k % 5 == 0 else None)
        b.fmu.setFMUstate(held)
        assert blob_of(b) == blob, label
        b.fmu.freeFMUstate(held)


def test_foreign_blobs_are_refused(pair, blobs):
    from contact_fmu.fmu.slave import ContactFMUSlave
    _, b = pair
    blob = blobs["in contact, pending"]
    py = ContactFMUSlave(instance_name="py")
    py_blob = ContactFMUSlave._fmu_state_to_bytes(py._get_fmu_state())
    d = decode(blob)
    other_guid = d["guid"].replace(b"-", b"_", 1)
    foreign = {
        "empty": b"", "a pythonfmu FMU state": py_blob,
        "the law's blob alone": d["law_blob"], "zeros": bytes(len(blob)),
        "random": bytes(random.Random(1).randrange(256) for _ in range(len(blob))),
        "another FMU's GUID": edited(blob, guid=other_guid),
        "version 2": edited(blob, version=2),
        "a wrong size": edited(blob, size=len(blob) + 1),
        "the tag of the law's blob": edited(blob, tag=b"CFLS"),
    }
    fresh(b)
    restore(b, blobs["initialized"])
    before = blob_of(b)
    seen = {label: check_refused(b, bad, before) for label, bad in foreign.items()}
    assert "another FMU" in seen["another FMU's GUID"]
    assert "version is not 1" in seen["version 2"]
    assert "checksum" not in seen["another FMU's GUID"]     # resealed: refused for its field


#: changes behind a valid checksum to fields no instance could hold, and what the refusal
#: names (blob label, changes, part of the message)
def tampered(blobs: dict, other_law: bytes, stepped_law: bytes):
    pend, init = blobs["in contact, pending"], blobs["initialized"]
    d, nan_d = decode(pend), decode(blobs["NaN input"])
    law = bytearray(d["law_blob"])
    nudged = law[:]
    at = 4 + 4 + 4 + 4 + 6 * 8 + 5 * 4 + 2 * 8           # the force P~ of LawState
    struct.pack_into("<d", nudged, at, struct.unpack_from("<d", law, at)[0] * (1 + 1e-9))
    many = law[:]
    struct.pack_into("<I", many, 4 + 4 + 4 + 4 + 6 * 8 + 3 * 4, 2 ** 31)
    assert struct.unpack_from("<I", law, 72) == (0,)          # no x_prev in the state ...
    stray = law[:]
    struct.pack_into("<d", stray, 156, 1.0)                  # ... but one written there
    cases = [(pend, {k: 2}, "neither 0 nor 1") for k in FLAGS if k != "phase"]
    cases += [
        (pend, {"phase": 4}, "phase"),
        (pend, {"law": 0}, "initialized but holds no law"),
        (pend, {"phase": 1}, "committed a step before initialization"),
        (pend, {"event_mode": 0}, "Co-Simulation state in Continuous-Time Mode"),
        (pend, {"resp_ok": 0, "peeked": 0, "inputs": (0.0, d["inputs"][1], 0.0,
                                                       d["inputs"][3])},
         "no response at an input where it has one"),
        (pend, {"inputs": (d["inputs"][0], 2 * d["inputs"][1], 2 * d["inputs"][2],
                           d["inputs"][3])}, "different inputs"),
        (pend, {"inputs": (2 * d["inputs"][0],) + d["inputs"][1:]}, "different inputs"),
        (pend, {"inputs": d["inputs"][:2] + (2 * d["inputs"][2], d["inputs"][3])},
         "different inputs"),
        (pend, {"inputs": d["inputs"][:3] + (2 * d["inputs"][3],)}, "committed output"),
        (pend, {"peeked": 0, "inputs": (0.0, d["inputs"][1], 3 * d["inputs"][2],
                                        d["inputs"][3])}, "cached response"),
        (pend, {"R": 2 * d["R"]}, "other parameters"),
        (pend, {"sigma": 0.0}, "other parameters"),
        (pend, {"control": b"load"}, "other parameters"),
        (pend, {"control": b"displace\0ent"}, "NUL"),
        (pend, {"control": b"stiff"}, "cannot be made"),
        (pend, {"mu": -1.0}, "invalid parameter mu"),
        (pend, {"law_blob": other_law}, "other parameters"),
        (pend, {"law_blob": bytes(nudged)}, "not the branch's"),
        (pend, {"law_blob": bytes(many)}, "events"),
        (pend, {"law_blob": bytes(LAW_SIZE)}, "not a ContactLaw state"),
        (pend, {"law_blob": bytes(stray)}, "x_prev is absent, so must be 0.0"),  # the core
        (init, {"law_blob": stepped_law}, "initial state without a committed step"),
        (init, {"committed": 1}, "committed output's input"),
        (blobs["before init"], {"peeked": 1}, "response without a law"),
        (blobs["before init"], {"resp_ok": 1}, "outside the response cache"),
        (blobs["before init"], {"inputs": (0.0, 1e-9, 0.0, 0.0)}, "flags say is absent"),
        (blobs["before init"], {"law_blob": init[LAW_AT:CONTROL_AT]}, "flags say is absent"),
        (blobs["NaN input"], {"resp_ok": 1, "inputs": (0.0, math.nan, math.nan,
                                                       nan_d["inputs"][3])}, "cached response"),
    ]
    return cases


def test_fields_no_instance_could_hold_are_refused(pair, blobs):
    """Behind a valid checksum: flags out of range, a phase, flags that contradict each
    other, cached inputs that are not the law's, parameters the law state does not belong to
    (another parameter set's law blob), a law state off the branch: each refused, naming
    what is wrong, and nothing changed."""
    a, b = pair
    a.start({"control": "displacement", "W": 3e-4})
    for x in (-1e-8, 0.0, 2e-6):
        a.step(x)
    other_law = decode(blob_of(a))["law_blob"]
    a.start({"control": "displacement"})
    a.step(2e-6)
    stepped_law = decode(blob_of(a))["law_blob"]
    fresh(b)
    restore(b, blobs["pulled off"])
    before = blob_of(b)
    for base, change, words in tampered(blobs, other_law, stepped_law):
        msg = check_refused(b, edited(base, **change), before)
        assert words in msg, (change, msg)


def test_other_states_an_instance_can_hold_are_taken_whole(pair, blobs, native_fmu):
    """A blob of another parameter set (the whole instance's) is a state of this FMU: taken,
    with its parameters; so are another input value and, before initialization, another
    control text.  Each restores exactly (its own blob again) and steps as a fresh instance
    with those settings does."""
    a, b = pair
    a.start({"control": "compliant", "W": 3e-4, "k_support": 0.5})
    a.step(-1e-8)
    other = blob_of(a)
    fresh(b)
    restore(b, blobs["in contact, pending"])
    for blob in (other, edited(blobs["in contact, pending"], delta=1e-6),
                 edited(blobs["before init"], control=b"load")):
        restore(b, blob)
        assert blob_of(b) == blob
    restore(b, other)
    b.x_vr = [b.vr["z"]]
    assert b.fmu.getReal([b.vr["W"], b.vr["k_support"]]) == [3e-4, 0.5]
    a.start({"control": "compliant", "W": 3e-4, "k_support": 0.5})
    a.step(-1e-8)
    xs = [2e-6, -1e-6, -4e-6]
    assert rows_after(a, xs) == rows_after(b, xs)


def test_resealed_random_edits_are_refused_or_held_exactly(pair, blobs):
    """As tests/test_fmu_state_fuzz.py asks of the pythonfmu FMU: random byte edits behind a
    valid checksum give either a refusal with nothing changed, or a state the instance then
    holds exactly (its blob is the edited blob) and can go on from (reset and run)."""
    _, b = pair
    rng = random.Random(16)
    counts = {"refused": 0, "held": 0}
    for label, blob in blobs.items():
        fresh(b)
        restore(b, blob)
        before = blob_of(b)
        for _ in range(150):
            bad = bytearray(blob)
            for _ in range(rng.choice((1, 1, 2))):
                bad[rng.randrange(12, len(blob) - 8)] = rng.randrange(256)
            bad = sealed(bytes(bad))
            if bad == blob:
                continue
            try:
                s = b.fmu.deSerializeFMUstate(bad)
            except FMICallException:
                check_refused(b, bad, before)
                counts["refused"] += 1
                continue
            b.fmu.setFMUstate(s)
            b.fmu.freeFMUstate(s)
            assert blob_of(b) == bad, label
            counts["held"] += 1
            b.start({})
            assert b.step(1e-6)[0] == 0
            restore(b, blob)
            assert blob_of(b) == before
    assert counts["refused"] > 500 and counts["held"] > 20, counts


def test_null_arguments_and_short_buffers_are_errors(pair):
    import ctypes
    a, _ = pair
    a.start({})
    f = a.fmu
    s = f.getFMUstate()
    try:
        need = ctypes.c_size_t()
        f.fmi2SerializedFMUstateSize(f.component, s, ctypes.byref(need))
        short = ctypes.create_string_buffer(need.value - 1)
        a.messages.clear()
        with pytest.raises(FMICallException):
            f.fmi2SerializeFMUstate(f.component, s, short, need.value - 1)
        assert "buffer holds" in a.messages[-1][2] and short.raw == bytes(need.value - 1)
        for call, args in (("fmi2SerializedFMUstateSize", (s, None)),
                           ("fmi2SerializeFMUstate", (s, None, need.value)),
                           ("fmi2DeSerializeFMUstate", (None, 10, ctypes.byref(ctypes.c_void_p())))):
            a.messages.clear()
            with pytest.raises(FMICallException):
                getattr(f, call)(f.component, *args)
            assert "NULL" in a.messages[-1][2]
    finally:
        f.freeFMUstate(s)

"""Serialized FMU states of the FMI 3.0 native FMU (fmi3SerializedFMUStateSize,
fmi3SerializeFMUState, fmi3DeserializeFMUState: fmu_common.c, shared with fmi2.c), through
fmpy's FMU3Slave / FMU3Model; test_native_fmu_state.py's tests, mirrored:

- the blob is the FMI 2.0 FMU's format (tag, version, size, the instantiation token, flags,
  Reals, inputs, the law's own blob, the control text, the checksum), about 400 bytes;
- a state serialized in one instance and restored in a fresh instance of another extracted
  copy continues bit for bit with the uninterrupted run, and with the Python law, on the FMU
  fuzz suite's walks (split after a step, with a response read, or with an input set and not
  read); Model Exchange too (a held response, the indicator, the jumps);
- every flipped bit, truncation and extension, and foreign blobs (the FMI 2.0 FMU's among
  them: another token) are refused with fmi3Error and a logged message, the instance and a
  state passed to be overwritten unchanged.
"""

from __future__ import annotations

import ctypes

import pytest

pytest.importorskip("fmpy")

from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi3 import FMU3Model, FMU3Slave  # noqa: E402
from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from conftest import reference_law  # noqa: E402
from test_fmu_fuzz import parameter_sets, walks  # noqa: E402
from native_common import fuzz_inputs, host_pair, rows_after  # noqa: E402
from test_native_fmi3 import Host, fmu3  # noqa: E402,F401
from test_native_fmu import native_fmu  # noqa: E402,F401
from test_native_fmu import SPECIAL, STATUS, bits, law_row, same, settings_for  # noqa: E402
from test_native_fmu_state import FLAGS, REALS, decode, encode, fnv1a  # noqa: E402

REFUSED = "fmi3DeserializeFMUState refused: "


def fresh(h: Host, kind=FMU3Slave) -> Host:
    """h with a newly instantiated (not initialized) instance of its extracted copy."""
    h.fmu.freeInstance()

    def log(env, status, category, message):
        h.messages.append((status, category.decode(), (message or b"").decode()))
    h.log = log                      # (kept alive as long as the instance)
    iface = h.md.coSimulation if kind is FMU3Slave else h.md.modelExchange
    h.fmu = kind(guid=h.md.instantiationToken, unzipDirectory=h.dir,
                 modelIdentifier=iface.modelIdentifier, instanceName="fresh")
    h.fmu.instantiate(logMessage=log)
    h.messages.clear()
    return h


def blob_of(h: Host) -> bytes:
    s = h.fmu.getFMUState()
    try:
        return bytes(h.fmu.serializeFMUState(s))
    finally:
        h.fmu.freeFMUState(s)


def restore(h: Host, blob: bytes) -> None:
    s = h.fmu.deserializeFMUState(blob)
    try:
        h.fmu.setFMUState(s)
    finally:
        h.fmu.freeFMUState(s)


@pytest.fixture(scope="module")
def pair(fmu3):
    """Two hosts, each on its own extracted copy of the FMI 3.0 FMU."""
    yield from host_pair(Host, fmu3)


# --- the blob ---------------------------------------------------------------------------------
def test_blob_is_the_fmi2_format_with_the_token(pair):
    a, b = pair
    p = {"control": "compliant", "k_support": 0.25, "W": 2e-4}
    a.start(p)
    for x in (-1e-8, 2e-6, 1e-6):
        a.step(x)
    a.fmu.setFloat64(a.x_vr, [-3e-7])
    response = a.outputs()                     # a response pending at z = -3e-7
    blob = blob_of(a)
    d = decode(blob)
    assert (d["tag"], d["version"], d["size"]) == (b"CFFS", 1, len(blob))
    assert len(blob) == 384 + len(b"compliant") < 400      # no branch table in it
    assert d["guid"] == a.md.instantiationToken.encode() and d["control"] == b"compliant"
    assert d["checksum"] == fnv1a(blob[:-8])
    assert [d[k] for k in FLAGS] == [0, 2, 1, 1, 1, 1, 1, 1, 1]
    assert bits(d["z"]) == bits(-3e-7) and bits(d["k_support"]) == bits(0.25)
    assert d["inputs"] == (-3e-7, -3e-7, -3e-7, 1e-6)       # peek, cache, its output's, commit
    assert encode(d) == blob
    fresh(b)
    restore(b, blob)
    b.x_vr = a.x_vr
    assert blob_of(b) == blob
    assert same(b.outputs(), response)


# --- restored, an instance goes on bit for bit ---------------------------------------------------
@settings_for(25)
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
        a.fmu.setFloat64(a.x_vr, [xs[k]])
        if how == "read":
            a.outputs()
    blob = blob_of(a)
    fresh(b)
    restore(b, blob)
    b.x_vr, b.t = a.x_vr, a.t
    assert blob_of(b) == blob
    rest = xs[k:]
    first = []
    if pending:          # the first move: doStep at the input already set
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
    for x, (status, row) in zip(xs, head + first[:1] + tail_a):
        try:
            o = law.step(x)
        except ValueError:
            assert status == STATUS["discard"]
            continue
        assert status == 0 and same(row, law_row(law, o)), x


def test_model_exchange_state_goes_on_alike(fmu3):
    """An ME state taken in Continuous-Time Mode with a held response (past the pull-off)
    restores into a fresh ME instance of another copy: the same outputs, the same event
    indicators and the same jumps, the law's."""
    me, other = Host(fmu3, kind=FMU3Model), Host(fmu3, kind=FMU3Model)
    try:
        me.start({"control": "load"})
        f = me.fmu
        xs = [-1e-9, 0.0, 5e-8, -2e-8, -4e-8, -1e-7, 3e-8]
        for x in xs[:3]:
            f.setFloat64(me.x_vr, [x])
            f.updateDiscreteStates()
        f.enterContinuousTimeMode()
        f.setFloat64(me.x_vr, [-1e-7])                 # past the pull-off: held
        held = me.outputs()
        blob = blob_of(me)
        assert decode(blob)["me"] == 1 and decode(blob)["event_mode"] == 0
        restore(fresh(other, FMU3Model), blob)
        other.x_vr = me.x_vr
        assert [bits(v) for v in other.outputs()] == [bits(v) for v in held]
        z = (ctypes.c_double * 2)()
        runs = []
        for h in (me, other):
            run = []
            for x in xs[3:]:
                h.fmu.setFloat64(h.x_vr, [x])
                h.fmu.getEventIndicators(z, 2)
                h.fmu.enterEventMode()
                h.fmu.updateDiscreteStates()
                h.fmu.enterContinuousTimeMode()
                run.append([bits(z[0])] + [bits(v) for v in h.outputs()])
            runs.append(run)
        assert runs[0] == runs[1]
        law = reference_law("load")
        expect = [law_row(law, law.step(x)) for x in xs][3:]
        assert all(same(r[1:], row) for r, row in zip(runs[0], expect))
        assert expect[-1][7] == 3                     # jump-in, pull-off, jump-in again
    finally:
        me.close()
        other.close()


# --- refusals ---------------------------------------------------------------------------------
def check_refused(h: Host, bad: bytes, before: bytes, overwrite=None) -> str:
    """bad is refused: fmi3Error, the message logged, h (and the state to overwrite, if any)
    unchanged.  Returns the message."""
    h.messages.clear()
    with pytest.raises(FMICallException) as info:
        h.fmu.deserializeFMUState(bad, overwrite)
    assert info.value.status == STATUS["error"]
    msgs = [m for s, c, m in h.messages if s == STATUS["error"] and c == "logStatusError"]
    assert len(msgs) == 1 and msgs[0].startswith(REFUSED) and "nothing was changed" in msgs[0]
    assert blob_of(h) == before
    return msgs[0]


def test_every_flipped_bit_truncation_and_extension_is_refused(pair):
    a, b = pair
    a.start({"control": "displacement"})
    for x in (-1e-8, 0.0, 2e-6):
        a.step(x)
    a.fmu.setFloat64(a.x_vr, [1.5e-6])
    a.outputs()
    blob = blob_of(a)                        # in contact, a response pending
    fresh(b)
    restore(b, blob)
    before = blob_of(b)
    assert before == blob
    held = b.fmu.getFMUState()               # a state to overwrite: it stays as it was
    bads = [blob[:i] for i in range(len(blob))]
    bads += [blob + b"\0", blob + blob[-8:], blob + blob, b"\0" + blob]
    bads += [bytes(blob[:i] + bytes([blob[i] ^ (1 << j)]) + blob[i + 1:])
             for i in range(len(blob)) for j in range(8)]
    for k, bad in enumerate(bads):
        check_refused(b, bad, before, held if k % 5 == 0 else None)
    b.fmu.setFMUState(held)
    assert blob_of(b) == blob
    b.fmu.freeFMUState(held)


def test_foreign_blobs_are_refused(pair, native_fmu):
    """Another FMU's states (the FMI 2.0 native FMU's: the same format, another token) and
    junk are refused for what they are; NULL arguments and short buffers are errors."""
    from test_native_fmu import Host as Host2
    from test_native_fmu_state import blob_of as blob2_of
    a, b = pair
    two = Host2(native_fmu)
    try:
        two.start({"control": "displacement"})
        two.step(-1e-8)
        fmi2_blob = blob2_of(two)
    finally:
        two.close()
    a.start({"control": "displacement"})
    a.step(-1e-8)
    blob = blob_of(a)
    assert len(fmi2_blob) == len(blob) and fmi2_blob != blob
    fresh(b)
    restore(b, blob)
    before = blob_of(b)
    msg = check_refused(b, fmi2_blob, before)
    assert "state of another FMU" in msg and b.md.instantiationToken in msg
    assert "not a serialized state" in check_refused(b, b"", before)
    assert "version is not 1" in check_refused(b, encode({**decode(blob), "version": 2}),
                                               before)
    # NULL arguments, a short buffer, a foreign state pointer: fmi3Error, nothing written
    f = b.fmu
    s = f.getFMUState()
    try:
        size = ctypes.c_size_t()
        f.fmi3SerializedFMUStateSize(f.component, s, ctypes.byref(size))
        assert size.value == len(blob)
        raw = ctypes.create_string_buffer(b"\x55" * len(blob))
        short = ctypes.cast(raw, ctypes.POINTER(ctypes.c_ubyte))
        calls = {"the state needs": lambda: f.fmi3SerializeFMUState(f.component, s, short,
                                                                    size.value - 1),
                 "fmi3SerializedFMUStateSize: NULL": lambda: f.fmi3SerializedFMUStateSize(
                     f.component, s, None),
                 "not an FMU state": lambda: f.fmi3SerializeFMUState(f.component, None, short,
                                                                     size.value),
                 "fmi3DeserializeFMUState: NULL": lambda: f.fmi3DeserializeFMUState(
                     f.component, None, 10, ctypes.byref(ctypes.c_void_p()))}
        for said, call in calls.items():
            b.messages.clear()
            with pytest.raises(FMICallException) as info:
                call()
            assert info.value.status == STATUS["error"]
            assert len(b.messages) == 1 and said in b.messages[0][2], (said, b.messages)
        assert raw.raw == b"\x55" * len(blob) + b"\0"
    finally:
        f.freeFMUState(s)
    assert blob_of(b) == before

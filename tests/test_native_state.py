"""The native state blob (cf_law_get_state / cf_law_set_state in machine.c) against
ContactLaw.get_state / set_state (law/machine.py, _checked_state).

A blob holds the same state as the Python's dict (field by field, by bits).  Every state a
law passes through on the FMU fuzz suite's walks restores into a fresh law, which then
continues bit for bit.  A tampered field (with a valid checksum) is refused exactly when
the Python refuses the same change to its dict.  A corrupt, truncated, foreign or absent
blob is refused with a message, and the law's state is unchanged.
"""

from __future__ import annotations

import ctypes
import math
import struct

import pytest
from hypothesis import given, settings, strategies as st

from contact_fmu.law.machine import EVENTS_MAX
from contact_fmu.native import ctypes_core as cc
from test_fmu_fuzz import inputs_of, make_law, parameter_sets, walks
from test_native_machine import CLaw, as_bits, py_step

byref = ctypes.byref
#: the blob's layout (machine.h): header, fingerprint, flags, doubles, checksum
LAYOUT = "<4sIII6d5I11dQ"
FLAGS = ("in_contact", "has_x", "has_x_prev", "events", "last_event")
DOUBLES = ("a", "x", "P", "d", "S", "Fp", "work", "released", "a_prev", "x_prev", "base")


@pytest.fixture(scope="module")
def core(native_core):
    return native_core                  # built once per session (tests/conftest.py)


def fnv1a(data: bytes) -> int:
    h = 14695981039346656037
    for b in data:
        h = ((h ^ b) * 1099511628211) % 2 ** 64
    return h


def get_blob(claw) -> bytes:
    buf = ctypes.create_string_buffer(cc.STATE_SIZE)
    assert claw.core.cf_law_get_state(byref(claw.law), buf, cc.STATE_SIZE) == cc.OK
    return buf.raw


def set_blob(claw, blob):
    msg = ctypes.create_string_buffer(cc.MESSAGE_SIZE)
    status = claw.core.cf_law_set_state(byref(claw.law), blob,
                                        len(blob) if blob is not None else 0, msg,
                                        cc.MESSAGE_SIZE)
    return status, msg.value.decode()


def decode(blob: bytes) -> dict:
    v = struct.unpack(LAYOUT, blob)
    assert v[0] == b"CFLS" and v[1:3] == (1, cc.STATE_SIZE) and v[-1] == fnv1a(blob[:-8])
    d = dict(zip(FLAGS, v[10:15]))
    d.update(zip(DOUBLES, v[15:26]))
    d["mode"], d["fingerprint"] = v[3], v[4:10]
    return d


def encode(d: dict) -> bytes:
    """A sealed blob of the fields d (the checksum recomputed)."""
    body = struct.pack(LAYOUT[:-1], b"CFLS", 1, cc.STATE_SIZE, d["mode"], *d["fingerprint"],
                       *(d[f] for f in FLAGS), *(d[f] for f in DOUBLES))
    return body + struct.pack("<Q", fnv1a(body))


def python_view(d: dict) -> dict:
    """The blob's fields as the Python's get_state dict names them."""
    return {"in_contact": bool(d["in_contact"]), "a": d["a"],
            "x": d["x"] if d["has_x"] else None, "P": d["P"], "d": d["d"], "S": d["S"],
            "Fp": d["Fp"], "work": d["work"], "released": d["released"], "events": d["events"],
            "last_event": cc.EVENTS[d["last_event"]], "a_prev": d["a_prev"],
            "x_prev": d["x_prev"] if d["has_x_prev"] else None, "base": d["base"]}


def bits_of(d):
    return {k: (v.hex() if type(v) is float else v) for k, v in d.items()}


@settings(max_examples=100, deadline=None)
@given(p=parameter_sets(), walk=walks)
def test_every_state_of_a_walk_is_the_pythons_and_restores(core, p, walk):
    """After every step: the blob holds the Python's get_state fields (by bits); it
    restores into a fresh law exactly when the Python's dict restores into a fresh
    ContactLaw, with the Python's message otherwise; and a restored law's next step equals the
    original's and the Python's."""
    law = make_law(p)
    xs = inputs_of(p, walk, law)
    claw = CLaw(core, p)
    for i, x in enumerate(xs):
        want = py_step(law, x)
        assert claw.step(x)[1] == want[1]
        blob = get_blob(claw)
        fields = python_view(decode(blob))
        ps = law.get_state()
        assert bits_of(fields) == bits_of({k: ps[k] for k in fields})
        fresh = CLaw(core, p)
        try:
            make_law(p).set_state(ps)
            python_msg = ""
        except ValueError as exc:
            python_msg = str(exc)
        status, msg = set_blob(fresh, blob)
        assert (status == cc.OK, msg) == (python_msg == "", python_msg)
        if status != cc.OK:
            RESTORE_REFUSED.append(python_msg)
            continue
        assert get_blob(fresh) == blob
        if i + 1 < len(xs):
            nxt = xs[i + 1]
            assert as_bits(fresh.step(nxt)[0]) == as_bits(CLaw.step(claw, nxt)[0]) == \
                as_bits(py_step(law, nxt)[0])


RESTORE_REFUSED: list = []


@pytest.mark.parametrize("control", ["displacement", "load", "compliant"])
@pytest.mark.parametrize("fast", [True, False])
def test_a_law_accepts_its_own_state_at_subnormal_inputs(core, control, fast):
    """As the Python (tests/test_law.py): at a subnormal input, force or depth the branch
    is known only to a few of its ulps, and both laws accepted a state they had just
    reported only at normal ones (R = μ = σ = 1, W = 0, ν = 0, no fast path, x = 5e-324:
    "state field S is not the branch's")."""
    for W in (0.0, 1e-3):
        p = dict(R=1.0, mu=1.0, nu=0.0, sigma=1.0, W=W, control=control,
                 jkr_fast_path=fast, k_support=1.0)
        for x in (5e-324, 1e-320, 1e-310, 2.5e-308, 1e-300):
            claw, law = CLaw(core, p), make_law(p)
            for xx in (1e-3, x):
                assert claw.step(xx)[1] == py_step(law, xx)[1]
            blob = get_blob(claw)
            status, msg = set_blob(claw, blob)
            assert status == cc.OK, (x, msg)
            law.set_state(law.get_state())
            assert get_blob(claw) == blob

#: a change to one field: (field, how); applied to the blob and to the Python's dict alike
changes = st.tuples(
    st.sampled_from(DOUBLES + ("in_contact", "events", "last_event")),
    st.one_of(st.sampled_from(["nan", "inf", "-inf", "neg", "zero", "none", "tiny", "huge"]),
              st.floats(-12.0, -1.0)))


def change(d: dict, py: dict, field: str, how):
    """Apply the change to the blob fields d and the Python dict py; False if it has no
    counterpart in one of them."""
    if field in ("in_contact",):
        d["in_contact"] = 1 - d["in_contact"]
        py["in_contact"] = not py["in_contact"]
        return True
    if field == "events":
        v = {"zero": 0, "huge": EVENTS_MAX, "neg": None}.get(how, d["events"] + 1)
        if v is None:
            return False
        d["events"] = py["events"] = v
        return True
    if field == "last_event":
        d["last_event"] = (d["last_event"] + 1) % 3
        py["last_event"] = cc.EVENTS[d["last_event"]]
        return True
    v = d[field]
    if how == "none":
        if field not in ("x", "x_prev"):
            return False
        flag = "has_" + field
        d[flag] = 1 - d[flag]
        if d[flag] == 0:
            d[field] = 0.0               # how the core writes an absent input
        py[field] = None if d[flag] == 0 else d[field]
        return True
    new = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "neg": -v - 1e-300,
           "zero": 0.0, "tiny": 5e-324, "huge": 1e300}.get(how) if isinstance(how, str) \
        else v * (1.0 + 10.0 ** how) + 10.0 ** how * 1e-300
    d[field] = new
    if field in ("x", "x_prev") and not d["has_" + field]:
        return False                     # no value in the Python's dict to change
    py[field] = new
    return True


@settings(max_examples=300, deadline=None)
@given(p=parameter_sets(), walk=walks, n=st.integers(0, 30), ch=changes)
def test_a_tampered_field_is_refused_exactly_when_the_python_refuses_it(core, p, walk, n, ch):
    law = make_law(p)
    xs = inputs_of(p, walk, law)[:n + 1]
    claw = CLaw(core, p)
    for x in xs:
        claw.step(x)
        py_step(law, x)
    blob = get_blob(claw)
    d = decode(blob)
    py = law.get_state()
    if not change(d, py, *ch):
        return
    bad = encode(d)
    try:
        law.set_state(py)
        python_refuses = None
    except ValueError as exc:
        python_refuses = str(exc)
    status, msg = set_blob(claw, bad)
    assert (status == cc.BAD_STATE) == (python_refuses is not None), (ch, python_refuses, msg)
    if status == cc.BAD_STATE:
        assert msg and get_blob(claw) == blob          # the law unchanged
        if ch[0] in DOUBLES and not ch[0].startswith("x"):
            # a number's refusal: the Python's text (its range checks and the branch's
            # values, quoted as repr); flags, counts and inputs are encoded otherwise
            assert msg == python_refuses, (ch, msg, python_refuses)
        else:
            assert msg.startswith("state ") and python_refuses.startswith("state ")
    else:
        assert get_blob(claw) == bad


def test_an_absent_input_with_a_value_is_refused(core):
    """The core writes an absent x / x_prev as +0.0; a blob (checksum valid) that says
    'absent' but carries other bits is not one it wrote, and is refused, changing nothing."""
    p = dict(R=1e-4, mu=1e3, nu=0.5, sigma=0.02, W=1e-4, control="displacement",
             jkr_fast_path=True)
    claw = CLaw(core, p)
    claw.step(-1e-9)                     # out of contact: x present, x_prev absent
    blob = get_blob(claw)
    d = decode(blob)
    assert d["has_x"] == 1 and d["has_x_prev"] == 0 and d["x_prev"] == 0.0
    for field, value in (("x", -1e-9), ("x", -0.0), ("x_prev", 5e-324), ("x_prev", -0.0)):
        e = dict(d)
        e["has_" + field] = 0
        e[field] = value
        status, msg = set_blob(claw, encode(e))
        assert status == cc.BAD_STATE and f"state field {field} is absent" in msg, msg
        assert get_blob(claw) == blob
    e = dict(d, has_x=0, x=0.0)          # the canonical absent x is a state like any other
    status, msg = set_blob(claw, encode(e))
    assert status == cc.OK, msg
    assert get_blob(claw) == encode(e)


def test_corrupt_truncated_foreign_and_absent_blobs_are_refused_and_change_nothing(core):
    p = dict(R=1e-4, mu=1e3, nu=0.5, sigma=0.02, W=1e-4, control="compliant",
             jkr_fast_path=True, k_support=10.0)
    claw = CLaw(core, p)
    for x in (1e-6, 2e-6, -1e-9):
        claw.step(x)
    claw.step(1e-6)
    blob = get_blob(claw)
    before = blob
    for i in range(len(blob)):                # every byte, one bit flipped
        for bit in (0, 7):
            bad = bytearray(blob)
            bad[i] ^= 1 << bit
            status, msg = set_blob(claw, bytes(bad))
            assert status == cc.BAD_STATE and msg, i
            assert get_blob(claw) == before
    for bad in (blob[:-1], blob + b"\0", b"", b"CFLS" + b"\0" * (cc.STATE_SIZE - 4)):
        status, msg = set_blob(claw, bad)
        assert status == cc.BAD_STATE and msg
    assert set_blob(claw, None)[0] == cc.BAD_STATE
    other = CLaw(core, dict(p, k_support=10.000000000000002))   # one ulp of k apart
    status, msg = set_blob(other, blob)
    assert (status, msg) == (cc.BAD_STATE, "state belongs to a law with other parameters "
                                           "or control")
    assert get_blob(claw) == before
    small = ctypes.create_string_buffer(cc.STATE_SIZE - 1)
    assert core.cf_law_get_state(byref(claw.law), small, cc.STATE_SIZE - 1) == cc.BAD_STATE
    assert core.cf_law_get_state(byref(claw.law), None, cc.STATE_SIZE) == cc.BAD_STATE

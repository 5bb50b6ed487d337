"""Tier 1: the pythonfmu slave class driven directly, in-process (no FMU binary).

The reference is the law itself (contact_fmu.law), stepped alongside: the FMU layer adds no
physics, so its outputs must equal the law's bit for bit.
"""

from __future__ import annotations

import importlib.util
import json
import math
import sys

import numpy as np
import pytest

pytest.importorskip("pythonfmu")

from contact_fmu.fmu import build as fmu_build  # noqa: E402
from contact_fmu.fmu import slave as fmu_slave  # noqa: E402
from contact_fmu.fmu.slave import ContactFMUSlave  # noqa: E402
from contact_fmu.law import ContactLaw, ContactParameters  # noqa: E402
from conftest import reference_law  # noqa: E402  (tests/ is on sys.path)

REALS = ("F", "a", "depth", "k_contact", "W_ext", "E_released", "omega")
DISCRETE = ("in_contact", "events", "small_strain_ok")
ATTR = {v.name: attr for v, attr in fmu_slave.OUTPUTS}
DEFAULTS = {v.name: v.start for v in fmu_slave.PARAMETERS}


def make_slave(cls=ContactFMUSlave, resources=None, **params):
    s = cls(instance_name="t", resources=resources)
    s.vr = {v.name: vr for vr, v in s.vars.items()}
    for name, value in params.items():
        set_value(s, name, value)
    s.setup_experiment(0.0, None, None)
    s.enter_initialization_mode()
    return s


def set_value(s, name, value):
    vr = [s.vr[name]]
    if isinstance(value, bool):
        s.set_boolean(vr, [value])
    elif isinstance(value, str):
        s.set_string(vr, [value])
    else:
        s.set_real(vr, [float(value)])


def outputs(s) -> dict:
    out = dict(zip(REALS, s.get_real([s.vr[n] for n in REALS])))
    out["in_contact"], out["small_strain_ok"] = s.get_boolean(
        [s.vr["in_contact"], s.vr["small_strain_ok"]])
    out["events"] = s.get_integer([s.vr["events"]])[0]
    return out


def law_outputs(o) -> dict:
    return {n: (float(getattr(o, ATTR[n])) if n in REALS else getattr(o, ATTR[n]))
            for n in REALS + DISCRETE}


def displacement_cycle(law, n=25):
    """Approach from out of contact, indent, retract past pull-off [m]."""
    d = law_scale(law)
    return np.r_[np.linspace(-2.0, 3.0, n), np.linspace(3.0, -4.0, n)] * d


def law_scale(law):
    return ContactParameters(radius=DEFAULTS["R"], shear_modulus=DEFAULTS["mu"],
                             surface_tension=DEFAULTS["sigma"],
                             work_of_adhesion=DEFAULTS["W"]).delta_scale


def run(s, name, xs, t0=0.0, h=1e-3):
    rows = []
    for k, x in enumerate(xs):
        s.set_real([s.vr[name]], [float(x)])
        assert s.do_step(t0 + k * h, h)
        rows.append(outputs(s))
    return rows


# --- interface ---------------------------------------------------------------------------------
def test_interface_names_types_and_units():
    s = ContactFMUSlave(instance_name="t", resources=None)
    got = {v.name: (type(v).__name__, v.causality.name) for v in s.vars.values()}
    expected = {
        **{n: ("Real", "parameter") for n in ("R", "mu", "nu", "sigma", "W", "k_support")},
        "control": ("String", "parameter"), "jkr_fast_path": ("Boolean", "parameter"),
        **{n: ("Real", "input") for n in ("delta", "F_applied", "z")},
        **{n: ("Real", "output") for n in REALS},
        "in_contact": ("Boolean", "output"), "events": ("Integer", "output"),
        "small_strain_ok": ("Boolean", "output"),
    }
    assert got == expected
    units = {v.name: v.unit for v in fmu_slave.PARAMETERS + fmu_slave.INPUTS}
    units.update({v.name: v.unit for v, _ in fmu_slave.OUTPUTS})
    assert units == {"R": "m", "mu": "Pa", "nu": "1", "sigma": "N/m", "W": "J/m2",
                     "control": None, "k_support": "N/m", "jkr_fast_path": None,
                     "delta": "m", "F_applied": "N", "z": "m", "F": "N", "a": "m",
                     "depth": "m", "in_contact": None, "events": None, "k_contact": "N/m",
                     "W_ext": "J", "E_released": "J", "omega": "1", "small_strain_ok": None}
    assert all(u in fmu_build.UNITS for u in units.values() if u is not None)
    assert DEFAULTS["nu"] == 0.5 and DEFAULTS["control"] == "displacement"
    assert DEFAULTS["jkr_fast_path"] is True


def test_init_and_model_description_do_not_build_the_law():
    """pythonfmu's build instantiates the class and writes XML: that must not touch the law."""
    s = ContactFMUSlave(instance_name="t", resources=None)
    xml = s.to_xml()
    assert s._law is None
    assert xml.find("ModelVariables") is not None


def test_start_values_are_small_strain_and_adhesive():
    s = make_slave()
    s.exit_initialization_mode()
    law = reference_law()
    xs = displacement_cycle(law)
    rows = run(s, "delta", xs)
    in_contact = [r for r in rows if r["in_contact"]]
    assert in_contact and all(r["small_strain_ok"] for r in in_contact)
    assert 0.5 < rows[0]["omega"] < 2.0           # surface tension matters at the defaults
    assert rows[-1]["events"] == 2                # one jump-in, one pull-off per cycle
    assert min(r["F"] for r in rows) < 0.0        # adhesive (tensile) force before pull-off


# --- direct feedthrough and state ------------------------------------------------------------
@pytest.mark.parametrize("control,name", [("displacement", "delta"), ("load", "F_applied"),
                                          ("compliant", "z")])
def test_outputs_track_the_law_bit_for_bit(control, name):
    s = make_slave(control=control)
    s.exit_initialization_mode()
    ref = reference_law(control)
    if control == "displacement":
        xs = displacement_cycle(ref)
    else:
        p = ContactParameters(radius=DEFAULTS["R"], shear_modulus=DEFAULTS["mu"],
                              surface_tension=DEFAULTS["sigma"], work_of_adhesion=DEFAULTS["W"])
        if control == "load":
            xs = np.r_[np.linspace(0.0, 3.0, 20), np.linspace(3.0, -2.0, 20)] * p.P_scale
        else:
            xs = np.r_[np.linspace(-2.0, 3.0, 20), np.linspace(3.0, -6.0, 30)] * p.delta_scale
    for k, x in enumerate(xs):
        s.set_real([s.vr[name]], [float(x)])
        assert outputs(s) == law_outputs(ref.peek(float(x)))     # direct feedthrough
        assert s.do_step(k * 1e-3, 1e-3)
        assert outputs(s) == law_outputs(ref.step(float(x)))     # committed
    assert s._law.get_state() == ref.get_state()


def test_reading_never_changes_state():
    s = make_slave()
    s.exit_initialization_mode()
    ref = reference_law()
    xs = displacement_cycle(ref)
    for k, x in enumerate(xs):
        before = json.dumps(s._law.get_state(), sort_keys=True)
        for probe in (x, -x, 10 * x, x):          # read responses to other inputs, no step
            s.set_real([s.vr["delta"]], [float(probe)])
            outputs(s)
        assert json.dumps(s._law.get_state(), sort_keys=True) == before
        assert s.do_step(k * 1e-3, 1e-3)
        assert outputs(s) == law_outputs(ref.step(float(x)))



@pytest.mark.parametrize("order", ["set,step,get", "set,get,step"])
@pytest.mark.parametrize("control,name", [("displacement", "delta"), ("load", "F_applied")])
def test_single_value_accessors_match_the_general_path(control, name, order):
    """setReal of one input and getReal of one output (the hot paths, taken from the second
    such call on) give what the many-value calls give, in both call orders, also when the
    output read changes, another input is set in between, or the vr list is not a list."""
    s, ref = make_slave(control=control), reference_law(control)
    s.exit_initialization_mode()
    scale = law_scale(ref) if control == "displacement" else 3 * math.pi * DEFAULTS["R"] \
        * DEFAULTS["W"] / 2
    xs = displacement_cycle(ref) / law_scale(ref) * scale
    vin, other = s.vr[name], s.vr["z"]
    for k, x in enumerate(xs):
        read = REALS[k % 3] if k > len(xs) // 2 else "F"     # later: change the output read
        s.set_real([vin], [float(x)])
        if order == "set,get,step":
            assert s.get_real([s.vr[read]]) == [float(getattr(ref.peek(float(x)), ATTR[read]))]
        assert s.do_step(k * 1e-3, 1e-3)
        want = law_outputs(ref.step(float(x)))
        assert s.get_real([s.vr[read]]) == [want[read]]
        assert s.get_real([s.vr[read]]) == [want[read]]      # the hot path, cached response
        assert outputs(s) == want                           # many values: the general path
        if k % 7 == 3:                                      # another input: not the law's
            s.set_real([other], [1.0])
            assert s.get_real([other]) == [1.0] and s.get_real([s.vr[read]]) == [want[read]]
    x = float(xs[-1])
    for vrs in ((vin,), np.array([vin]), [vin]):            # not-a-list vrs: general path
        s.set_real(vrs, np.array([2 * x]))
        assert s.get_real(type(vrs)([s.vr["F"]]) if not isinstance(vrs, np.ndarray)
                          else np.array([s.vr["F"]])) == [ref.peek(2 * x).force]
    s.set_real([vin], [])                                   # zip semantics: nothing set
    s.set_real([vin], [3 * x, 99.0])                        # ... or the first value only
    assert s.get_real([vin]) == [3 * x]
    assert s.get_real(np.array([vin, s.vr["F"]])) == [3 * x, ref.peek(3 * x).force]
    with pytest.raises(KeyError):                           # still reported as before
        s.get_real([s.vr["F"] + 1000])
    assert "value references" in s.log_queue[-1].msg


def test_single_value_reads_follow_rebuilt_law_and_restored_state():
    """The hot getReal path sees a law rebuilt from new parameters and a restored state."""
    s = make_slave()
    vF, vd = s.vr["F"], s.vr["delta"]
    d = law_scale(reference_law())
    s.set_real([vd], [d])
    s.get_real([vF])
    f0 = s.get_real([vF])[0]                                # hot path, law built in init
    s.set_real([s.vr["W"]], [2 * DEFAULTS["W"]])             # rebuilds the law on next use
    assert s.get_real([vF]) == [reference_law(W=2 * DEFAULTS["W"]).peek(d).force] != [f0]
    s.exit_initialization_mode()
    assert s.do_step(0.0, 1e-3)
    state = s._get_fmu_state()
    s.set_real([vd], [-3 * d])
    assert s.do_step(1e-3, 1e-3)
    s.get_real([vF])
    s._set_fmu_state(state)
    ref = reference_law(W=2 * DEFAULTS["W"])
    ref.step(d)
    assert s.get_real([vF]) == [ref.peek(d).force]

class CountingLaw:
    """Forwards to a law, counting the calls that solve for an input: peeks (peek,
    respond) and steps (step, advance, a commit that commits)."""

    def __init__(self, law):
        self.law, self.peeks, self.steps = law, 0, 0

    def peek(self, x):
        self.peeks += 1
        return self.law.peek(x)

    def respond(self, x):
        self.peeks += 1
        return self.law.respond(x)

    def step(self, x):
        self.steps += 1
        return self.law.step(x)

    def advance(self, x):
        self.steps += 1
        return self.law.advance(x)

    def commit(self, st):
        done = self.law.commit(st)
        self.steps += done
        return done

    def __getattr__(self, name):
        return getattr(self.law, name)


def test_unread_outputs_are_never_computed():
    s = make_slave()
    s.exit_initialization_mode()
    s._law = counting = CountingLaw(s._law)
    d = law_scale(s._law)
    for k, x in enumerate(np.linspace(-1.0, 2.0, 10) * d):
        s.set_real([s.vr["delta"]], [float(x)])
        assert s.do_step(k * 1e-3, 1e-3)
    assert (counting.peeks, counting.steps) == (0, 10)
    s.set_real([s.vr["delta"]], [1.5 * d])
    outputs(s)
    outputs(s)
    assert counting.peeks == 1                   # one peek per input, whatever is read
    s.do_step(1.0, 1e-3)
    outputs(s)                                    # after the step: the step's result
    assert (counting.peeks, counting.steps) == (1, 11)
    s.get_real([s.vr["omega"]])                   # parameter-only output: no peek at all
    assert counting.peeks == 1


def hysteresis_index(xs):
    """First retraction step at negative depth still in contact (a state a fresh law lacks)."""
    ref = reference_law()
    rows = [ref.step(float(x)) for x in xs]
    k = next(i for i in range(len(xs) // 2, len(xs)) if xs[i] < 0 and rows[i].in_contact)
    assert not reference_law().peek(float(xs[k])).in_contact
    return k


def test_fmu_state_round_trip_includes_hysteresis():
    s = make_slave()
    s.exit_initialization_mode()
    xs = displacement_cycle(reference_law())
    k = hysteresis_index(xs)
    run(s, "delta", xs[:k + 1])
    state = s._get_fmu_state()
    blob = ContactFMUSlave._fmu_state_to_bytes(state)
    rest = run(s, "delta", xs[k + 1:], t0=1.0)
    assert rest[-1]["events"] == 2

    s._set_fmu_state(state)                       # same instance
    assert outputs(s)["in_contact"]               # the hidden branch came back
    assert run(s, "delta", xs[k + 1:], t0=1.0) == rest
    fresh = make_slave()                          # another instance, from the serialized bytes
    fresh.exit_initialization_mode()
    fresh._set_fmu_state(ContactFMUSlave._fmu_state_from_bytes(blob))
    assert outputs(fresh)["in_contact"]
    assert run(fresh, "delta", xs[k + 1:], t0=1.0) == rest


def test_corrupt_fmu_state_is_rejected_with_a_message():
    s = make_slave()
    s.exit_initialization_mode()
    bad = ContactFMUSlave._fmu_state_from_bytes(b"{not json")
    with pytest.raises(ValueError, match="not an FMU state"):
        s._set_fmu_state(bad)
    assert "cannot deserialize" in s.log_queue[-1].msg


# --- failures ----------------------------------------------------------------------------------
@pytest.mark.parametrize("name,value,control", [
    ("R", 0.0, "displacement"), ("R", -1e-4, "displacement"), ("R", math.nan, "displacement"),
    ("mu", -1e3, "displacement"), ("mu", math.inf, "displacement"),
    ("nu", 0.7, "displacement"), ("nu", -0.1, "displacement"),
    ("sigma", -0.01, "displacement"), ("W", -1e-4, "displacement"), ("W", math.nan, "load"),
    ("k_support", 0.0, "compliant"), ("k_support", -1.0, "compliant"),
    ("k_support", math.nan, "compliant"), ("control", "force", None),
])
def test_invalid_parameter_fails_initialization_naming_it(name, value, control):
    params = {name: value} if control is None else {name: value, "control": control}
    s = make_slave(**params)
    with pytest.raises(ValueError, match=f"parameter {name}"):
        s.exit_initialization_mode()
    errors = [m for m in s.log_queue if m.status.name == "error"]
    assert errors and f"parameter {name}" in errors[-1].msg
    assert not s._initialized


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_discarded_and_state_unchanged(bad):
    s = make_slave()
    s.exit_initialization_mode()
    ref = reference_law()
    xs = displacement_cycle(ref)
    half = len(xs) // 2
    for k, x in enumerate(xs[:half]):
        s.set_real([s.vr["delta"]], [float(x)])
        s.do_step(k * 1e-3, 1e-3)
        ref.step(float(x))
    committed = outputs(s)
    state = json.dumps(s._law.get_state(), sort_keys=True)
    s.set_real([s.vr["delta"]], [bad])
    got = outputs(s)                               # no response to a non-finite input
    assert all(math.isnan(got[n]) for n in REALS if n != "omega")
    assert {n: got[n] for n in DISCRETE} == {n: committed[n] for n in DISCRETE}
    assert s.do_step(1.0, 1e-3) is False
    assert "delta" in s.log_queue[-1].msg and "finite" in s.log_queue[-1].msg
    assert s.log_queue[-1].status.name == "error"    # a refused doStep logs at error
    assert json.dumps(s._law.get_state(), sort_keys=True) == state
    for k, x in enumerate(xs[half:]):              # continues as if the bad step never was
        s.set_real([s.vr["delta"]], [float(x)])
        assert s.do_step(2.0 + k * 1e-3, 1e-3)
        assert outputs(s) == law_outputs(ref.step(float(x)))


def test_input_the_law_rejects_gives_no_response_and_is_discarded():
    s = make_slave()
    s.exit_initialization_mode()
    ref = reference_law()
    xs = displacement_cycle(ref)[:20]
    run(s, "delta", xs)
    for x in xs:
        ref.step(float(x))
    state = json.dumps(s._law.get_state(), sort_keys=True)
    s.set_real([s.vr["delta"]], [1e300])          # finite, but beyond the law's range
    got = outputs(s)
    assert math.isnan(got["F"]) and got["in_contact"] == ref.peek(float(xs[-1])).in_contact
    assert s.log_queue[-1].status.name == "warning" and "delta" in s.log_queue[-1].msg
    assert s.do_step(1.0, 1e-3) is False
    assert s.log_queue[-1].status.name == "error"    # a refused doStep logs at error
    assert json.dumps(s._law.get_state(), sort_keys=True) == state


def test_parameters_are_fixed_after_initialization():
    s = make_slave(R=2e-4)
    s.exit_initialization_mode()
    with pytest.raises(RuntimeError, match="parameter R is fixed"):
        s.set_real([s.vr["R"]], [3e-4])
    assert s.R == 2e-4


def test_parameters_set_during_initialization_rebuild_the_law():
    s = make_slave()
    omega0 = s.get_real([s.vr["omega"]])[0]        # an output read in initialization mode
    s.set_real([s.vr["sigma"]], [0.0])
    assert s.get_real([s.vr["omega"]])[0] == 0.0 != omega0
    s.exit_initialization_mode()
    assert s._law.omega == 0.0


# --- the bundled copy (what runs inside a built FMU) --------------------------------------
def test_rendered_slave_runs_the_bundled_copy(tmp_path):
    bundle = fmu_build.stage_bundle(tmp_path)
    tag = fmu_build.build_tag(bundle, "T1")
    script = tmp_path / f"contact_fmu_slave_{tag}.py"
    script.write_text(fmu_build.render_slave(tag, "T1"))
    spec = importlib.util.spec_from_file_location(script.stem, script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    cls = getattr(module, f"ContactFMUSlave_{tag}")
    assert not hasattr(module, "ContactFMUSlave")
    s = make_slave(cls, resources=str(tmp_path))
    s.exit_initialization_mode()
    law_module = type(s._law).__module__
    assert law_module.startswith(f"_contact_fmu_{tag}_") and law_module.endswith(".law.machine")
    assert sys.modules[law_module].__file__.startswith(str(bundle.resolve()))
    assert type(s._law) is not ContactLaw
    ref = reference_law()
    xs = displacement_cycle(ref)
    assert run(s, "delta", xs) == [law_outputs(ref.step(float(x))) for x in xs]

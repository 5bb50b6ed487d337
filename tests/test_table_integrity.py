"""The β-table the law reads is exactly the one its code goes with, checked when a law is made.

* ``contact_fmu.tables.TABLE_SHA256`` pins the digest of the committed table: the default
  table is refused unless its content has exactly that digest — a file edited with its
  checksum recomputed included (it gave forces 3 % off with status OK).
* The FMU build checks the table it bundles and pins its digest in the bundled code.
* The FMU loads and verifies its table when it makes the law (exiting initialization
  mode): a damaged table is refused there with a message naming the file (fmi2Fatal), not
  at the first in-contact doStep.

The property: whatever is done to the table file — values changed with or without the
checksum recomputed, any field edited, bytes flipped, cut — it is used only if its content
is the pinned one, and otherwise refused with a TableFileError naming the file.
"""

from __future__ import annotations

import copy
import json
import random
import shutil
from pathlib import Path

import pytest

from contact_fmu import tables
from contact_fmu.hertz import generate_tables as gen

ROOT = Path(__file__).resolve().parent.parent
COMMITTED = ROOT / "tables" / tables.TABLE_FILE


def committed_doc() -> dict:
    return json.loads(COMMITTED.read_text(encoding="utf-8"))


def test_the_pinned_digest_is_the_committed_tables():
    doc = committed_doc()
    assert tables._payload_digest(doc) == doc["sha256"] == tables.TABLE_SHA256
    assert tables.default_table_path().resolve() == COMMITTED.resolve()


def content_edits(doc: dict, rng: random.Random):
    """(label, edited document): one value of each part of the table changed a little."""
    n = len(doc["nodes"])
    for col in range(1, len(tables.NODE_COLUMNS)):
        row = rng.randrange(n)
        for factor in (1.03, 1.0 + 1e-12):
            d = copy.deepcopy(doc)
            d["nodes"][row][col] *= factor
            yield f"node {row} column {tables.NODE_COLUMNS[col]} x{factor}", d
    for side in ("small", "large"):
        for name in ("P_H", "delta_H"):
            d = copy.deepcopy(doc)
            d["tails"][side][name][0][2] *= 1.0 + 1e-9
            yield f"tail {side}/{name} coefficient", d
    d = copy.deepcopy(doc)
    d["provenance"]["command"] += " (edited)"
    yield "provenance", d
    d = copy.deepcopy(doc)
    d["nodes"] = d["nodes"][:-1]
    d["grid"]["n_nodes"] -= 1
    yield "one node fewer", d


def damaged_texts(rng: random.Random):
    """(label, file text): content edits with the checksum recomputed and without it,
    byte edits and cuts of the committed file."""
    text = COMMITTED.read_text(encoding="utf-8")
    doc = committed_doc()
    for label, d in content_edits(doc, rng):
        yield label + ", checksum recomputed", gen.dumps(d)
        yield label + ", checksum kept", gen.dumps(d).replace(
            json.loads(gen.dumps(d))["sha256"], doc["sha256"])
    for _ in range(12):
        i = rng.randrange(len(text))
        yield f"character {i} changed", text[:i] + rng.choice("0123456789.e-,]") + text[i + 1:]
    for cut in (0, len(text) // 3, len(text) - 2):
        yield f"cut at {cut}", text[:cut]


@pytest.fixture
def default_table_at(monkeypatch):
    """Point the package's default table at a file; the evaluator is loaded afresh."""
    def use(path):
        monkeypatch.setattr(tables, "default_table_path", lambda: Path(path))
        monkeypatch.setattr(tables, "_default", None)
        monkeypatch.setattr(tables, "_scalar", tables._load_then_scalar)
    return use


def test_any_edit_of_the_default_table_is_refused(tmp_path, default_table_at):
    """Used only if its content is the pinned one; otherwise a TableFileError naming the
    file, for hertz_values and for the evaluator — and an explicitly named file still
    loads when its checksum is right (tools read other tables)."""
    doc = committed_doc()
    path = tmp_path / tables.TABLE_FILE
    default_table_at(path)
    outcomes = {"refused": 0, "used": 0}
    for label, text in damaged_texts(random.Random(10)):
        path.write_text(text, encoding="utf-8")
        tables._default, tables._scalar = None, tables._load_then_scalar
        try:
            tables.hertz_values(0.37)
        except tables.TableFileError as exc:
            assert str(path) in str(exc), (label, str(exc))
            outcomes["refused"] += 1
            continue
        body = {k: v for k, v in json.loads(text).items() if k != "sha256"}
        assert body == {k: v for k, v in doc.items() if k != "sha256"}, label
        outcomes["used"] += 1
    assert outcomes["refused"] > 60, outcomes     # (used: a character replaced by itself)
    # the reported case: values 3 % off, checksum recomputed
    d = copy.deepcopy(doc)
    for row in d["nodes"]:
        row[1] *= 1.03
    path.write_text(gen.dumps(d), encoding="utf-8")
    tables._default, tables._scalar = None, tables._load_then_scalar
    with pytest.raises(tables.TableFileError, match="pinned"):
        tables.hertz_values(0.37)
    assert tables.load(path).values(0.37).P_H != pytest.approx(  # explicit: loads, 3 % off
        tables.load(COMMITTED).values(0.37).P_H, rel=1e-3)
    with pytest.raises(tables.TableFileError, match="pinned"):
        tables.read_table(path, expected_sha256=tables.TABLE_SHA256)


def test_the_committed_file_is_used(tmp_path, default_table_at):
    path = tmp_path / tables.TABLE_FILE
    shutil.copyfile(COMMITTED, path)
    default_table_at(path)
    assert tables.hertz_values(0.37) == tables.load(COMMITTED).values(0.37)


# --- the FMU -----------------------------------------------------------------------------------
def test_slave_refuses_a_damaged_table_when_it_makes_the_law(tmp_path, default_table_at):
    """At exitInitializationMode (and at an output read in initialization mode, which also
    makes the law) — for any control mode and for σ = 0 too (a damaged FMU is refused as
    a whole) — with a message naming the file; not initialized, nothing stepped."""
    pytest.importorskip("pythonfmu")
    from contact_fmu.fmu.slave import ContactFMUSlave

    doc = committed_doc()
    d = copy.deepcopy(doc)
    d["nodes"][40][1] *= 1.03
    path = tmp_path / tables.TABLE_FILE
    path.write_text(gen.dumps(d), encoding="utf-8")
    default_table_at(path)
    for control, sigma in (("displacement", 0.02), ("load", 0.0), ("compliant", 0.02)):
        s = ContactFMUSlave(instance_name="t", resources=None)
        vr = {v.name: k for k, v in s.vars.items()}
        s.set_string([vr["control"]], [control])
        s.set_real([vr["sigma"]], [sigma])
        s.setup_experiment(0.0, None, None)
        s.enter_initialization_mode()
        with pytest.raises(RuntimeError, match="β-tables cannot be used"):
            s.get_real([vr["F"]])
        with pytest.raises(RuntimeError, match="β-tables cannot be used"):
            s.exit_initialization_mode()
        msgs = [m.msg for m in s.log_queue if m.status.name == "error"]
        assert msgs and str(path) in msgs[-1] and "pinned" in msgs[-1]
        assert not s._initialized and s._law is None
        assert not s.do_step(0.0, 1e-3)                 # refused: not initialized


def _extract_with(built_fmu, tmp_path, edit):
    from fmpy import extract
    folder = Path(extract(str(built_fmu), unzipdir=str(tmp_path / "fmu")))
    table = folder / "resources" / "contact_fmu-bundle" / "data" / tables.TABLE_FILE
    if edit is not None:
        table.write_text(edit(table.read_text(encoding="utf-8")), encoding="utf-8")
    return folder, table


def _recomputed(text):
    d = json.loads(text)
    for row in d["nodes"]:
        row[1] *= 1.03
    return gen.dumps(d)


def _digit(text):
    i = text.index('"nodes"') + 300
    j = next(k for k in range(i, len(text)) if text[k] in "123456789")
    return text[:j] + ("2" if text[j] != "2" else "3") + text[j + 1:]


@pytest.mark.parametrize("edit", [_recomputed, _digit, None], ids=["recomputed", "digit", "intact"])
def test_built_fmu_refuses_a_damaged_table_at_initialization(built_fmu, tmp_path, edit):
    """fmpy: the extracted FMU's table edited (checksum recomputed, or a digit changed):
    fmi2ExitInitializationMode returns fmi2Fatal with an error message naming the file;
    the intact FMU initializes and steps into contact."""
    pytest.importorskip("fmpy")
    import fmpy
    from fmpy import read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                           fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE)

    folder, table = _extract_with(built_fmu, tmp_path, edit)
    md = read_model_description(str(built_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    log = []
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(
        lambda env, name, status, cat, msg: log.append((status, msg.decode())))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
    f = FMU2Slave(guid=md.guid, unzipDirectory=str(folder),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="tables")
    f.instantiate(callbacks=cb, loggingOn=True)
    try:
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        if edit is None:
            f.exitInitializationMode()
            f.setReal([vr["delta"]], [1e-7])
            f.doStep(0.0, 1e-3)
            assert f.getBoolean([vr["in_contact"]]) == [True]
            return
        with pytest.raises(FMICallException) as err:
            f.exitInitializationMode()
        assert err.value.status == 4                    # fmi2Fatal
        errors = [m for status, m in log if status == 3]
        assert errors and "β-tables cannot be used" in errors[-1]
        assert table.name in errors[-1] and "contact_fmu-bundle" in errors[-1]
        assert ("pinned" if edit is _recomputed else "checksum") in errors[-1]
    finally:
        f.freeInstance()


def test_build_pins_the_table_it_bundles(tmp_path):
    """A table given explicitly (data_dir) is checked and its digest written into the
    bundled tables.py; the package's own table must have the pinned digest; a damaged
    table fails the build."""
    pytest.importorskip("pythonfmu")
    from contact_fmu.fmu.build import BuildError, stage_bundle

    data = tmp_path / "data_in"
    data.mkdir()
    (data / "__init__.py").write_text("")
    (data / tables.TABLE_FILE).write_text(_recomputed(COMMITTED.read_text(encoding="utf-8")),
                                          encoding="utf-8")
    (tmp_path / "a").mkdir()
    bundle = stage_bundle(tmp_path / "a", data_dir=data)
    digest = json.loads((data / tables.TABLE_FILE).read_text(encoding="utf-8"))["sha256"]
    assert digest != tables.TABLE_SHA256
    assert f'TABLE_SHA256 = "{digest}"' in (bundle / "tables.py").read_text(encoding="utf-8")
    (tmp_path / "b").mkdir()
    own = stage_bundle(tmp_path / "b")
    assert f'TABLE_SHA256 = "{tables.TABLE_SHA256}"' in (own / "tables.py").read_text(
        encoding="utf-8")
    (data / tables.TABLE_FILE).write_text(_digit(COMMITTED.read_text(encoding="utf-8")),
                                          encoding="utf-8")
    (tmp_path / "c").mkdir()
    with pytest.raises(BuildError, match="checksum"):
        stage_bundle(tmp_path / "c", data_dir=data)

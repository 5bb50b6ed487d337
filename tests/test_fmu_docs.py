"""The FMU documents itself, and fmpy's command line runs a whole cycle from the shipped input.

* ``documentation/index.html`` and ``model.png`` are in the built FMU (FMI 2.0, 2.2.1); the
  page is well-formed, self-contained (only the paper's DOI links out), names every variable
  of modelDescription.xml with its unit exactly as declared there, and has the sections the
  users need; the icon is a valid PNG of the stated size without metadata; both are the
  bytes the build functions produce again from the same sources (deterministic);
* ``fmpy validate`` still reports no problems;
* ``demos/approach_retract_input.csv`` is what :mod:`contact_fmu.demos.fmpy_input` writes,
  spans the default experiment, and ``fmpy simulate`` (the command line) with it gives a
  hysteresis loop: a tensile force minimum at the theory's P_off, a jump-in and a pull-off.
"""

from __future__ import annotations

import csv
import math
import signal
import struct
import subprocess
import sys
import warnings
import zipfile
import zlib
from html.parser import HTMLParser
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest

pytest.importorskip("pythonfmu")
pytest.importorskip("fmpy")
pytest.importorskip("matplotlib")

from fmpy import read_model_description  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from contact_fmu import theory  # noqa: E402
from contact_fmu.demos import fmpy_input  # noqa: E402
from contact_fmu.demos.common import DEFAULT_MATERIAL  # noqa: E402
from contact_fmu.fmu import build as fmu_build  # noqa: E402
from contact_fmu.fmu import slave as fmu_slave  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
INPUT_CSV = ROOT / "demos" / "approach_retract_input.csv"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
DOI_URL = f"https://doi.org/{fmu_build.PAPER_DOI}"


@pytest.fixture(scope="module")
def fmu_files(built_fmu) -> dict[str, bytes]:
    with zipfile.ZipFile(built_fmu) as z:
        return {name: z.read(name) for name in z.namelist()}


@pytest.fixture(scope="module")
def page(fmu_files) -> str:
    return fmu_files[fmu_build.DOCUMENTATION_FILE].decode("utf-8")


class _Page(HTMLParser):
    """Variable rows (``<tr id="var-…">``: cell class -> text), links and image sources."""

    def __init__(self):
        super().__init__()
        self.rows: dict[str, dict[str, str]] = {}
        self.links: list[str] = []
        self.sources: list[str] = []
        self.ids: list[str] = []
        self._row = self._cell = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.append(a["id"])
        if tag == "tr" and a.get("id", "").startswith("var-"):
            self._row = self.rows.setdefault(a["id"][4:], {})
        elif tag == "td" and self._row is not None:
            self._cell = a.get("class", "")
            self._row[self._cell] = ""
        elif tag == "a" and "href" in a:
            self.links.append(a["href"])
        elif tag in ("img", "script", "link") and ("src" in a or "href" in a):
            self.sources.append(a.get("src") or a.get("href"))

    def handle_endtag(self, tag):
        if tag == "td":
            self._cell = None
        elif tag == "tr":
            self._row = None

    def handle_data(self, data):
        if self._row is not None and self._cell is not None:
            self._row[self._cell] += data


def parse_page(text: str) -> _Page:
    p = _Page()
    p.feed(text)
    p.close()
    return p


def png_chunks(data: bytes) -> list[tuple[bytes, bytes]]:
    """[(type, payload)] of a PNG, checking the signature and every chunk's CRC."""
    assert data[:8] == PNG_MAGIC
    pos, chunks = 8, []
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind, payload = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])
        assert crc == zlib.crc32(kind + payload), kind
        chunks.append((kind, payload))
        pos += 12 + length
    assert pos == len(data)
    return chunks


# --- the files inside the FMU --------------------------------------------------------------
def test_fmu_contains_documentation_and_icon(fmu_files):
    assert fmu_build.DOCUMENTATION_FILE == "documentation/index.html"
    assert fmu_build.ICON_FILE == "model.png"
    assert fmu_files["documentation/index.html"].startswith(b"<!DOCTYPE html>")
    assert fmu_files["model.png"][:8] == PNG_MAGIC
    # the icon is the only picture: no plots bundled under resources/
    assert [n for n in fmu_files if n.lower().endswith(".png")] == ["model.png"]
    assert [n for n in fmu_files if n.startswith("documentation/")] == [
        "documentation/index.html"]


def test_documentation_names_every_variable_with_its_model_description_unit(fmu_files, page):
    md = ET.fromstring(fmu_files["modelDescription.xml"])
    variables = md.find("ModelVariables")
    rows = parse_page(page).rows
    assert len(variables) == len(rows) > 0
    for sv in variables:
        name = sv.get("name")
        typed = next(iter(sv))
        row = rows.get(name)
        assert row is not None, f"{name} missing from the documentation"
        assert row["name"].strip() == name
        assert row["unit"].strip() == (typed.get("unit") or ""), name
        assert row["causality"].strip() == sv.get("causality"), name
        assert row["type"].strip() == typed.tag, name
        assert row["variability"].strip() == sv.get("variability", "continuous"), name
        assert row["vr"].strip() == sv.get("valueReference"), name
        assert row["description"].strip() == (sv.get("description") or ""), name
    # and the unit table lists every unit the model description defines
    for unit in md.find("UnitDefinitions"):
        assert f"<code>{unit.get('name')}</code>" in page


def test_documentation_is_wellformed_selfcontained_and_complete(page):
    root = ET.fromstring(page.split("\n", 1)[1])      # well-formed markup after the doctype
    assert root.tag == "html" and root.find("head/style") is not None
    parsed = parse_page(page)
    assert len(parsed.ids) == len(set(parsed.ids))   # anchors are unique
    for href in parsed.links:                         # in-page anchors and the paper only
        assert href == DOI_URL or (href.startswith("#") and href[1:] in parsed.ids), href
    assert DOI_URL in parsed.links
    assert parsed.sources and all(s.startswith("data:image/png;base64,") for s in parsed.sources)
    for section in ("model", "variables-section", "modes", "hysteresis", "stepping", "usage",
                    "bad-calls", "limitations", "reference"):
        assert section in parsed.ids, section
    text = " ".join("".join(root.itertext()).split())
    for phrase in ("displacement", "compliant", "P = k (z − δ)", "jump-in",
                   "Pull-off at the branch end", "fmi2Discard", "fmi2Fatal", "fmi2Terminated",
                   "non-ASCII character, % or #", "fmpy.extract(fmu, unzipdir=",
                   "--input-file", "--output-interval", fmu_build.PAPER_DOI):
        assert phrase in text, phrase
    for v in fmu_slave.PARAMETERS + fmu_slave.INPUTS:
        if v.start is not None and v.type == "Real":
            assert parsed.rows[v.name]["start"].strip() == f"{v.start:g}", v.name


def test_icon_is_a_png_of_the_stated_size_without_metadata(fmu_files):
    data = fmu_files["model.png"]
    chunks = png_chunks(data)
    kinds = [k for k, _ in chunks]
    assert kinds[0] == b"IHDR" and kinds[-1] == b"IEND" and b"IDAT" in kinds
    width, height = struct.unpack(">II", chunks[0][1][:8])
    assert width == height == fmu_build.ICON_PIXELS
    assert not {b"tEXt", b"zTXt", b"iTXt", b"tIME"} & set(kinds)   # deterministic bytes
    from PIL import Image
    import io

    with Image.open(io.BytesIO(data)) as im:
        im.load()
        assert im.size == (fmu_build.ICON_PIXELS,) * 2
        colours = im.convert("RGB").getcolors(maxcolors=1 << 16)
    assert colours is None or len(colours) > 10      # a drawing, not a blank square


def test_added_files_are_deterministic(built_fmu, fmu_files):
    icon = fmu_build.render_icon()
    assert icon == fmu_files["model.png"]
    tag = fmu_files["resources/slavemodule.txt"].decode().strip().rsplit("_", 1)[-1]
    again = fmu_build.documentation_html(fmu_files["modelDescription.xml"], icon, tag)
    assert again == fmu_files["documentation/index.html"]
    with zipfile.ZipFile(built_fmu) as z:
        for name in (fmu_build.DOCUMENTATION_FILE, fmu_build.ICON_FILE):
            assert z.getinfo(name).date_time == (1980, 1, 1, 0, 0, 0)


def test_icon_cycle_has_a_jump_in_and_a_pull_off():
    segments, jumps = fmu_build.icon_cycle(steps=200)
    assert len(jumps) == 2 and len(segments) == 3
    (j0, j1), (p0, p1) = jumps
    assert j0[1] == 0.0 and j1[1] < 0.0 and abs(j1[0]) < 0.05      # jump-in at δ = 0
    assert p0[1] < 0.0 and p1[1] == 0.0 and p0[0] < 0.0             # pull-off at δ_c < 0


def test_fmpy_validate_still_reports_no_problems(built_fmu):
    assert validate_fmu(str(built_fmu)) == []


# --- the input file for fmpy's command line -----------------------------------------------
def test_input_file_is_the_generators_output_over_the_default_experiment(built_fmu):
    text = INPUT_CSV.read_text(encoding="ascii")
    assert text == fmpy_input.csv_text(*fmpy_input.approach_retract_input())
    lines = text.splitlines()
    assert lines[0] == "time,delta"
    times = [float(r.split(",")[0]) for r in lines[1:]]
    exp = read_model_description(str(built_fmu)).defaultExperiment
    assert times[0] == float(exp.startTime) and times[-1] == float(exp.stopTime)
    assert all(b > a for a, b in zip(times, times[1:]))
    # the cycle is built for the FMU's start values
    start = {v.name: v.start for v in fmu_slave.PARAMETERS}
    assert DEFAULT_MATERIAL.fmu_parameters() == {k: start[k] for k in ("R", "mu", "nu",
                                                                        "sigma", "W")}


def test_write_input_writes_the_same_bytes(tmp_path):
    out = fmpy_input.write_input(tmp_path / "in.csv")
    assert out.read_bytes() == INPUT_CSV.read_bytes()
    assert fmpy_input.main(["--out", str(tmp_path / "again.csv")]) == 0
    assert (tmp_path / "again.csv").read_bytes() == INPUT_CSV.read_bytes()


def test_fmpy_command_line_with_the_input_file_gives_a_hysteresis_loop(built_fmu, tmp_path):
    result = tmp_path / "result.csv"
    step = 1e-3
    proc = subprocess.run(
        [sys.executable, "-m", "fmpy.cli", "simulate", str(built_fmu),
         "--input-file", str(INPUT_CSV), "--output-interval", repr(step),
         "--output-file", str(result)],
        capture_output=True, text=True, timeout=300)
    assert result.is_file(), proc.stdout + proc.stderr
    with open(result, newline="") as fh:
        rows = list(csv.DictReader(fh))
    exp = read_model_description(str(built_fmu)).defaultExperiment
    assert len(rows) == round((float(exp.stopTime) - float(exp.startTime)) / step) + 1
    if proc.returncode != 0:
        # pythonfmu 0.7's exit-time finalization intermittently corrupts the heap of the
        # host process ("corrupted double-linked list", SIGABRT; see conftest.py and the
        # FMU's documentation).  It strikes after fmpy has written the complete result;
        # anything else is a failure.
        assert proc.returncode == -signal.SIGABRT, proc.stdout + proc.stderr
        warnings.warn("fmpy simulate aborted at exit (pythonfmu 0.7 finalization): "
                      + proc.stderr.strip())
    F = [float(r["F"]) for r in rows]
    events = [int(r["events"]) for r in rows]
    contact = {r["in_contact"] for r in rows}
    assert all(math.isfinite(f) for f in F)
    assert min(F) < 0.0                                  # tensile
    assert events[-1] == 2                               # one jump-in, one pull-off
    assert contact == {"True", "False"}
    assert rows[0]["in_contact"] == rows[-1]["in_contact"] == "False"
    # the most tensile force is the theory's P_off (dF/dδ = 0: sampling costs O(step²))
    m = DEFAULT_MATERIAL
    P_off = theory.critical_points(m.omega).P_off * m.P_s
    assert min(F) == pytest.approx(P_off, rel=1e-3)
    # energy: the closed cycle's external work equals the energy released at the jumps
    last = rows[-1]
    assert float(last["E_released"]) > 0.0
    assert float(last["W_ext"]) == pytest.approx(float(last["E_released"]), rel=1e-6)


@pytest.mark.parametrize("control", ["displacement", "load", "compliant"])
def test_the_default_experiment_with_unconnected_inputs_stays_out_of_contact(built_fmu,
                                                                            control):
    """What the README, the FMU's documentation and fmpy_input's docstring say: with the
    inputs at their start values (just out of contact) a default run has no force, no
    contact radius and no event, in every control mode."""
    from fmpy import simulate_fmu

    res = simulate_fmu(str(built_fmu), start_values={"control": control},
                       output=["F", "a", "in_contact", "events"], output_interval=1e-2)
    assert len(res) > 10
    assert not res["in_contact"].any() and (res["events"] == 0).all()
    assert (res["F"] == 0.0).all() and (res["a"] == 0.0).all()
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "default experiment (0–1 s) stays out of contact" in text


def test_documentation_says_when_a_load_controlled_pull_off_releases_negative_energy(
        built_fmu):
    """Next to E_released the FMU's documentation says that a load-controlled pull-off
    books negative energy below omega = 1.009, and the law does so on both sides of it."""
    import re
    import zipfile

    from contact_fmu.law import ContactLaw, ContactParameters

    with zipfile.ZipFile(built_fmu) as z:
        page = z.read("documentation/index.html").decode("utf-8")
    text = " ".join(re.sub(r"<[^>]+>", "", page).replace("&lt;", "<").split())
    assert "E_released accumulates" in text and "negative for ω < 1.009" in text

    def released_at_pull_off(sigma):
        p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=sigma,
                              work_of_adhesion=1e-4, poisson_ratio=0.5)
        law = ContactLaw(p, control="load")
        before = law.step(0.0).energy_released
        out = law.step(1.01 * law.critical_inputs()["pull_off"])
        assert not out.in_contact
        return p.omega, out.energy_released - before

    (w_lo, e_lo), (w_hi, e_hi) = released_at_pull_off(0.0193), released_at_pull_off(0.0195)
    assert w_lo < 1.009 < w_hi and e_lo < 0.0 < e_hi, (w_lo, e_lo, w_hi, e_hi)

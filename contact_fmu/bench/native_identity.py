"""Build the native y = x FMU (``native_identity.c``), the baseline of the native benchmarks.

It has the contact FMU's variables (``contact_fmu.fmu.slave``: names, types, causality, value
references 0, 1, ... in the same order as the native FMU's ``fmu_build.model_description``),
Co-Simulation only, and every Real output equal to the control mode's input.  It is compiled
with the native contact FMU's compiler and flags (``contact_fmu.native.build.CFLAGS`` and
``fmu_build.LINK_FLAGS``) against fmpy's FMI 2.0 headers, so that the two binaries differ in
what they compute and in nothing else.
"""

from __future__ import annotations

import hashlib
import subprocess
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

__all__ = ["SOURCE", "NAME", "model_description", "build_identity_fmu"]

#: The C source (package data beside this module).
SOURCE = Path(__file__).resolve().parent / "native_identity.c"
#: Model name and model identifier.
NAME = "ContactIdentityNative"


def model_description(guid: str) -> bytes:
    """``modelDescription.xml`` of the y = x FMU: the contact FMU's variables, CS only."""
    from contact_fmu.fmu import slave

    variables = list(slave.PARAMETERS) + list(slave.INPUTS) + [v for v, _ in slave.OUTPUTS]
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": NAME, "guid": guid,
        "description": "y = x with the contact FMU's variables (benchmark baseline)",
        "generationTool": "contact_fmu.bench", "variableNamingConvention": "flat",
        "numberOfEventIndicators": "0"})
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": NAME, "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "true",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "false"})
    mv = ET.SubElement(root, "ModelVariables")
    index = {}
    for vr, v in enumerate(variables):
        attrs = {"name": v.name, "valueReference": str(vr), "causality": v.causality,
                 "variability": "fixed" if v.causality == "parameter" else
                 "discrete" if v.type in ("Integer", "Boolean") else "continuous"}
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        typed = {}
        if v.start is not None and v.causality != "output":
            typed["start"] = (("true" if v.start else "false") if v.type == "Boolean" else
                              repr(float(v.start)) if v.type == "Real" else str(v.start))
        ET.SubElement(sv, v.type, typed)
        index[v.name] = vr + 1
    structure = ET.SubElement(root, "ModelStructure")
    outs = ET.SubElement(structure, "Outputs")
    deps = " ".join(str(index[v.name]) for v in slave.INPUTS)
    init = ET.SubElement(structure, "InitialUnknowns")
    for parent in (outs, init):
        for v, _ in slave.OUTPUTS:
            ET.SubElement(parent, "Unknown", index=str(index[v.name]), dependencies=deps)
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def build_identity_fmu(dest: str | Path, cc: str | None = None) -> Path:
    """Compile the y = x FMU and write ``dest/<NAME>.fmu``; return its path."""
    from contact_fmu.native import build as core_build
    from contact_fmu.native import fmu_build

    cc = cc or core_build.require_compiler()
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    src = SOURCE.read_bytes()
    guid = "{%s}" % hashlib.sha256(src + model_description("")).hexdigest()[:32]
    with tempfile.TemporaryDirectory(prefix="contact_fmu_identity_") as tmp:
        so = Path(tmp) / (NAME + ".so")
        (Path(tmp) / SOURCE.name).write_bytes(src)
        args = [cc, *core_build.CFLAGS, *fmu_build.LINK_FLAGS, f"-DCF_GUID=\"{guid}\"",
                "-I", str(fmu_build.fmi_headers()), "-o", so.name, SOURCE.name, "-lm"]
        proc = subprocess.run(args, cwd=tmp, capture_output=True, text=True)
        if proc.returncode != 0:
            raise core_build.CompileError(f"compiling {SOURCE.name} failed ({cc}):\n"
                                          f"{proc.stderr}")
        out = dest / (NAME + ".fmu")
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", model_description(guid))
            z.writestr(f"binaries/{fmu_build.platform_folder()}/{so.name}", so.read_bytes())
    return out

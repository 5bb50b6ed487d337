"""Copy a native FMU with its binary recompiled under ASan + UBSan (same GUID, same sources),
for rerunning the FMU tests on it (a tool, not a test module).

    python3 tests/native_san_fmu.py IN.fmu OUT.fmu
    CONTACT_FMU_NATIVE_FMU=OUT.fmu \\
    LD_PRELOAD=$(cc -print-file-name=libasan.so):$(cc -print-file-name=libubsan.so) \\
    ASAN_OPTIONS=detect_leaks=0:halt_on_error=1:log_path=/tmp/asan \\
    UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1:log_path=/tmp/ubsan \\
    PYTHONPATH=$PWD python3 -m pytest -q -p no:cacheprovider tests/test_native_fmu_state.py

(tests/conftest.py's native_fmus takes $CONTACT_FMU_NATIVE_FMU as the default build; any
report ends the run and is written to /tmp/asan.* or /tmp/ubsan.*.)  Leak detection is off:
CPython keeps memory at exit.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from fmpy import read_model_description

from contact_fmu.native import build as core_build
from contact_fmu.native import fmu_build


def sanitized_copy(src: Path, out: Path) -> Path:
    md = read_model_description(str(src))
    name = md.coSimulation.modelIdentifier
    with tempfile.TemporaryDirectory(prefix="native_san_") as tmp:
        d = Path(tmp)
        core_build.generate_data(d)
        for f in core_build.NATIVE_DIR.iterdir():
            if f.suffix in (".c", ".h"):
                shutil.copyfile(f, d / f.name)
        so = d / (name + ".so")
        subprocess.run([core_build.require_compiler(), *core_build.CFLAGS,
                        *core_build.SANITIZE_FLAGS, "-fPIC", "-shared",
                        f'-DCF_GUID="{md.guid}"', "-I.", "-I", str(fmu_build.fmi_headers()),
                        "-o", so.name, *core_build.CORE_SOURCES, *fmu_build.FMI_SOURCES,
                        "tables_data.c", "-lm"], cwd=d, check=True)
        out.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(src) as zi, zipfile.ZipFile(out, "w") as zo:
            for item in zi.infolist():
                binary = item.filename.startswith("binaries/")
                zo.writestr(item, so.read_bytes() if binary else zi.read(item.filename))
    return out


if __name__ == "__main__":
    print(sanitized_copy(Path(sys.argv[1]), Path(sys.argv[2])))

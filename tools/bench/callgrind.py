"""Instruction counts with valgrind's callgrind (repeatable on a noisy machine)."""
import pathlib
import re
import subprocess
import tempfile
from typing import Dict, List


def count(cmd: List[str], function: str) -> Dict[str, int]:
    """Runs cmd under callgrind, collecting only while inside `function` (callees included).
    Returns {'total': Ir, 'libm': Ir spent in libm's code, 'by_object': {object: Ir}}."""
    with tempfile.TemporaryDirectory() as d:
        out = pathlib.Path(d) / "cg.out"
        subprocess.run(["valgrind", "--tool=callgrind", f"--toggle-collect={function}",
                        f"--callgrind-out-file={out}", *cmd], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        by_obj = self_cost_by_object(out)
    total = sum(by_obj.values())
    libm = sum(v for k, v in by_obj.items() if "/libm" in k or k.startswith("libm"))
    return {"total": total, "libm": libm, "by_object": by_obj}


def self_cost_by_object(path: pathlib.Path) -> Dict[str, int]:
    """Self cost (first event, Ir) per ELF object from a callgrind output file."""
    names: Dict[str, Dict[str, str]] = {"ob": {}, "fn": {}}
    obj = "?"
    skip_next = False
    out: Dict[str, int] = {}
    for line in path.read_text().splitlines():
        if not line:
            continue
        c = line[0]
        if c.isdigit() or c in "+-*":
            if skip_next:  # inclusive cost of a call: not self cost
                skip_next = False
                continue
            fields = line.split()
            if len(fields) >= 2:
                out[obj] = out.get(obj, 0) + int(fields[1])
            continue
        m = re.match(r"(ob|cob)=\((\d+)\)(?: (.*))?$", line)
        if m:
            if m.group(3):
                names["ob"][m.group(2)] = m.group(3)
            if m.group(1) == "ob":
                obj = names["ob"].get(m.group(2), "?")
            continue
        if line.startswith("calls="):
            skip_next = True
    return out

"""make faults: the fault matrix of navctl-node over LCM and over CAN FD (issue 12, item 4).

    python tools/faults.py [--bin DIR] [--build DIR] [--out DIR] [--transport lcm,can]
                           [--only KEY,...] [--list]
    python tools/faults.py drive SPEC.json...  (internal: each row's processes in turn, inside
                                               the private namespace or the CAN VM)
    python tools/faults.py plant-server DIR    (internal: forks the CAN plants in the VM)

Each row runs navctl-node against the tracking plant with one fault and checks, from the logs:
the node's exit code, whether the safe command went out (and its status), the time to detect
(from the fault's injection to the node's reaction, both from timestamps: the plant's fault log
or the injector's clock, and the node's own log), whether the node's log is complete (every
request has its answer, consecutive sequence numbers, every message of the plant's log is in the
node's), whether the results are unchanged where they should be (per-iteration MSE bit for bit
navctl-track's, or its prefix up to the fault), and the node counter that saw the fault.

LCM rows run one at a time, each in its own private network namespace (sil.transport.netns);
the CAN rows run in one VM boot (sil.transport.vm.CanVm.run_many), each on its own vcan
interface. The matrix is printed and written to OUT/matrix.md and OUT/matrix.json (default
OUT: BUILD/faults); the run folders stay in OUT/lcm/KEY and OUT/can/KEY. Exit 0 when every row
holds, 1 when a row fails (or the CAN rows cannot run at all), 2 on a usage error.

The pieces, by concern, are in tools/fault_matrix/: table (the rows and settings), run (the
driver, the CAN plant fork server, the loops over the rows), judge (a row's verdict from its
logs) and report (the Markdown table); this file is the command line.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import time

from sil import ROOT, runner
from sil.transport import can_bus as cb
from tools.fault_matrix.judge import judge
from tools.fault_matrix.report import markdown
from tools.fault_matrix.run import drive, plant_server, reference_mse, run_can, run_lcm
from tools.fault_matrix.table import ROWS, SETTINGS


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["plant-server"] and len(argv) == 2:
        return plant_server(argv[1])
    if argv[:1] == ["drive"]:
        if len(argv) < 2:
            sys.stderr.write("usage: tools/faults.py drive SPEC.json...\n")
            return 2
        rc = 0
        for spec in argv[1:]:  # one process for all (a Python start costs seconds in the VM)
            t = time.monotonic()
            try:
                drive(spec)
                print(f"drive {spec}: done in {time.monotonic() - t:.1f} s", flush=True)
            except Exception as exc:  # noqa: BLE001 - the next rows still run
                print(f"drive {spec}: {exc!r}", flush=True)
                rc = 1
        return rc
    ap = argparse.ArgumentParser(prog="tools/faults.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default=os.environ.get("NAVCTL_BIN", str(ROOT / "build" / "host" / "bin")))
    ap.add_argument("--build", default=None, help="build folder (the CAN VM's kernel; default: BIN/../..)")
    ap.add_argument("--out", default=None, help="default BUILD/faults")
    ap.add_argument("--transport", default="lcm,can")
    ap.add_argument("--only", default=None, help="row keys, comma-separated")
    ap.add_argument("--list", action="store_true", help="list the rows")
    ap.add_argument("--judge-only", action="store_true",
                    help="run nothing: judge the run folders of OUT again and rewrite the matrix")
    a = ap.parse_args(argv)
    if a.list:
        for r in ROWS:
            print(f"{r.key:14s} {','.join(r.transports):8s} {r.title}")
        return 0
    bindir = pathlib.Path(a.bin).resolve()
    build = pathlib.Path(a.build).resolve() if a.build else bindir.parent.parent
    out = pathlib.Path(a.out).resolve() if a.out else build / "faults"
    transports = [t for t in a.transport.split(",") if t]
    only = set(a.only.split(",")) if a.only else None
    if any(t not in SETTINGS for t in transports) or (only and only - {r.key for r in ROWS}):
        sys.stderr.write("tools/faults.py: unknown transport or row (see --list)\n")
        return 2
    if not (bindir / "navctl-node").is_file() or not (bindir / "navctl-track").is_file():
        sys.stderr.write(f"tools/faults.py: navctl-node / navctl-track not built in {bindir} (run make)\n")
        return 2
    os.environ["NAVCTL_BIN"] = str(bindir)
    runner.handle_stop_signals()  # INT, TERM, HUP: to the row's (or the VM's) group, exit 5
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    allres = []
    for t in transports:
        rows = [r for r in ROWS if t in r.transports and (only is None or r.key in only)]
        if not rows:
            continue
        ref = reference_mse(bindir, SETTINGS[t]["iterations"])
        print(f"fault matrix over {t.upper()} ({len(rows)} rows)", file=sys.stderr, flush=True)
        if a.judge_only:
            codec = None
            if t == "can":
                codec = cb.Codec()
            allres += [judge(r, t, out / t / r.key, bindir, ref, codec) for r in rows]
        elif t == "lcm":
            allres += run_lcm(rows, out, bindir, ref, sys.stderr)
        else:
            allres += run_can(rows, out, bindir, build, ref, sys.stderr)
    wall = time.monotonic() - t0
    if a.judge_only and (out / "matrix.json").is_file():  # the wall time of the runs themselves
        wall = json.loads((out / "matrix.json").read_text()).get("wall_time_s", wall)
    hdr = ("Fault matrix (`make faults`, tools/faults.py): navctl-node with the tracking plant, "
           f"K = 500; LCM: {SETTINGS['lcm']['iterations']} iterations, re-send "
           f"{SETTINGS['lcm']['resend_ms']} ms, time-out {SETTINGS['lcm']['timeout_ms']} ms, in a "
           f"private network namespace; CAN FD: {SETTINGS['can']['iterations']} iterations, re-send "
           f"{SETTINGS['can']['resend_ms']} ms, time-out {SETTINGS['can']['timeout_ms']} ms, on vcan "
           "in one VM boot (software emulation). Results: per-iteration MSE against navctl-track, "
           "bit for bit.")
    md = markdown(allres, wall, hdr)
    (out / "matrix.md").write_text(md)
    (out / "matrix.json").write_text(json.dumps(
        {"wall_time_s": wall, "interrupted": runner.stop_signal(), "rows": allres}, indent=1,
        default=str) + "\n")
    print(md)
    failed = [r for r in allres if not r["holds"]]
    # CAN rows that could not run at all fail the command too (make faults must show them)
    print(f"{len(allres) - len(failed)}/{len(allres)} rows hold; matrix in {out / 'matrix.md'}",
          file=sys.stderr)
    if runner.stop_signal():
        print(f"tools/faults.py: interrupted by {runner.stop_signal()}", file=sys.stderr)
        return 5
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

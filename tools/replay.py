"""Replay a recorded SIL run: feed the plant's messages of RUN_DIR/node.lcmlog back to a fresh
navctl-node (in a private network namespace) and check that its commands reproduce bit for bit.

    python -m tools.replay RUN_DIR [--out DIR] [--bin DIR]

RUN_DIR is a `python -m sil track` run folder (config.json, node.lcmlog, exit.json). The fresh
node gets the run's configuration (lockstep; the same first sequence number); a replay plant
answers each of its requests with the answer the recorded node received for the same sequence
number (re-sent requests get it again; a request without a recorded answer gets none, so a
recorded time-out recurs). Compared: every request the node sent (run control and tracker
commands, safe commands included; first copy of each sequence number, in order) byte for byte,
and the node's exit code. Exit: 0 reproduced, 1 differs, 2 bad input, 5 the replay could not
run (no namespace, launcher failure).
"""
import argparse
import json
import pathlib
import subprocess
import sys
import tempfile
import time
from typing import Dict, List, Tuple

ROOT = pathlib.Path(__file__).resolve().parent.parent

from sil import runner, safeio
from sil.transport import lcm_bus, netns
from sil import track

REQUESTS = (lcm_bus.CH_RUN_NODE, lcm_bus.CH_TRACK_CMD)
ANSWERS = (lcm_bus.CH_RUN_PLANT, lcm_bus.CH_TRACK_STATE)
TRACK_CHANNELS = set(REQUESTS + ANSWERS + (lcm_bus.CH_NODE_STATUS,))
# the other modes' channels (msgs/navctl/channels.h): such a log is not a tracking run's
OTHER_CHANNELS = {"NAVCTL_PLAN_CMD", "NAVCTL_PLAN_STATE", "NAVCTL_PLAN_RESULT", "NAVCTL_NAV_CMD",
                  "NAVCTL_NAV_STATE", "NAVCTL_NAV_LAP"}
TRACK_KEYS = ("law", "K", "iterations", "alpha")  # every tracking run's config.json has them


def _types_and_sizes(bin_dir):
    m = lcm_bus.types(bin_dir)
    size = {lcm_bus.CH_RUN_NODE: len(m.run_control_t().encode()),
            lcm_bus.CH_RUN_PLANT: len(m.run_control_t().encode()),
            lcm_bus.CH_TRACK_CMD: len(m.tracker_command_t().encode()),
            lcm_bus.CH_TRACK_STATE: len(m.tracker_state_t().encode())}
    decode = {lcm_bus.CH_RUN_NODE: m.run_control_t.decode, lcm_bus.CH_RUN_PLANT: m.run_control_t.decode,
              lcm_bus.CH_TRACK_CMD: m.tracker_command_t.decode,
              lcm_bus.CH_TRACK_STATE: m.tracker_state_t.decode}
    return m, size, decode


def _first_copies(log, bin_dir, channels) -> List[Tuple[str, int, bytes]]:
    """(channel, seq, payload) of the first well-formed copy of each (channel, seq) on
    `channels`, in log order (malformed messages are skipped as the node skips them)."""
    _, size, decode = _types_and_sizes(bin_dir)
    seen, out = set(), []
    for ch, data, _ in lcm_bus.read_log(log, set(channels)):
        if len(data) != size[ch]:
            continue
        try:
            msg = decode[ch](data)
        except Exception:  # noqa: BLE001 - malformed (wrong fingerprint)
            continue
        seq = msg.seq & 0xFFFFFFFF
        if (ch, seq) in seen:
            continue
        seen.add((ch, seq))
        out.append((ch, seq, bytes(data)))
    return out


def recorded_answers(log, bin_dir) -> Dict[int, Tuple[str, bytes]]:
    """seq -> (channel, payload) of the answers the recorded node received."""
    ans: Dict[int, Tuple[str, bytes]] = {}
    for ch, seq, data in _first_copies(log, bin_dir, ANSWERS):
        ans.setdefault(seq, (ch, data))
    return ans


def requests(log, bin_dir) -> List[Tuple[str, int, bytes]]:
    """The requests a node sent (first copy of each seq), in order."""
    return _first_copies(log, bin_dir, REQUESTS)


# ------------------------------------------------------------------ the replay plant
def serve(log: str, bin_dir: str, ready: str, out_log: str, idle_s: float = 20.0) -> int:
    """Inside a namespace: answers each request on the node's channels with the recorded answer
    of the same seq, until the node's STOP has been answered (then 1 s more for re-sends) or
    idle_s without a request."""
    bin_dir = pathlib.Path(bin_dir)
    if [n for n in netns.interfaces() if n != "lo"]:
        sys.stderr.write("replay plant: refusing LCM udpm outside a private network namespace\n")
        return 5
    m, size, decode = _types_and_sizes(bin_dir)
    answers = recorded_answers(log, bin_dir)
    bus = lcm_bus.Bus(lcm_bus.DEFAULT_URL, out_log)
    state = {"last": time.monotonic(), "stop_at": None, "answered": 0, "missing": 0}

    def on_request(ch, data):
        state["last"] = time.monotonic()
        if len(data) != size[ch]:
            return
        try:
            r = decode[ch](data)
        except Exception:  # noqa: BLE001
            return
        seq = r.seq & 0xFFFFFFFF
        if seq not in answers:
            state["missing"] += 1
            return
        bus.publish(*answers[seq])
        state["answered"] += 1
        if ch == lcm_bus.CH_RUN_NODE and r.kind == m.run_control_t.STOP and state["stop_at"] is None:
            state["stop_at"] = time.monotonic()

    for ch in REQUESTS:
        bus.subscribe(ch, on_request)
    import signal
    stop = {"sig": None}

    def _stop(sig, _frame):
        stop["sig"] = sig

    def stopped() -> bool:  # (a Python call: a pending handler has run before it returns)
        return stop["sig"] is not None
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, _stop)
    try:
        pathlib.Path(ready).touch()
        while not stopped():
            now = time.monotonic()
            if state["stop_at"] is not None and now - state["stop_at"] > 1.0:
                break
            if now - state["last"] > idle_s:
                break
            try:
                bus.handle_timeout(100)
            except OSError:  # interrupted by a signal
                if not stopped():
                    raise
    finally:
        bus.close()
    sys.stderr.write(f"replay plant: answered {state['answered']} requests, "
                     f"{state['missing']} without a recorded answer\n")
    return 0


# ------------------------------------------------------------------ replay and compare
def _describe(ch: str, data: bytes, bin_dir) -> str:
    _, _, decode = _types_and_sizes(bin_dir)
    msg = decode[ch](data)
    fields = [f for f in msg.__slots__] if hasattr(msg, "__slots__") else []
    return f"{ch} " + " ".join(f"{f}={getattr(msg, f)!r}" for f in fields)


def replay(run_dir, out_dir=None, bin_dir=None) -> dict:
    """Replays run_dir; returns {"reproduced", "requests", "first_difference", "exit_code",
    "recorded_exit_code", "out"}. Raises ValueError on unusable input."""
    run_dir = pathlib.Path(run_dir).resolve()
    bin_dir = pathlib.Path(bin_dir or lcm_bus.default_bin_dir()).resolve()
    log = run_dir / "node.lcmlog"
    if not (run_dir / "config.json").exists() or not log.exists():
        raise ValueError(f"{run_dir}: not a run folder (config.json and node.lcmlog needed)")
    try:  # capped, regular file, strict JSON
        cfg = safeio.load_json(run_dir / "config.json")
    except safeio.InputError as exc:
        raise ValueError(str(exc)) from None
    if not isinstance(cfg, dict):
        raise ValueError(f"{run_dir}/config.json: not a JSON object")
    if "method" in cfg or "scenario" in cfg or "laws" in cfg:
        raise ValueError(f"{run_dir}: not a tracking run (a planner or navigation run folder: "
                         "replay reproduces `python -m sil track` runs)")
    missing = [k for k in TRACK_KEYS if k not in cfg]
    if missing:
        raise ValueError(f"{run_dir}: not a tracking run (config.json has no {', '.join(missing)})")
    # every byte of the log checked before anything runs: "log corrupt at byte N"
    chans = {ch for ch, _, _ in lcm_bus.read_log_strict(log, known=TRACK_CHANNELS | OTHER_CHANNELS)}
    if chans & OTHER_CHANNELS:
        raise ValueError(f"{log}: not a tracking run (it holds {', '.join(sorted(chans & OTHER_CHANNELS))})")
    exp_id = cfg.get("experiment_id")
    settings = {k: v for k, v in cfg.items() if k in track.ALL_KEYS}
    settings.update({"save_state": "", "period_us": 0, "rt_priority": 0, "cpu": -1})
    try:
        exp = track.effective({}, settings)
    except track.ExperimentError as exc:
        raise ValueError(f"{run_dir}/config.json: {exc}") from None
    rec = requests(log, bin_dir)
    if not rec:
        raise ValueError(f"{log}: no request of the node recorded")
    seq0 = rec[0][1]
    if out_dir is not None:
        try:
            out = safeio.check_out_dir(out_dir).resolve()
        except safeio.InputError as exc:
            raise ValueError(str(exc)) from None
    else:
        out = pathlib.Path(tempfile.mkdtemp(prefix="navctl-replay-"))
    for name in ("node.lcmlog", "exit.json", "replay_plant.lcmlog", "plant.ready"):
        (out / name).unlink(missing_ok=True)
    node = track.node_argv(bin_dir, exp, out, exp_id or track.experiment_id(exp),
                           lcm_bus.DEFAULT_URL) + ["--seq0", str(seq0)]
    plant = [sys.executable, "-m", "tools.replay", "serve", str(log), str(bin_dir),
             str(out / "plant.ready"), str(out / "replay_plant.lcmlog")]
    _, _, error = runner.launch(out, runner.procs(out, plant, node))  # (signals: runner)
    if not (out / "exit.json").is_file():
        raise RuntimeError(f"the replay did not run (see {out}){': ' + error if error else ''}")
    rc = json.loads((out / "exit.json").read_text()).get("node")
    rec_rc = None
    if (run_dir / "exit.json").exists():
        try:
            rec_exit = safeio.load_json(run_dir / "exit.json")
        except safeio.InputError as exc:
            raise ValueError(str(exc)) from None
        rec_rc = rec_exit.get("node") if isinstance(rec_exit, dict) else None
    new = requests(out / "node.lcmlog", bin_dir) if (out / "node.lcmlog").is_file() else []
    diff = None
    for i in range(max(len(rec), len(new))):
        a = rec[i] if i < len(rec) else None
        b = new[i] if i < len(new) else None
        if a is None or b is None or a[0] != b[0] or a[2] != b[2]:
            diff = {"index": i,
                    "recorded": _describe(a[0], a[2], bin_dir) if a else None,
                    "replayed": _describe(b[0], b[2], bin_dir) if b else None}
            break
    reproduced = diff is None and (rec_rc is None or rc == rec_rc)
    return {"reproduced": reproduced, "requests": len(rec), "replayed_requests": len(new),
            "first_difference": diff, "exit_code": rc, "recorded_exit_code": rec_rc, "out": str(out)}


def main(argv: List[str]) -> int:
    if argv and argv[0] == "serve":
        if len(argv) != 5:
            sys.stderr.write("usage: python -m tools.replay serve LOG BIN_DIR READY_FILE OUT_LOG\n")
            return 2
        return serve(*argv[1:5])
    ap = argparse.ArgumentParser(prog="python -m tools.replay", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir", help="a `python -m sil track` run folder")
    ap.add_argument("--out", help="folder of the replay (default: a new temporary folder)")
    ap.add_argument("--bin", help="host programs (default $NAVCTL_BIN or build/host/bin)")
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    if args.out is not None:  # the output folder first, before anything is read or run
        try:
            safeio.check_out_dir(args.out)
        except safeio.InputError as exc:
            sys.stderr.write(f"replay: {exc}\n")
            return 2
    try:
        netns.unshare_prefix()
    except netns.NetnsUnavailable as exc:
        sys.stderr.write(f"replay: {exc}\n")
        return 5
    runner.handle_stop_signals()  # INT, TERM, HUP: forwarded to the launcher, exit 5
    try:
        r = replay(args.run_dir, args.out, args.bin)
    except ValueError as exc:
        sys.stderr.write(f"replay: {exc}\n")
        return 2
    except (RuntimeError, subprocess.TimeoutExpired) as exc:
        sys.stderr.write(f"replay: {exc}\n")
        return 5
    if r["reproduced"]:
        print(f"replay: reproduced: {r['requests']} requests bit for bit, exit code "
              f"{r['exit_code']} (replay in {r['out']})")
        return 0
    print(f"replay: DIFFERS (replay in {r['out']}): recorded {r['requests']} requests, replayed "
          f"{r['replayed_requests']}; exit code recorded {r['recorded_exit_code']}, replayed {r['exit_code']}")
    d = r["first_difference"]
    if d:
        print(f"  first difference at request {d['index']}:\n    recorded {d['recorded']}\n"
              f"    replayed {d['replayed']}")
    return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

"""The SIL's LCM bus, Python side: channel names, the generated types, a bus with its own event
log, log reading, and the process supervisor that runs inside a private network namespace.

Only processes started through `sil.transport.netns.wrap` may open LCM udpm (see netns.py).
The generated Python types (lcm-gen, at build time) live in BUILD/gen/lcm/python; `types()`
finds them from the folder of the host programs (BUILD/host/bin).
"""
import importlib
import importlib.util
import json
import os
import pathlib
import signal
import struct
import subprocess
import sys
import time
from typing import Dict, Iterator, List, Optional, Tuple

import lcm

from sil.transport import netns

# Channel names: the same as msgs/navctl/channels.h
CH_RUN_NODE = "NAVCTL_RUN_NODE"        # run_control_t, node -> plant
CH_RUN_PLANT = "NAVCTL_RUN_PLANT"      # run_control_t (ACK), plant -> node
CH_TRACK_CMD = "NAVCTL_TRACK_CMD"      # tracker_command_t, node -> plant
CH_TRACK_STATE = "NAVCTL_TRACK_STATE"  # tracker_state_t, plant -> node
CH_NODE_STATUS = "NAVCTL_NODE_STATUS"  # node_status_t, node -> anyone
CH_TRACK_CMD_M = "NAVCTL_TRACK_CMD_M"      # tracker_command_m_t, node -> plant (m >= 2)
CH_TRACK_STATE_M = "NAVCTL_TRACK_STATE_M"  # tracker_state_m_t, plant -> node (m >= 2)
DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0"
TRACK_CONFIG_TAG = "navctl.track/1"
# URL rules, as firmware/ports/linux/node/lcm_url.h: liblcm's default and providers
LCM_LIB_DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0"
LCM_PROVIDERS = ("udpm", "mpudpm", "tcpq", "memq", "file")
LOCAL_PROVIDERS = ("memq", "file")

ROOT = pathlib.Path(__file__).resolve().parent.parent.parent


def default_bin_dir() -> pathlib.Path:
    """The host programs' folder: $NAVCTL_BIN, else build/host/bin of the checkout."""
    return pathlib.Path(os.environ.get("NAVCTL_BIN", ROOT / "build" / "host" / "bin")).resolve()


def gen_python_dir(bin_dir: pathlib.Path) -> pathlib.Path:
    """Folder of the generated Python LCM types that belong to the build of bin_dir."""
    return (pathlib.Path(bin_dir).resolve().parent.parent / "gen" / "lcm" / "python")


def types(bin_dir: Optional[pathlib.Path] = None):
    """The generated `navctl` LCM package of that build (tracker_state_t, tracker_command_t,
    run_control_t, node_status_t, ...), loaded from its folder under a private module name
    (no search-path entry: the name `navctl` stays the project's package). Raises
    FileNotFoundError if the build has not generated them."""
    gen = gen_python_dir(bin_dir or default_bin_dir())
    init = gen / "navctl" / "__init__.py"
    if not init.is_file():
        raise FileNotFoundError(f"generated LCM types missing in {gen} (run make)")
    return _load_types(str(init))


_TYPES: Dict[str, object] = {}  # __init__.py path -> the loaded package


def _load_types(init: str):
    if init not in _TYPES:
        name = f"_navctl_lcm_types_{len(_TYPES)}"
        spec = importlib.util.spec_from_file_location(
            name, init, submodule_search_locations=[str(pathlib.Path(init).parent)])
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod  # the package's relative imports find it there
        spec.loader.exec_module(mod)
        _TYPES[init] = mod
    return _TYPES[init]


def resolve_url(url: Optional[str]) -> str:
    """The URL lcm.LCM(url) really uses, resolved exactly as liblcm's lcm_create does: url
    itself unless None or empty, else $LCM_DEFAULT_URL unless unset or empty, else LCM's
    default (udpm)."""
    if url:
        return url
    env = os.environ.get("LCM_DEFAULT_URL")
    return env if env else LCM_LIB_DEFAULT_URL


def url_networked(url: str) -> bool:
    """True if the (resolved) url's provider sends over the network (udpm, mpudpm, tcpq),
    False for memq and file; ValueError if url is not PROVIDER://... with an LCM provider."""
    provider, sep, _ = (url or "").partition("://")
    if not sep or provider not in LCM_PROVIDERS:
        raise ValueError(f"invalid LCM URL {url!r}: not PROVIDER://NETWORK with PROVIDER "
                         f"{', '.join(LCM_PROVIDERS)}")
    return provider not in LOCAL_PROVIDERS


def network_refusal(url: Optional[str]) -> Optional[str]:
    """The network rule for the URL that url resolves to: None when allowed (a local provider,
    or a private namespace: lo is its only interface, or NAVCTL_ALLOW_NETWORK=1), else the
    reason. ValueError for an invalid URL."""
    resolved = resolve_url(url)
    if not url_networked(resolved) or os.environ.get("NAVCTL_ALLOW_NETWORK") == "1":
        return None
    from sil.transport import netns
    others = [n for n in netns.interfaces() if n != "lo"]
    if not others:
        return None
    provider = resolved.split("://", 1)[0]
    return (f"refusing LCM {provider} ({resolved}): this network namespace has interface "
            f"{others[0]} besides lo, and LCM traffic must not leave the machine")


def fnv1a64(text: str) -> int:
    """FNV-1a 64 of text's UTF-8 bytes (node_fnv1a64 in C)."""
    h = 0xcbf29ce484222325
    for b in text.encode():
        h ^= b
        h = (h * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def track_config_text(K: int, iterations: int, experiment_id: str, fam: Optional[dict] = None) -> str:
    """The configuration text node and plant hash (the same as navctl-node builds; fam: the
    MFAC family's options, track_family_text)."""
    return (f"{TRACK_CONFIG_TAG};K={K};iterations={iterations};experiment={experiment_id}"
            + track_family_text(fam))


def _bits(x: float) -> str:
    return f"{struct.unpack('<Q', struct.pack('<d', float(x)))[0]:016x}"


def track_family_text(fam: Optional[dict]) -> str:
    """The MFAC family's part of the tracking configuration text (msgs/navctl/
    track_family_text.h; "" for section 1's cfdl). fam: form (pfdl|ffdl|mimo, the effective
    form), L, Ly, Lu, m, and rho_vec, phi_init, Phi1 (lists), phi_max, q (None: not given)."""
    if not fam:
        return ""
    form = fam["form"]
    out = f";form={form}"
    if form == "pfdl":
        out += f";L={fam['L']}"
    elif form == "ffdl":
        out += f";Ly={fam['Ly']};Lu={fam['Lu']}"
    else:
        out += f";m={fam['m']}"
    for key in ("rho_vec", "phi_init", "Phi1"):
        if fam.get(key):
            out += f";{key}=" + ",".join(_bits(v) for v in fam[key])
    if fam.get("phi_max") is not None:
        out += f";phi_max={_bits(fam['phi_max'])}"
    return out + f";q={_bits(fam.get('q') or 0.0)}"


def seq_lt(a: int, b: int) -> bool:
    """Serial-number arithmetic (RFC 1982, 32 bits): a precedes b."""
    d = (b - a) & 0xFFFFFFFF
    return d != 0 and d < 0x80000000


def to_i64(x: int) -> int:
    """uint64 -> int64 as carried in an LCM int64 field."""
    return x - (1 << 64) if x >= (1 << 63) else x


def to_i32(x: int) -> int:
    """uint32 -> int32 as carried in an LCM int32 field."""
    x &= 0xFFFFFFFF
    return x - (1 << 32) if x >= (1 << 31) else x


class Bus:
    """An LCM instance that writes its own event log of every message received and sent.
    Use only inside a private network namespace."""

    def __init__(self, url: str = DEFAULT_URL, log_path: Optional[str] = None):
        url = resolve_url(url)
        refusal = network_refusal(url)  # the network rule, on the URL liblcm will use
        if refusal is not None:
            raise RuntimeError(refusal)
        self.lc = lcm.LCM(url)
        self.log = lcm.EventLog(log_path, "w", overwrite=True) if log_path else None
        # the log's writer itself (the per-message path: lcm.EventLog.write_event only forwards)
        self._write = self.log.c_eventlog.write_event if self.log is not None else None

    def subscribe(self, channel: str, handler) -> None:
        """handler(channel, data) for every message on channel (logged first)."""
        write, now = self._write, time.time
        if write is None:
            self.lc.subscribe(channel, handler)
            return

        def logged(ch, data):
            write(int(now() * 1e6), ch, data)
            handler(ch, data)
        self.lc.subscribe(channel, logged)

    def publish(self, channel: str, data: bytes) -> None:
        """Publishes raw bytes and logs them."""
        self.lc.publish(channel, data)
        if self._write is not None:
            self._write(int(time.time() * 1e6), channel, data)

    def handle_timeout(self, ms: int) -> int:
        """Dispatches at most one message within ms; >0 if one was handled."""
        return self.lc.handle_timeout(ms)

    def close(self) -> None:
        if self.log is not None:
            self.log.close()
            self.log = None
            self._write = None


LOG_MAGIC = b"\xed\xa1\xda\x01"
_LOG_HEADER = struct.Struct(">qqii")  # event number, timestamp_us, channel length, data length


def read_log(path, channels=None) -> Iterator[Tuple[str, bytes, int]]:
    """(channel, data, timestamp_us) of every event in an LCM log, in order (optionally only
    those on `channels`). The same events as lcm.EventLog gives, read here in one go (the file
    at once, each event by one struct unpack): the next event starts at the next magic; a
    channel length outside 1..999, a negative data length, a short event or a non-magic right
    after an event ends the log."""
    with open(path, "rb") as f:
        buf = f.read()
    end_of_log, pos = len(buf), 0
    while True:
        at = buf.find(LOG_MAGIC, pos)
        if at < 0 or at + 28 > end_of_log:
            return
        _num, ts, clen, dlen = _LOG_HEADER.unpack_from(buf, at + 4)
        if clen <= 0 or clen >= 1000 or dlen < 0:
            sys.stderr.write(f"Log event has invalid {'channel' if not 0 < clen < 1000 else 'data'} "
                             f"length: {clen if not 0 < clen < 1000 else dlen}\n")
            return
        pos = at + 28
        data_at = pos + clen
        end = data_at + dlen
        if end > end_of_log:
            return
        if end + 4 <= end_of_log and buf[end:end + 4] != LOG_MAGIC:
            sys.stderr.write("Invalid header after log data\n")
            return
        channel = buf[pos:data_at].decode()
        if channels is None or channel in channels:
            yield channel, buf[data_at:end], ts
        pos = end


class LogCorrupt(ValueError):
    """An LCM event log that is truncated or damaged; .offset is the byte where it breaks."""

    def __init__(self, path, offset: int, why: str):
        super().__init__(f"{path}: log corrupt at byte {offset}: {why}")
        self.offset = offset


LOG_SYNC = 0xEDA1DA01
LOG_MAX_BYTES = 1 << 30  # a node's log of a run is far smaller (about 100 bytes per message)


def read_log_strict(path, channels=None, known=None) -> Iterator[Tuple[str, bytes, int]]:
    """As read_log, but every byte of the file is checked first: each event's sync word, its
    event number (0, 1, 2, ... as liblcm writes them), channel length (1..63) and name (one of
    `known` when given), data length within the file, no bytes left over. Raises LogCorrupt
    naming the byte offset. The file is a regular file of at most LOG_MAX_BYTES."""
    import struct
    from sil import safeio
    try:
        data = safeio.read_bytes(path, LOG_MAX_BYTES)
    except safeio.InputError as exc:
        raise LogCorrupt(path, 0, str(exc).split(": ", 1)[-1]) from None
    events, off, n, total = [], 0, 0, len(data)
    while off < total:
        if total - off < 28:
            raise LogCorrupt(path, off, f"truncated event header ({total - off} of 28 bytes)")
        sync, num, utime, clen, dlen = struct.unpack_from(">IqqiI", data, off)
        if sync != LOG_SYNC:
            raise LogCorrupt(path, off, f"bad sync word 0x{sync:08x}")
        if num != n:
            raise LogCorrupt(path, off + 4, f"event number {num}, expected {n}")
        if not 1 <= clen <= 63:
            raise LogCorrupt(path, off + 20, f"channel length {clen}")
        if off + 28 + clen + dlen > total:
            raise LogCorrupt(path, off + 24, f"event of {28 + clen + dlen} bytes past the end "
                             f"of the file ({total - off} bytes left)")
        try:
            ch = data[off + 28:off + 28 + clen].decode("ascii")
        except UnicodeDecodeError:
            raise LogCorrupt(path, off + 28, "channel name not ASCII") from None
        if known is not None and ch not in known:
            raise LogCorrupt(path, off + 28, f"unknown channel {ch!r}")
        start = off + 28 + clen
        if channels is None or ch in channels:
            events.append((ch, data[start:start + dlen], utime))
        off = start + dlen
        n += 1
    return iter(events)


# ------------------------------------------------------------------ supervisor
def launch(spec: dict) -> int:
    """Runs spec["procs"] (each {"name", "argv", "stdout", "stderr"}, optional "ready_file":
    wait until it exists before the next) in order, writes DIR/<name>.pid as each starts, waits for the first one named spec["primary"], then gives
    the others spec["grace_s"] seconds before SIGTERM (SIGKILL after 2 s more). SIGINT, SIGTERM
    and SIGHUP are forwarded to the processes, and once one has come nothing more is launched.
    Writes DIR/exit.json {name: exit code} (a process never launched: null; "interrupted": the
    signal's name). Returns the primary's exit code (5 if it was never launched)."""
    run_dir = pathlib.Path(spec["dir"])
    procs: Dict[str, subprocess.Popen] = {}
    files = []
    stopping = {"sig": None}

    def forward(sig, _frame):
        stopping["sig"] = sig
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(sig)
    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):  # HUP: a closed terminal
        signal.signal(sig, forward)
    rc: Dict[str, Optional[int]] = {}
    try:
        for pr in spec["procs"]:
            if stopping["sig"] is not None:  # a signal came: launch nothing more
                break
            out = open(pr["stdout"], "w")
            err = open(pr["stderr"], "w")
            files += [out, err]
            p = subprocess.Popen(pr["argv"], stdout=out, stderr=err, stdin=subprocess.DEVNULL)
            procs[pr["name"]] = p
            (run_dir / f"{pr['name']}.pid").write_text(f"{p.pid}\n")
            ready = pr.get("ready_file")
            if ready:  # wait until the process is subscribed (or gone), at most 20 s
                limit = time.monotonic() + 20.0
                while (not os.path.exists(ready) and p.poll() is None and stopping["sig"] is None
                       and time.monotonic() < limit):
                    time.sleep(0.005)
        primary = procs.get(spec["primary"])
        rc[spec["primary"]] = primary.wait() if primary is not None else None
        grace = float(spec.get("grace_s", 2.0))
        if rc[spec["primary"]] != 0:  # the others may wait for a peer that is gone
            grace = min(grace, float(spec.get("error_grace_s", 0.5)))
        deadline = time.monotonic() + grace
        for name, p in procs.items():
            if name == spec["primary"]:
                continue
            try:
                rc[name] = p.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.terminate()
                try:
                    rc[name] = p.wait(timeout=2.0)
                except subprocess.TimeoutExpired:
                    p.kill()
                    rc[name] = p.wait()
    finally:
        for f in files:
            f.close()
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
    if stopping["sig"] is not None:
        rc["interrupted"] = signal.Signals(stopping["sig"]).name
    (run_dir / "exit.json").write_text(json.dumps(rc) + "\n")
    return rc[spec["primary"]] if rc[spec["primary"]] is not None else 5


def inject(url: str, channel: str, payloads: List[bytes], count: int, period_s: float) -> int:
    """Test helper: publishes each payload in turn on channel, count times, period_s apart
    (malformed or stray messages for fault tests). Inside a private namespace only."""
    lc = lcm.LCM(url)
    for i in range(count):
        lc.publish(channel, payloads[i % len(payloads)])
        time.sleep(period_s)
    return 0


USAGE = ("usage: python -m sil.transport.lcm_bus launch SPEC.json\n"
         "       python -m sil.transport.lcm_bus inject CHANNEL HEX[,HEX...] COUNT PERIOD_MS\n"
         "(inside a namespace made by sil.transport.netns)\n")


def main(argv: List[str]) -> int:
    if len(argv) == 2 and argv[0] == "launch":
        with open(argv[1]) as f:
            spec = json.load(f)
        return launch(spec)
    if len(argv) == 5 and argv[0] == "inject":
        if [n for n in netns.interfaces() if n != "lo"]:
            sys.stderr.write("lcm_bus inject: refusing outside a private network namespace\n")
            return 5
        payloads = [bytes.fromhex(h) for h in argv[2].split(",")]
        return inject(DEFAULT_URL, argv[1], payloads, int(argv[3]), float(argv[4]) / 1000.0)
    sys.stderr.write(USAGE)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

"""Hostile-input rules shared by the Python runners and tools (the same rules as the C
programs' cli.c and json.c): every input file is read through read_bytes/read_text/load_json
(a regular file of at most FILE_MAX_BYTES, opened without blocking: /dev/zero, a FIFO, a
folder or a huge file is refused, never read without end), JSON is loaded strictly
(loads_strict: no duplicate keys, nesting at most JSON_MAX_DEPTH, integers of at most
INT_MAX_DIGITS digits, well-formed UTF-8 without a byte-order mark), and every output path is
checked before a run starts (check_output, check_out_dir). Failures raise InputError, whose
text names the file (and the option) and which the command lines turn into exit 2.

    exp = safeio.load_json(path)                 # InputError("PATH: duplicate key \"K\"")
    safeio.check_output(args.csv, "--csv")       # InputError("--csv /proc/x.csv: ...")
    safeio.check_out_dir(args.out)               # creates it, or InputError("--out ...")

Only the standard library.
"""
from __future__ import annotations

import errno
import json
import os
import pathlib
import stat

__all__ = ["InputError", "FILE_MAX_BYTES", "JSON_MAX_DEPTH", "INT_MAX_DIGITS", "read_bytes",
           "read_text", "loads_strict", "load_json", "check_output", "check_out_dir"]

FILE_MAX_BYTES = 16 << 20  # 16 MiB: CLI_FILE_MAX_BYTES of firmware/ports/linux/cli.h
JSON_MAX_DEPTH = 64        # JSON_MAX_DEPTH of firmware/ports/linux/json.h
INT_MAX_DIGITS = 4300      # Python's own default limit of int() from text


class InputError(ValueError):
    """An input file or an output path that cannot be used (exit code 2); str() says which
    and why."""


def _why(exc: OSError) -> str:
    return exc.strerror or str(exc)


def read_bytes(path, cap: int = FILE_MAX_BYTES) -> bytes:
    """The bytes of the regular file at path (at most cap); InputError otherwise."""
    path = os.fspath(path)
    if path == "":
        raise InputError("cannot read file: empty file name")
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as exc:
        raise InputError(f"{path}: cannot read file: {_why(exc)}") from None
    try:
        st = os.fstat(fd)
        mode = st.st_mode
        why = None
        if stat.S_ISDIR(mode):
            why = "is a directory"
        elif stat.S_ISFIFO(mode):
            why = "is a FIFO (pipe), not a regular file"
        elif stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
            why = "is a device, not a regular file"
        elif not stat.S_ISREG(mode):
            why = "not a regular file"
        elif st.st_size > cap:
            why = f"larger than the limit of {cap} bytes ({st.st_size} bytes)"
        if why:
            raise InputError(f"{path}: cannot read file: {why}")
        chunks, n = [], 0
        while True:
            b = os.read(fd, min(1 << 20, cap + 1 - n))
            if not b:
                break
            chunks.append(b)
            n += len(b)
            if n > cap:
                raise InputError(f"{path}: cannot read file: larger than the limit of {cap} bytes")
        return b"".join(chunks)
    except OSError as exc:
        raise InputError(f"{path}: cannot read file: {_why(exc)}") from None
    finally:
        os.close(fd)


def _decode(data: bytes, where: str) -> str:
    if data.startswith(b"\xef\xbb\xbf"):
        raise InputError(f"{where}UTF-8 byte-order mark at the start (not allowed in JSON: save "
                         "the file without it)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{where}invalid UTF-8 at byte {exc.start}") from None


def read_text(path, cap: int = FILE_MAX_BYTES) -> str:
    """The UTF-8 text of the regular file at path (read_bytes' rules; no byte-order mark)."""
    return _decode(read_bytes(path, cap), f"{os.fspath(path)}: ")


def _pairs(pairs):
    out = {}
    for k, v in pairs:
        if k in out:
            raise InputError(f"invalid JSON: duplicate key \"{k}\"")
        out[k] = v
    return out


def _int(s: str) -> int:
    if len(s.lstrip("-")) > INT_MAX_DIGITS:
        raise InputError(f"invalid JSON: an integer of more than {INT_MAX_DIGITS} digits")
    return int(s)


def _depth(obj) -> int:
    """Nesting depth of a loaded JSON value (iterative: any depth)."""
    best, stack = 0, [(obj, 1)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, (list, dict)):
            best = max(best, d)
            stack.extend((x, d + 1) for x in (v.values() if isinstance(v, dict) else v))
    return best


def loads_strict(text):
    """json.loads with the C loader's rules; InputError("invalid JSON: ...") otherwise.
    NaN and Infinity are numbers (as in json.h), for the validators to name."""
    if isinstance(text, (bytes, bytearray)):
        text = _decode(bytes(text), "")
    if text.startswith("\ufeff"):
        raise InputError("UTF-8 byte-order mark at the start (not allowed in JSON: save the "
                         "file without it)")
    try:
        obj = json.loads(text, object_pairs_hook=_pairs, parse_int=_int)
    except InputError:
        raise
    except RecursionError:
        raise InputError(f"invalid JSON: nesting deeper than {JSON_MAX_DEPTH}") from None
    except ValueError as exc:  # JSONDecodeError and int() limits
        raise InputError(f"invalid JSON: {exc}") from None
    if _depth(obj) > JSON_MAX_DEPTH + 1:  # json.h counts the top value as depth 0
        raise InputError(f"invalid JSON: nesting deeper than {JSON_MAX_DEPTH}")
    return obj


def load_json(path, cap: int = FILE_MAX_BYTES):
    """The strictly loaded JSON file at path; InputError("PATH: ...") otherwise."""
    text = read_text(path, cap)
    try:
        return loads_strict(text)
    except InputError as exc:
        raise InputError(f"{os.fspath(path)}: {exc}") from None


def check_output(path, opt: str) -> None:
    """Checks that path can be written as an output file (before a run): not empty, not a
    folder, its folder exists, and a file can be created there (a new one is created and
    removed again; an existing one is opened without truncation and without blocking).
    InputError("OPT PATH: reason") otherwise. "-" (standard output) is accepted."""
    p = os.fspath(path)
    if p == "-":
        return
    if p == "":
        raise InputError(f"{opt}: empty file name")
    try:
        st = os.stat(p)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise InputError(f"{opt} {p}: cannot write: {_why(exc)}") from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise InputError(f"{opt} {p}: is a folder, not a file")
        try:
            os.close(os.open(p, os.O_WRONLY | os.O_NONBLOCK | os.O_CLOEXEC))
        except OSError as exc:
            why = "a FIFO with no reader" if exc.errno == errno.ENXIO else _why(exc)
            raise InputError(f"{opt} {p}: cannot write: {why}") from None
        return
    folder = os.path.dirname(p) or "."
    if not os.path.isdir(folder):
        raise InputError(f"{opt} {p}: cannot write: its folder {folder} does not exist")
    try:
        os.close(os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o644))
    except OSError as exc:
        raise InputError(f"{opt} {p}: cannot create: {_why(exc)}") from None
    os.unlink(p)  # the probe leaves nothing behind


def check_out_dir(path, opt: str = "--out") -> pathlib.Path:
    """Creates the run folder path (and its parents) if missing and checks that files can be
    created in it; returns it. InputError("OPT PATH: reason") for an existing file, an empty
    name or a place where nothing can be created."""
    p = os.fspath(path)
    if p == "":
        raise InputError(f"{opt}: empty folder name")
    d = pathlib.Path(p)
    if d.exists() and not d.is_dir():
        raise InputError(f"{opt} {p}: exists and is not a folder")
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{opt} {p}: cannot create the folder: {_why(exc)}") from None
    probe = d / f".navctl-probe-{os.getpid()}"
    try:
        os.close(os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o644))
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"{opt} {p}: cannot write in the folder: {_why(exc)}") from None
    return d

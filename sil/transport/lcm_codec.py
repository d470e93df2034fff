"""Fast encode/decode of the navctl LCM types: one precompiled struct per type, its layout read
from the type's definition in msgs/navctl/*.lcm (the one source of the wire format) and
checked at start-up against lcm-gen's own encode and decode (the same bytes, the same values),
as sil.transport.can_bus.Codec does with cantools. The messages are the generated classes'
instances (arrays as tuples, 2-D arrays as lists of tuples, as lcm-gen decodes them).

    codec = lcm_codec.codec(msgs.tracker_state_t)   # msgs = sil.transport.lcm_bus.types()
    data = codec.encode(state)                       # == state.encode()
    msg = codec.decode(data)                         # == tracker_state_t.decode(data); ValueError
"""
from __future__ import annotations

import math
import re
import struct
from typing import Dict, List, Tuple

from sil import ROOT

MSGS = ROOT / "msgs" / "navctl"
_FMT = {"int8_t": "b", "int16_t": "h", "int32_t": "i", "int64_t": "q", "double": "d",
        "float": "f"}
_FIELD = re.compile(r"^\s*(\w+)\s+(\w+)((?:\[\d+\])*)\s*;")


def fields(type_name: str) -> List[Tuple[str, str, Tuple[int, ...]]]:
    """(name, struct code, array shape) of every field of msgs/navctl/TYPE.lcm, in order."""
    out = []
    for line in (MSGS / f"{type_name}.lcm").read_text().splitlines():
        line = line.split("//")[0]
        m = _FIELD.match(line)
        if m is None or m.group(1) in ("const", "package"):
            continue
        if m.group(1) not in _FMT:
            raise ValueError(f"{type_name}: field type {m.group(1)} has no fast layout")
        dims = tuple(int(d) for d in re.findall(r"\[(\d+)\]", m.group(3)))
        out.append((m.group(2), _FMT[m.group(1)], dims))
    return out


class Codec:
    """Encoder/decoder of one generated LCM type (module text)."""

    def __init__(self, lcm_type):
        self.type = lcm_type
        self.fingerprint = lcm_type._get_packed_fingerprint()
        self.fields = fields(lcm_type.__name__)
        self.struct = struct.Struct(">" + "".join(f"{math.prod(d)}{c}" if d else c
                                                  for _, c, d in self.fields))
        self.size = 8 + self.struct.size
        self.names = [n for n, _, _ in self.fields]
        self.flat = all(not d for _, _, d in self.fields)
        self._check()

    def encode(self, msg) -> bytes:
        """msg.encode()'s bytes."""
        if self.flat:
            return self.fingerprint + self.struct.pack(*[getattr(msg, n) for n in self.names])
        vals = []
        for name, _, dims in self.fields:
            v = getattr(msg, name)
            if not dims:
                vals.append(v)
            elif len(dims) == 1:
                vals.extend(v[:dims[0]])
            else:
                for row in v[:dims[0]]:
                    vals.extend(row[:dims[1]])
        return self.fingerprint + self.struct.pack(*vals)

    def decode(self, data: bytes):
        """lcm_type.decode(data) for a well-sized payload; ValueError if not one of this type."""
        if len(data) != self.size or data[:8] != self.fingerprint:
            raise ValueError("Decode error")
        vals = self.struct.unpack_from(data, 8)
        msg = self.type.__new__(self.type)
        if self.flat:
            for name, v in zip(self.names, vals):
                setattr(msg, name, v)
            return msg
        i = 0
        for name, _, dims in self.fields:
            if not dims:
                setattr(msg, name, vals[i])
                i += 1
            elif len(dims) == 1:
                setattr(msg, name, vals[i:i + dims[0]])
                i += dims[0]
            else:
                rows, cols = dims
                setattr(msg, name, [vals[i + r * cols:i + (r + 1) * cols] for r in range(rows)])
                i += rows * cols
        return msg

    def _check(self) -> None:
        """The layout gives lcm-gen's bytes and values for a sample with every field set."""
        sample = self.type()
        n = 1
        for name, code, dims in self.fields:
            def val(k):
                return (k + 0.25) * (-1) ** k if code in "df" else (k % 100) - 50
            if not dims:
                v = val(n)
                n += 1
            elif len(dims) == 1:
                v = [val(n + j) for j in range(dims[0])]
                n += dims[0]
            else:
                v = [[val(n + r * dims[1] + c) for c in range(dims[1])] for r in range(dims[0])]
                n += dims[0] * dims[1]
            setattr(sample, name, v)
        data = sample.encode()
        ref = self.type.decode(data)
        got = self.decode(data)
        if self.encode(sample) != data or len(data) != self.size or any(
                getattr(ref, f) != getattr(got, f) for f in self.names):
            raise ValueError(f"{self.type.__name__}: msgs layout disagrees with lcm-gen's code")


_CODECS: Dict[type, Codec] = {}


def codec(lcm_type) -> Codec:
    """The (cached) codec of a generated LCM type."""
    c = _CODECS.get(lcm_type)
    if c is None:
        c = _CODECS[lcm_type] = Codec(lcm_type)
    return c


def decoder(lcm_type):
    """The faster decode of lcm_type: lcm-gen's own for a flat type (one struct unpack
    already), the codec's for a type with arrays."""
    c = codec(lcm_type)
    return lcm_type.decode if c.flat else c.decode


def encoder(lcm_type):
    """The faster encode of lcm_type (msg -> bytes), as decoder()."""
    c = codec(lcm_type)
    return lcm_type.encode if c.flat else c.encode

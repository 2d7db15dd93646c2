"""The packed parameter file served at ``@PARAM/param.pck`` (MAVLink FTP, docs/mavlink.md 3.9).

Role: MAVProxy's parameter download (``param fetch``, and the download at connect) reads this
file over FTP before it falls back to PARAM_REQUEST_LIST; QGroundControl's fast path reads the
same file. The format is the one ArduPilot's ``@PARAM`` file system defines and MAVProxy's
``param_ftp`` decodes, little-endian::

    uint16 magic (0x671b; 0x671c with defaults), uint16 num_params, uint16 total_params
    per parameter:
      uint8  type | flags << 4     type 1 int8, 2 int16, 3 int32, 4 float; flag 1: has default
      uint8  (name_len - 1) << 4 | common_len
      name_len bytes: the name after the first common_len characters of the previous name
      the value (and, with the flag, the default) in the type's size

Zero bytes between entries are padding (a type is never 0); none are written. Integer
parameters take the smallest type that holds both their value and their default. The query
``withdefaults=1`` selects the second magic and writes a default for every parameter whose value
differs from it; ``start=N`` and ``count=N`` select a slice of the table (ArduPilot's options).
No docs/model.md equation.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable
from enum import IntEnum
from urllib.parse import parse_qs

from hgar_fc.params import ParamDef, ParamType

MAGIC = 0x671B
MAGIC_WITH_DEFAULTS = 0x671C
_HEADER = struct.Struct("<HHH")
_NAME_LEN_MAX = 16
_COMMON_MAX = 15
_FLAG_DEFAULT = 1


class PackedType(IntEnum):
    """Value types of the packed file."""

    INT8 = 1
    INT16 = 2
    INT32 = 3
    FLOAT = 4


_FORMATS: dict[PackedType, str] = {
    PackedType.INT8: "b",
    PackedType.INT16: "h",
    PackedType.INT32: "i",
    PackedType.FLOAT: "f",
}
_INT_RANGES = (
    (PackedType.INT8, -(1 << 7), (1 << 7) - 1),
    (PackedType.INT16, -(1 << 15), (1 << 15) - 1),
    (PackedType.INT32, -(1 << 31), (1 << 31) - 1),
)


def _packed_type(pdef: ParamDef, value: float) -> PackedType:
    if pdef.ptype is not ParamType.INT32:
        return PackedType.FLOAT
    lo, hi = min(value, pdef.default), max(value, pdef.default)
    for ptype, tmin, tmax in _INT_RANGES:
        if tmin <= lo and hi <= tmax:
            return ptype
    return PackedType.INT32


def _common_prefix(a: str, b: str) -> int:
    n = 0
    for x, y in zip(a, b, strict=False):
        if x != y:
            break
        n += 1
    return n


def pack_params(items: Iterable[tuple[ParamDef, float]], with_defaults: bool = False) -> bytes:
    """The packed file of (definition, value) pairs, in their order."""
    body = bytearray()
    previous = ""
    count = 0
    for pdef, value in items:
        name = pdef.name
        ptype = _packed_type(pdef, value)
        fmt = _FORMATS[ptype]
        has_default = with_defaults and value != pdef.default
        common = min(_common_prefix(previous, name), _COMMON_MAX, len(name) - 1)
        suffix = name[common:].encode("ascii")
        flags = _FLAG_DEFAULT if has_default else 0
        body += bytes((ptype | flags << 4, (len(suffix) - 1) << 4 | common))
        body += suffix
        cast = float if ptype is PackedType.FLOAT else int
        body += struct.pack("<" + fmt, cast(value))
        if has_default:
            body += struct.pack("<" + fmt, cast(pdef.default))
        previous = name
        count += 1
    magic = MAGIC_WITH_DEFAULTS if with_defaults else MAGIC
    return _HEADER.pack(magic, count, count) + bytes(body)


def param_file(items: list[tuple[ParamDef, float]], query: str) -> bytes:
    """The file for an FTP path's query string ("withdefaults=1", "start=N", "count=N")."""
    options = parse_qs(query)

    def number(key: str, default: int) -> int:
        try:
            return max(0, int(options.get(key, [str(default)])[0]))
        except ValueError:
            return default

    with_defaults = options.get("withdefaults", ["0"])[0] == "1"
    start = number("start", 0)
    count = number("count", len(items))
    return pack_params(items[start : start + count], with_defaults)

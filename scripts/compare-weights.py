#!/usr/bin/env python3
"""Compares the weights of two .safetensors models bit for bit, ignoring __metadata__.

    python3 scripts/compare-weights.py A.safetensors B.safetensors

Exit 0 when every tensor has the same name, dtype, shape and bytes; 1 otherwise,
with the first differing tensors and the largest absolute difference; 2 when a
file cannot be read. The metadata (training configuration, revision) is left out
on purpose: it records where a model came from, not what it computes.
"""
import json
import struct
import sys

FORMATS = {"F64": "d", "F32": "f"}


def read(path):
    with open(path, "rb") as f:
        raw = f.read()
    if len(raw) < 8:
        raise ValueError(f"{path}: shorter than the 8-byte header length")
    (n,) = struct.unpack("<Q", raw[:8])
    if 8 + n > len(raw):
        raise ValueError(f"{path}: header length {n} beyond the file ({len(raw)} bytes)")
    header = json.loads(raw[8:8 + n])
    data = raw[8 + n:]
    tensors = {}
    for name, t in header.items():
        if name == "__metadata__":
            continue
        begin, end = t["data_offsets"]
        tensors[name] = (t["dtype"], tuple(t["shape"]), data[begin:end])
    return tensors


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    try:
        a, b = read(argv[1]), read(argv[2])
    except (OSError, ValueError, KeyError) as e:
        print(f"compare-weights: {e}", file=sys.stderr)
        return 2
    differ = []
    for name in sorted(set(a) | set(b)):
        if name not in a or name not in b:
            differ.append(f"{name}: only in {argv[1] if name in a else argv[2]}")
            continue
        (da, sa, ba), (db, sb, bb) = a[name], b[name]
        if (da, sa) != (db, sb):
            differ.append(f"{name}: {da}{list(sa)} against {db}{list(sb)}")
        elif ba != bb:
            fmt = FORMATS.get(da)
            worst = ""
            if fmt:
                count = len(ba) // struct.calcsize(fmt)
                va = struct.unpack(f"<{count}{fmt}", ba)
                vb = struct.unpack(f"<{count}{fmt}", bb)
                worst = f" (largest absolute difference {max(abs(x - y) for x, y in zip(va, vb)):.3g})"
            differ.append(f"{name}: values differ{worst}")
    if differ:
        print(f"compare-weights: {argv[1]} and {argv[2]} differ in {len(differ)} of "
              f"{len(set(a) | set(b))} tensors:", file=sys.stderr)
        for line in differ[:10]:
            print(f"  {line}", file=sys.stderr)
        return 1
    print(f"compare-weights: {argv[1]} and {argv[2]}: the same {len(a)} tensors, bit for bit")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

"""Export a Flax/JAX BiLipNet parameter tree to the safetensors layout diffeocert reads.

Pure numpy: no jax, flax or safetensors package is needed. The tree is what
``orbax.checkpoint.PyTreeCheckpointer().restore(...)`` returns for the paper's
code (nested mappings ``{'params': {'BiLipBlock': {'mon_0': {'Fab0': ...}, 'uni_0':
{'W': ...}}}}``); ``state.params`` of a Flax ``TrainState`` works the same way.

The file format (https://github.com/huggingface/safetensors): an 8-byte
little-endian header length, a JSON header naming each tensor's dtype, shape and
byte range, then the raw little-endian C-order data.
"""

import json
import os
import re
import tempfile
from collections.abc import Mapping

import numpy as np

__all__ = ["export_flax", "flatten_params", "normalization_from_range", "write_safetensors"]

_LAYER = re.compile(r"^(uni|mon)_(\d+)$")
_UNI_PARAMS = {"W", "a", "b"}
_MON_PARAM = re.compile(r"^(by|Fq|fq|logmu|logtau|lognu|Fab\d+|fab\d+|b\d+)$")


def _items(tree):
    if isinstance(tree, Mapping):
        return tree.items()
    if hasattr(tree, "items"):  # e.g. flax.core.FrozenDict
        return tree.items()
    return None


def _find_blocks(tree, path=()):
    """Paths of every mapping whose keys are BiLipNet layers (uni_k / mon_k)."""
    items = _items(tree)
    if items is None:
        return []
    keys = [str(k) for k, _ in items]
    if keys and any(_LAYER.match(k) for k in keys):
        return [path]
    found = []
    for k, v in items:
        found += _find_blocks(v, path + (str(k),))
    return found


def flatten_params(params):
    """The BiLipNet layers of a Flax params tree as {tensor name: float array}.

    Names are the users' layout "params.BiLipBlock.<layer>.<param>", whatever
    levels above the layers the tree has. Raises ValueError naming the path of
    anything that is not a BiLipNet parameter (or if the tree holds no, or two,
    BiLipNets).
    """
    blocks = _find_blocks(params)
    if not blocks:
        raise ValueError("params: no BiLipNet layers (uni_0, mon_0, ...) found in the tree")
    if len(blocks) > 1:
        raise ValueError("params: several BiLipNets in the tree, at " + ", ".join("/".join(b) or "<root>" for b in blocks)
                         + "; pass the one to export")
    block = params
    for k in blocks[0]:
        block = dict(_items(block))[k]
    out = {}
    for layer, values in _items(block):
        layer = str(layer)
        where = "/".join(blocks[0] + (layer,))
        m = _LAYER.match(layer)
        if not m:
            raise ValueError(f"params: {where}: not a BiLipNet layer (expected uni_k or mon_k)")
        entries = _items(values)
        if entries is None:
            raise ValueError(f"params: {where}: expected a mapping of parameters")
        for name, value in entries:
            name = str(name)
            allowed = name in _UNI_PARAMS if m.group(1) == "uni" else bool(_MON_PARAM.match(name))
            if not allowed:
                raise ValueError(f"params: {where}/{name}: not a parameter of a {m.group(1)} layer")
            array = np.asarray(value)
            if not np.issubdtype(array.dtype, np.number):
                raise ValueError(f"params: {where}/{name}: not numeric (dtype {array.dtype})")
            if not np.all(np.isfinite(array)):
                raise ValueError(f"params: {where}/{name}: contains NaN or Inf")
            out[f"params.BiLipBlock.{layer}.{name}"] = array
    return out


def normalization_from_range(world_range, model_range=(0.0, 1.0)):
    """x_model = scale * x_world + offset mapping world_range onto model_range
    (the paper's normalize_data: [-8, 8] -> [0, 1] gives scale 1/16, offset 0.5)."""
    (w0, w1), (m0, m1) = world_range, model_range
    if w1 == w0:
        raise ValueError("normalization_from_range: empty world range")
    scale = (m1 - m0) / (w1 - w0)
    return {"scale": scale, "offset": m0 - scale * w0}


def _as_list(v, what):
    a = np.atleast_1d(np.asarray(v, dtype=np.float64))
    if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)):
        raise ValueError(f"{what}: expected a finite number or a list of numbers")
    return [float(x) for x in a]


def write_safetensors(path, tensors, metadata=None):
    """Writes {name: array} (float32 or float64) and string metadata atomically."""
    header, blobs, offset = {}, [], 0
    for name in sorted(tensors):
        a = np.asarray(tensors[name])
        if a.dtype == np.float64:
            dtype, data = "F64", np.ascontiguousarray(a, dtype="<f8")
        elif a.dtype == np.float32:
            dtype, data = "F32", np.ascontiguousarray(a, dtype="<f4")
        else:
            raise ValueError(f"{name}: dtype {a.dtype} (write float32 or float64)")
        raw = data.tobytes(order="C")
        header[name] = {"dtype": dtype, "shape": list(a.shape), "data_offsets": [offset, offset + len(raw)]}
        blobs.append(raw)
        offset += len(raw)
    if metadata:
        for k, v in metadata.items():
            if not isinstance(k, str) or not isinstance(v, str):
                raise ValueError("metadata: keys and values must be strings")
        header["__metadata__"] = dict(metadata)
    text = json.dumps(header, separators=(",", ":")).encode("utf-8")
    text += b" " * (-len(text) % 8)  # the data starts 8-byte aligned
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".diffeocert-", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(len(text).to_bytes(8, "little"))
            f.write(text)
            for b in blobs:
                f.write(b)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def export_flax(params, path, normalization=None, goal=None, tau=None, dtype=None, metadata=None):
    """Writes a Flax BiLipNet params tree as a diffeocert .safetensors model.

    params:        the tree orbax restores (or state.params): nested mappings of arrays
    path:          the output file
    normalization: x_model = scale * x_world + offset, as {"scale": s, "offset": o}
                   (numbers or one per axis) or a pair (scale, offset); certify uses
                   it when no normalisation is given
    goal:          the training goal (world coordinates), certify's default centre point
    tau:           the model's tau, required for the older lognu-tau layers
    dtype:         None keeps each array's float32/float64, or "float32" / "float64"
    metadata:      extra string metadata
    Returns path.
    """
    tensors = flatten_params(params)
    if dtype is not None:
        tensors = {k: v.astype(np.dtype(dtype)) for k, v in tensors.items()}
    tensors = {k: (v if v.dtype in (np.float32, np.float64) else v.astype(np.float32)) for k, v in tensors.items()}
    meta = {"format": "bilipnet"}
    if any(k.endswith(".lognu") for k in tensors):
        if tau is None:
            raise ValueError("export_flax: the layers use lognu (variant lognu-tau): pass tau=")
    if tau is not None:
        tau = float(tau)
        if not np.isfinite(tau) or tau < 1:
            raise ValueError("export_flax: tau must be finite and >= 1")
        meta["tau"] = repr(tau)
    if normalization is not None:
        if isinstance(normalization, Mapping):
            if set(normalization) != {"scale", "offset"}:
                raise ValueError("export_flax: normalization needs exactly the keys 'scale' and 'offset'")
            scale, offset = normalization["scale"], normalization["offset"]
        else:
            scale, offset = normalization
        scale, offset = _as_list(scale, "normalization scale"), _as_list(offset, "normalization offset")
        if any(s == 0 for s in scale):
            raise ValueError("export_flax: normalization scale must be non-zero")
        meta["normalization"] = json.dumps({"scale": scale, "offset": offset})
    if goal is not None:
        g = _as_list(goal, "goal")
        if len(g) != 2:
            raise ValueError("export_flax: goal must be a world point (x, y)")
        meta["goal_world"] = json.dumps(g)
    if metadata:
        for k, v in metadata.items():
            meta[str(k)] = str(v)
    return write_safetensors(path, tensors, meta)

"""Helpers for the Python tests: where things are, and an independent reader
of safetensors files and of the BiLipNet forward pass (numpy, from
../shared/docs/bilipnet-reference.md), to check the module against."""

import json
import os
import struct

import numpy as np

SOURCE_DIR = os.environ.get("DIFFEOCERT_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
SHARED_DIR = os.environ.get("DIFFEOCERT_SHARED_DIR", os.path.join(SOURCE_DIR, "..", "shared"))
BINARY = os.environ.get("DIFFEOCERT_BINARY", os.path.join(SOURCE_DIR, "build", "cli", "diffeocert"))


def test_vector(name):
    return os.path.join(SHARED_DIR, "testvectors", name)


def read_json(path):
    with open(path) as f:
        return json.load(f)


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


def read_safetensors(path):
    """(tensors {name: array}, metadata) read with struct/numpy only."""
    with open(path, "rb") as f:
        data = f.read()
    n = struct.unpack("<Q", data[:8])[0]
    header = json.loads(data[8:8 + n])
    meta = header.pop("__metadata__", {})
    out = {}
    base = 8 + n
    for name, e in header.items():
        dtype = {"F32": "<f4", "F64": "<f8"}[e["dtype"]]
        a, b = e["data_offsets"]
        out[name] = np.frombuffer(data[base + a:base + b], dtype=dtype).reshape(e["shape"])
    return out, meta


def nest(tensors):
    """{"params.BiLipBlock.mon_0.Fq": a} -> {"params": {"BiLipBlock": {"mon_0": {"Fq": a}}}}, as orbax restores."""
    tree = {}
    for name, value in tensors.items():
        parts = name.replace("/", ".").split(".")
        node = tree
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        node[parts[-1]] = np.array(value)
    return tree


# ---- the reference forward pass (row vectors, as in the reference) ----

def cayley(W):
    m, n = W.shape
    if n > m:
        return cayley(W.T).T
    G, H = W[:n, :], W[n:, :]
    Z = (G - G.T) + H.T @ H
    Zi = np.linalg.inv(np.eye(n) + Z)
    return np.vstack([Zi @ (np.eye(n) - Z), -2 * H @ Zi])


def reference_forward(block, x, tau=None):
    """g(x) for a BiLipBlock dict (layer -> {param: array}), x of shape (N, n), float64."""
    depth = sum(1 for k in block if k.startswith("mon_"))
    x = np.asarray(x, dtype=np.float64)

    def uni(p, x):
        W = p["W"].astype(np.float64)
        R = cayley(float(p["a"][0]) / np.linalg.norm(W) * W)
        return x @ R.T + p["b"].astype(np.float64)

    def mon(p, x):
        if "logmu" in p:
            mu = np.exp(float(p["logmu"][0]))
            nu = mu * np.exp(float(p["logtau"][0]))
        else:
            nu = np.exp(float(p["lognu"][0]))
            mu = nu / tau ** (1.0 / depth)
        gam = nu - mu
        Fq = p["Fq"].astype(np.float64)
        QT = cayley(float(p["fq"][0]) / np.linalg.norm(Fq) * Fq)
        units = []
        j = 0
        while f"Fab{j}" in p:
            units.append(p[f"Fab{j}"].shape[1])
            j += 1
        y = mu * x + p["by"].astype(np.float64)
        z = None
        off = 0
        AT_prev = None
        QT_prev = None
        for j, nj in enumerate(units):
            Fab = p[f"Fab{j}"].astype(np.float64)
            ABT = cayley(float(p[f"fab{j}"][0]) / np.linalg.norm(Fab) * Fab)
            AT, BT = ABT[:nj, :], ABT[nj:, :]
            QTj = QT[:, off:off + nj]
            ST = QTj @ AT - (QT_prev @ BT if j > 0 else 0)
            pre = np.sqrt(2 * gam) * x @ ST + p[f"b{j}"].astype(np.float64)
            if j > 0:
                pre = pre + 2 * (z @ AT_prev.T) @ BT
            z = np.maximum(pre, 0)
            y = y + np.sqrt(gam / 2) * z @ ST.T
            AT_prev, QT_prev, off = AT, QTj, off + nj
        return y

    h = uni(block["uni_0"], x)
    for k in range(depth):
        h = mon(block[f"mon_{k}"], h)
        h = uni(block[f"uni_{k + 1}"], h)
    return h


def random_block(rng, dim=2, depth=2, units=(6, 4), variant="logmu-logtau"):
    """A BiLipBlock params tree with random values, shaped as the reference lays it out."""
    block = {}
    for k in range(depth + 1):
        block[f"uni_{k}"] = {"W": rng.standard_normal((dim, dim)).astype(np.float32),
                             "a": np.array([1.3], dtype=np.float32),
                             "b": (0.1 * rng.standard_normal(dim)).astype(np.float32)}
    for k in range(depth):
        p = {"by": (0.1 * rng.standard_normal(dim)).astype(np.float32),
             "Fq": rng.standard_normal((dim, sum(units))).astype(np.float32),
             "fq": np.array([2.0], dtype=np.float32)}
        prev = 0
        for j, nj in enumerate(units):
            p[f"Fab{j}"] = rng.standard_normal((nj + prev, nj)).astype(np.float32)
            p[f"fab{j}"] = np.array([1.5], dtype=np.float32)
            p[f"b{j}"] = (0.1 * rng.standard_normal(nj)).astype(np.float32)
            prev = nj
        if variant == "logmu-logtau":
            p["logmu"] = np.array([-0.4], dtype=np.float32)
            p["logtau"] = np.array([1.1], dtype=np.float32)
        else:
            p["lognu"] = np.array([0.9], dtype=np.float32)
        block[f"mon_{k}"] = p
    return block

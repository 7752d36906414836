"""Saving and loading TEST-SAMPLE caches (``.npz`` or ``.json``; never pickle).

A file holds the polygons (inner vertices, outer apexes, triangle areas), the interior point
used for angular lookup, the shape and status, ε, the bounding box, the friction model, the
counters, and the fingerprint of the stance, which must match on loading. Everything read
back is validated (shapes, finiteness, orientation) before use.
"""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .approximation import RegionApproximation, Shape
from .exceptions import CacheFileError
from .friction_models import FrictionCone, FrictionModel, FrictionPyramid
from .polygons import PolygonPair
from .stance import Stance

if TYPE_CHECKING:
    from .test_sample import TestSampleCache

FORMAT = "stanceplan.test-sample-cache"
VERSION = 1


def _friction_to_dict(model: FrictionModel) -> dict[str, Any]:
    if isinstance(model, FrictionPyramid):
        return {"kind": "pyramid", "sides": model.sides, "inscribed": model.inscribed}
    return {"kind": "cone"}


def _friction_from_dict(data: Any) -> FrictionModel:
    if not isinstance(data, dict) or data.get("kind") not in ("cone", "pyramid"):
        raise ValueError(f"unknown friction model {data!r}")
    if data["kind"] == "cone":
        return FrictionCone()
    return FrictionPyramid(int(data["sides"]), bool(data["inscribed"]))


def _payload(cache: TestSampleCache) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    approx = cache.approx
    approx.initialize()
    meta: dict[str, Any] = {
        "format": FORMAT, "version": VERSION, "stance": cache.stance.fingerprint(),
        "eps": cache.eps, "box_half_width": approx.box_half_width,
        "friction": _friction_to_dict(approx.friction), "shape": approx.shape.value,
        "unbounded": approx.unbounded, "eta0": approx.eta0, "alpha0": approx.alpha0,
        "counters": {"socps": approx.socps, "box_socps": approx.box_socps,
                     "initial_socps": approx.initial_socps,
                     "queries": cache.queries, "hits": cache.hits, "updates": cache.updates,
                     "declared": cache.declared},
    }
    arrays: dict[str, np.ndarray] = {}
    if approx.pair is not None:
        pair = approx.pair
        arrays = {"vertices": pair.inner_vertices(), "apexes": pair.apexes(),
                  "areas": pair.areas(), "center": np.array([pair.cx, pair.cy])}
    elif approx.segment is not None:
        arrays = {"segment": approx.segment}
    return meta, arrays


def save_cache(cache: TestSampleCache, path: Path) -> None:
    """Write ``cache`` to ``path``; the suffix (``.npz`` or ``.json``) picks the format."""
    meta, arrays = _payload(cache)
    suffix = path.suffix.lower()
    if suffix == ".json":
        doc = dict(meta)
        doc["arrays"] = {k: v.tolist() for k, v in arrays.items()}
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(doc))
        tmp.replace(path)
    elif suffix == ".npz":
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(tmp, meta=np.array(json.dumps(meta)), **arrays)  # type: ignore[arg-type]
        tmp.replace(path)
    else:
        raise CacheFileError("cache files must end in .npz or .json", path=str(path))


def _read(path: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    suffix = path.suffix.lower()
    try:
        if suffix == ".json":
            doc = json.loads(path.read_text())
            if not isinstance(doc, dict):
                raise ValueError("not a JSON object")
            raw = doc.pop("arrays", {})
            if not isinstance(raw, dict):
                raise ValueError("'arrays' is not an object")
            arrays = {k: np.asarray(v, dtype=float) for k, v in raw.items()}
            return doc, arrays
        if suffix == ".npz":
            with np.load(path, allow_pickle=False) as data:
                meta = json.loads(str(data["meta"]))
                arrays = {k: np.asarray(data[k], dtype=float) for k in data.files if k != "meta"}
            if not isinstance(meta, dict):
                raise ValueError("metadata is not an object")
            return meta, arrays
    except OSError as exn:
        raise CacheFileError(f"cannot read: {exn}", path=str(path)) from exn
    except (ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as exn:
        raise CacheFileError(f"corrupt cache file: {exn}", path=str(path)) from exn
    raise CacheFileError("cache files must end in .npz or .json", path=str(path))


def load_cache(path: Path, stance: Stance) -> TestSampleCache:
    """Read a cache written by :func:`save_cache` for ``stance``; validates everything."""
    from .test_sample import TestSampleCache

    meta, arrays = _read(path)
    where = str(path)
    if meta.get("format") != FORMAT:
        raise CacheFileError(f"not a TEST-SAMPLE cache (format {meta.get('format')!r})",
                             path=where)
    if meta.get("version") != VERSION:
        raise CacheFileError(f"unsupported cache version {meta.get('version')!r}", path=where)
    if meta.get("stance") != stance.fingerprint():
        raise CacheFileError("this cache was saved for a different stance", path=where)
    try:
        friction = _friction_from_dict(meta["friction"])
        eps = float(meta["eps"])
        box = float(meta["box_half_width"])
        shape = Shape(meta["shape"])
        counters = meta["counters"]
        approx = RegionApproximation(stance, friction, box)
        cache = TestSampleCache(stance, eps, approximation=approx)
    except (KeyError, ValueError, TypeError) as exn:
        raise CacheFileError(f"corrupt cache metadata: {exn}", path=where) from exn
    for name, arr in arrays.items():
        if not np.all(np.isfinite(arr)):
            raise CacheFileError(f"array {name!r} holds non-finite values", path=where)
    if shape is Shape.POLYGON:
        for name in ("vertices", "apexes", "areas", "center"):
            if name not in arrays:
                raise CacheFileError(f"missing array {name!r}", path=where)
        v, w, a = arrays["vertices"], arrays["apexes"], arrays["areas"]
        n = len(v)
        if v.ndim != 2 or v.shape[1] != 2 or n < 3 or w.shape != v.shape or a.shape != (n,):
            raise CacheFileError("polygon arrays have inconsistent shapes", path=where)
        _check_polygon(v, w, a, approx.exact_height, where)
        approx.pair = PolygonPair(v, w, approx.exact_height)  # areas recomputed from geometry
    elif shape in (Shape.SEGMENT, Shape.POINT):
        seg = arrays.get("segment")
        if seg is None or seg.ndim != 2 or seg.shape[1] != 2 or len(seg) not in (1, 2):
            raise CacheFileError("missing or malformed 'segment'", path=where)
        approx.segment = seg
    elif shape is not Shape.EMPTY:
        raise CacheFileError(f"unexpected shape {shape.value!r}", path=where)
    approx.shape = shape
    try:
        # "touched_box": the name of the flag before the box could grow (same meaning then).
        approx.unbounded = bool(meta.get("unbounded", meta.get("touched_box", False)))
        if approx.unbounded and hasattr(approx.solver, "unbounded"):
            approx.solver.unbounded = True  # certified already: no new certificates
        approx.eta0 = int(meta.get("eta0", 0))
        approx.alpha0 = float(meta.get("alpha0", 0.0))
        approx.socps = int(counters["socps"])
        approx.box_socps = int(counters.get("box_socps", 0))
        approx.initial_socps = int(counters["initial_socps"])
        cache.queries = int(counters["queries"])
        cache.hits = int(counters["hits"])
        cache.updates = int(counters["updates"])
        cache.declared = int(counters["declared"])
    except (KeyError, ValueError, TypeError) as exn:
        raise CacheFileError(f"corrupt counters: {exn}", path=where) from exn
    cache._pair = approx.pair
    return cache


def _check_polygon(v: np.ndarray, w: np.ndarray, a: np.ndarray, tol: float, where: str) -> None:
    nxt = np.roll(v, -1, axis=0)
    edge = nxt - v
    prev_edge = np.roll(edge, 1, axis=0)
    turn = prev_edge[:, 0] * edge[:, 1] - prev_edge[:, 1] * edge[:, 0]
    scale = max(float(np.max(np.abs(v))), 1.0)
    if np.any(turn < -tol * scale) or np.sum(v[:, 0] * nxt[:, 1] - v[:, 1] * nxt[:, 0]) <= 0:
        raise CacheFileError("inner polygon is not convex and counter-clockwise", path=where)
    if np.any(a < 0) or not math.isfinite(float(a.sum())):
        raise CacheFileError("negative triangle areas", path=where)
    rel = w - v
    height = (edge[:, 0] * rel[:, 1] - edge[:, 1] * rel[:, 0])
    if np.any(height > tol * scale * np.linalg.norm(edge, axis=1) + 1e-12):
        raise CacheFileError("an outer apex lies inside the inner polygon", path=where)

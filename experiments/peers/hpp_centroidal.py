"""Adapter to the static-equilibrium tests of hpp-centroidal-dynamics (a peer to compare with).

hpp-centroidal-dynamics (PyPI ``hpp-centroidal-dynamics``, a cmeel wheel; probed with 9.0.2,
whose headers and Python binding match the upstream 6.0.0 sources) tests whether a centre of
mass (CM) is in static equilibrium on a set of point contacts with Coulomb friction, by three
algorithms: a primal LP ("LP"), its dual ("DLP") and a precomputed polytope ("PP", the 6-D
wrench cone turned into inequalities by cddlib when the contacts are set). This module wraps it
behind plain data (positions, normals, one friction coefficient, mass) and a 2-D query.

Loading (:func:`load`)
    The wheel puts its shared libraries in ``<purelib>/cmeel.prefix/lib`` and the extension
    module in ``<purelib>/cmeel.prefix/lib/pythonX.Y/site-packages`` (put on ``sys.path`` by the
    wheel's ``cmeel.pth``). The extension ``hpp_centroidal_dynamics.so`` and
    ``libhpp-centroidal-dynamics.so`` carry no RUNPATH, so a plain ``import`` fails with
    ``ImportError: libhpp-centroidal-dynamics.so: cannot open shared object file``. ``load()``
    fixes that in-process: it preloads, with ``ctypes.CDLL(path, mode=os.RTLD_LOCAL)`` and in
    this order, ``libcdd.so.0``, ``libCoinUtils.so.3``, ``libClp.so.1``, ``libqpOASES.so.3.2``,
    ``libeigenpy.so`` and ``libhpp-centroidal-dynamics.so`` (the boost libraries, Clp's own
    dependencies and eigenpy's are then found through those libraries' ``$ORIGIN`` RUNPATH).
    The dynamic loader matches the extension's DT_NEEDED entries against the sonames already
    loaded, so ``RTLD_LOCAL`` suffices and nothing is exported to the global symbol scope. The
    alternative is ``LD_LIBRARY_PATH=<purelib>/cmeel.prefix/lib`` set before the process starts.
    The folder is found from ``sysconfig.get_paths()`` (purelib, platlib), the installed
    distribution's own location, and ``sys.path``. If the package is absent, ``load()`` raises
    :class:`HppUnavailableError` (an ``ImportError``) with a one-line message.

The hpp API used (binding of ``centroidal_dynamics::Equilibrium``)
    * ``Equilibrium(name: str, mass: float, generatorsPerContact: int[, solver: SolverLP =
      SOLVER_LP_QPOASES[, useWarmStart: bool = True[, max_num_cdd_trials: int = 0[,
      canonicalize_cdd_matrix: bool = False]]]])``; gravity is fixed at (0, 0, -9.81).
    * ``setNewContacts(P: ndarray (n, 3), N: ndarray (n, 3), mu: float,
      alg: EquilibriumAlgorithm) -> bool`` with ``EQUILIBRIUM_ALGORITHM_PP``, ``_DLP``, ``_LP``.
    * PP: ``checkRobustEquilibrium(com: ndarray (3,)) -> (LP_status, bool)``.
    * LP, DLP: ``computeEquilibriumRobustness(com: ndarray (3,)) -> (LP_status, float)``; the
      CM is in equilibrium iff the status is OPTIMAL and the robustness is >= 0.
    * ``getPolytopeInequalities() -> (H, h)`` (PP only), used here as a sanity check.
    Arrays must be float numpy arrays (a Python list is refused by the binding).

``LP_status`` values: UNKNOWN = -1, OPTIMAL = 0 (solved; the answer holds), INFEASIBLE = 1 (no
force distribution at all: not in equilibrium; for DLP hpp swaps the dual's INFEASIBLE and
UNBOUNDED so the code always speaks of the primal), UNBOUNDED = 2 (unbounded robustness: taken as
in equilibrium), MAX_ITER_REACHED = 3 and ERROR = 4 (the solver gave up). UNKNOWN,
MAX_ITER_REACHED and ERROR are hpp errors here: the query answers ``False`` and is counted in
:attr:`HppEquilibrium.error_count` (per status in :attr:`HppEquilibrium.status_counts`);
:meth:`HppEquilibrium.evaluate` returns the flag with the answer. The robustness returned with a
non-OPTIMAL status is uninitialised memory in hpp: never use it.

What hpp does that one must know
    * Friction cones are inner (inscribed) pyramids: generator j of a contact is
      ``normalize(n + mu (sin t_j T1 + cos t_j T2))`` with ``t_j = pi/4 + 2 pi j / edges``, on the
      cone's surface. The tangents are ``T1 = n x (0, 1, 0)`` (``n x (1, 0, 0)`` if n is along Y)
      and ``T2 = n x T1``: the pyramid's orientation is fixed by the world Y axis, so with 4 edges
      the answers change with the stance's yaw (the 4-edge pyramid only reaches ``mu / sqrt 2``
      along T1 and T2). Normals must be unit vectors (within 1e-4, otherwise
      ``setNewContacts`` fails): this adapter normalises them.
    * PP: cddlib can fail ("numerical instability in cddlib"): ``setNewContacts`` then returns
      False, and ``checkRobustEquilibrium`` still answers OPTIMAL with *True for every CM*
      (empty inequality set). Fewer than 6 generators in all (one contact with 4 edges) gives the
      same empty set with ``setNewContacts`` returning True. Both are caught here
      (:attr:`HppEquilibrium.setup_ok` False; queries then answer False and count as errors).
      ``cdd_trials`` > 0 lets hpp retry with contacts perturbed by up to 2e-3 (random, seeded by
      ``time()``: not reproducible). Whether cddlib fails can hinge on 1e-9 changes of the
      input, and next to such a configuration PP can also be silently wrong (probe: the
      inclined quadruped yawed by 45.1 deg, 4 edges, 5 of 1500 points "stable" by PP where LP
      and DLP give robustness -0.7 to -2.6 N).
    * PP on a wrench cone that is not full-dimensional (fewer than 3 non-collinear contacts)
      answers "stable" on a set of positive area where LP and DLP find none (the true set is a
      segment or a point). The likely cause, in the upstream source: cddlib's equality rows are
      turned into inequalities with single-index ``m_H(i) = -m_H(j)``, copying one coefficient
      of a freshly resized matrix instead of a row. Caught here from the rank of the contact
      wrench span (:attr:`HppEquilibrium.wrench_rank` < 6 makes a PP setup fail).
    * LP (primal) with qpOASES is slow (about 0.05, 0.3-2, 1-25 ms per query at 4, 8, 16
      edges) and often stops at MAX_ITER_REACHED far outside the support region (a third of
      the queries on the flat quadruped at 16 edges in a 1.4 m box): those are errors here.
    * hpp prints its messages with ``printf`` on the process's C stdout (not through Python);
      :func:`native_stdout_silenced` redirects file descriptor 1 while hpp runs
      (``quiet=True`` does it for setup and for :meth:`HppEquilibrium.contains_many`).
    * CM height: with gravity only, the static-equilibrium set of CM positions is a vertical
      prism (the CM enters through ``c x m g``, blind to ``c_z``), so the height does not matter;
      the 3-D CM passed to hpp is ``(x, y, z_ref)`` with ``z_ref`` the mean contact height.
    * hpp's gravity is fixed: a gravity ``(0, 0, -g)`` is accepted for any ``g > 0`` by giving
      hpp the mass ``mass * g / 9.81`` (same weight, same robustness in newtons).
"""

from __future__ import annotations

import contextlib
import ctypes
import glob
import importlib
import importlib.metadata
import json
import math
import os
import sys
import sysconfig
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ALGORITHMS",
    "HPP_GRAVITY",
    "HppEquilibrium",
    "HppUnavailableError",
    "Query",
    "load",
    "native_stdout_silenced",
    "version",
]

DISTRIBUTION = "hpp-centroidal-dynamics"
MODULE = "hpp_centroidal_dynamics"
HPP_GRAVITY = 9.81
"""Gravity (m/s^2) hard-wired in hpp: its gravity vector is (0, 0, -9.81)."""

Algorithm = Literal["PP", "DLP", "LP"]
ALGORITHMS: tuple[Algorithm, ...] = ("PP", "DLP", "LP")
_ALGORITHM_ENUM = {
    "PP": "EQUILIBRIUM_ALGORITHM_PP",
    "DLP": "EQUILIBRIUM_ALGORITHM_DLP",
    "LP": "EQUILIBRIUM_ALGORITHM_LP",
}
_SOLVER_ENUM = {"qpoases": "SOLVER_LP_QPOASES", "clp": "SOLVER_LP_CLP"}

# Libraries to preload, in dependency order (glob patterns inside cmeel.prefix/lib). Those with
# a usable $ORIGIN RUNPATH of their own (boost, Clp's and eigenpy's dependencies) need no entry.
_PRELOAD = (
    "libcdd.so*",
    "libCoinUtils.so*",
    "libClp.so*",
    "libqpOASES.so*",
    "libeigenpy.so*",
    "libhpp-centroidal-dynamics.so*",
)

_STATUS_NAMES = {
    -1: "UNKNOWN",
    0: "OPTIMAL",
    1: "INFEASIBLE",
    2: "UNBOUNDED",
    3: "MAX_ITER_REACHED",
    4: "ERROR",
}
_OPTIMAL, _INFEASIBLE, _UNBOUNDED = 0, 1, 2
SETUP_FAILED = "SETUP_FAILED"
"""Status reported for every query on an object whose setup failed."""

_module: ModuleType | None = None


class HppUnavailableError(ImportError):
    """hpp-centroidal-dynamics is not installed, or its Python binding cannot be loaded."""


def _prefix_candidates() -> list[Path]:
    """Folders that may hold ``cmeel.prefix``, most likely first, without duplicates."""
    roots: list[Path] = []
    paths = sysconfig.get_paths()
    for key in ("purelib", "platlib"):
        if key in paths:
            roots.append(Path(paths[key]))
    with contextlib.suppress(importlib.metadata.PackageNotFoundError):
        roots.append(Path(str(importlib.metadata.distribution(DISTRIBUTION).locate_file(""))))
    roots.extend(Path(p) for p in sys.path if p)
    seen: set[Path] = set()
    found: list[Path] = []
    for root in roots:
        prefix = root / "cmeel.prefix"
        if prefix not in seen:
            seen.add(prefix)
            found.append(prefix)
    return found


def _find_prefix() -> Path | None:
    """The ``cmeel.prefix`` folder holding ``libhpp-centroidal-dynamics.so``, if any."""
    for prefix in _prefix_candidates():
        if glob.glob(str(prefix / "lib" / "libhpp-centroidal-dynamics.so*")):
            return prefix
    return None


def _preload(libdir: Path) -> None:
    """Load the hpp libraries of ``libdir`` by path, so that their sonames are known."""
    pending = []
    for pattern in _PRELOAD:
        matches = sorted(glob.glob(str(libdir / pattern)), key=len)
        if not matches:
            raise HppUnavailableError(f"{DISTRIBUTION}: {pattern} missing from {libdir}")
        pending.append(matches[0])
    # The list is in dependency order; a few extra passes cope with a reordering in a future
    # wheel without a hard failure.
    last_error = ""
    for _ in range(len(pending)):
        failed = []
        for path in pending:
            try:
                ctypes.CDLL(path, mode=os.RTLD_LOCAL)
            except OSError as exc:
                failed.append(path)
                last_error = str(exc)
        if not failed:
            return
        if len(failed) == len(pending):
            break
        pending = failed
    raise HppUnavailableError(f"{DISTRIBUTION}: cannot load its libraries: {last_error}")


def load() -> ModuleType:
    """Import and return the ``hpp_centroidal_dynamics`` module (cached after the first call).

    Raises:
        HppUnavailableError: the package is not installed or its binding does not load.
    """
    global _module
    if _module is not None:
        return _module
    try:
        importlib.metadata.version(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        raise HppUnavailableError(
            f"{DISTRIBUTION} is not installed (pip install {DISTRIBUTION})"
        ) from None
    prefix = _find_prefix()
    if prefix is not None:
        pyver = f"python{sys.version_info.major}.{sys.version_info.minor}"
        sitelib = str(prefix / "lib" / pyver / "site-packages")
        if Path(sitelib).is_dir() and sitelib not in sys.path:
            sys.path.append(sitelib)
        _preload(prefix / "lib")
    try:
        module = importlib.import_module(MODULE)
    except ImportError as exc:
        where = "no cmeel.prefix found" if prefix is None else f"prefix {prefix}"
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise HppUnavailableError(f"{DISTRIBUTION}: {message} ({where})") from exc
    if not hasattr(module, "Equilibrium"):
        raise HppUnavailableError(f"{DISTRIBUTION}: {MODULE} has no Equilibrium class")
    _module = module
    return module


def version() -> str:
    """Installed version of the hpp-centroidal-dynamics distribution ('' if absent)."""
    try:
        return importlib.metadata.version(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        return ""


@contextlib.contextmanager
def native_stdout_silenced() -> Iterator[None]:
    """Send file descriptor 1 (C ``stdout``, where hpp ``printf``s) to /dev/null meanwhile.

    This acts on the whole process (other threads' output to fd 1 goes too); Python's
    ``sys.stdout`` is flushed first so that its buffer is not lost. If fd 1 cannot be
    duplicated, nothing is redirected.
    """
    with contextlib.suppress(AttributeError, ValueError, OSError):
        sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:
        yield
        return
    libc_fflush = _libc_fflush()
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        if libc_fflush is not None:
            libc_fflush(None)
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def _libc_fflush() -> Any:
    """libc's ``fflush`` (called with NULL to flush C stdio buffers), or None."""
    try:
        return ctypes.CDLL(None).fflush
    except (OSError, AttributeError):
        return None


class Query(NamedTuple):
    """Full answer to one CM query.

    Attributes:
        stable: whether hpp says the CM is in static equilibrium (False on any error).
        status: hpp's ``LP_status`` name (``OPTIMAL``, ``INFEASIBLE``, ...) or ``SETUP_FAILED``.
        robustness: LP/DLP robustness (hpp's e_max, in newtons; >= 0 means stable); ``inf``
            for UNBOUNDED, ``nan`` for PP and whenever hpp gave no usable value.
        error: True when hpp failed (UNKNOWN, MAX_ITER_REACHED, ERROR or a failed setup).
    """

    stable: bool
    status: str
    robustness: float
    error: bool


def _single_mu(mu: float | Sequence[float] | ArrayLike) -> float:
    """The one friction coefficient of a stance; ValueError if its contacts differ."""
    values = np.atleast_1d(np.asarray(mu, dtype=float)).ravel()
    if values.size == 0:
        raise ValueError("no friction coefficient given")
    if not np.all(np.isfinite(values)) or np.any(values < 0.0):
        raise ValueError(f"friction coefficients must be finite and >= 0, got {values}")
    if np.ptp(values) > 1e-12 * max(1.0, float(np.max(values))):
        raise ValueError(
            "hpp-centroidal-dynamics takes one friction coefficient for all contacts; "
            f"this stance has {sorted(set(values.tolist()))}"
        )
    return float(values[0])


def _hpp_mass(mass: float, gravity: ArrayLike) -> float:
    """Mass to give hpp (whose gravity is -9.81 z) for the same weight under ``gravity``."""
    g = np.asarray(gravity, dtype=float).reshape(-1)
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise ValueError(f"gravity must be a finite 3-vector, got {gravity!r}")
    magnitude = float(np.linalg.norm(g))
    if magnitude == 0.0 or g[2] >= 0.0 or math.hypot(g[0], g[1]) > 1e-9 * magnitude:
        raise ValueError(f"hpp needs gravity of the form (0, 0, -g) with g > 0, got {g.tolist()}")
    return mass * (-float(g[2])) / HPP_GRAVITY


def _wrench_rank(positions: NDArray[np.float64], normals: NDArray[np.float64], mu: float) -> int:
    """Dimension of the span of the contact wrenches (f, p x f), f in each friction cone."""
    # With friction the generators of a cone span R^3; without, only the normal.
    forces = [np.eye(3) if mu > 0.0 else n.reshape(3, 1) for n in normals]
    columns = [
        np.vstack([f, np.cross(p, f, axis=0)]) for p, f in zip(positions, forces, strict=True)
    ]
    return int(np.linalg.matrix_rank(np.hstack(columns)))


class HppEquilibrium:
    """hpp-centroidal-dynamics' static-equilibrium test for one stance, queried in (x, y).

    Args:
        positions: contact points, (n, 3), world frame, z up.
        normals: contact normals (n, 3), pointing into the robot (the direction of the normal
            force); normalised here.
        mu: the friction coefficient: a float, or one per contact (all equal, else ValueError).
        mass: robot mass (kg), > 0.
        edges: generators per friction cone (hpp's generatorsPerContact), >= 3; 4, 8, 16 usual.
        algorithm: "PP" (precomputed polytope), "DLP" (dual LP) or "LP" (primal LP).
        gravity: gravity vector; must be (0, 0, -g), g > 0 (ValueError otherwise).
        solver: LP solver, "qpoases" (hpp's default) or "clp". CLP gave wrong answers on the
            inclined-quadruped stances in our probe: keep qpOASES unless testing CLP.
        warm_start: hpp's useWarmStart (default True, as in hpp; qpOASES hot-starts).
        cdd_trials: hpp's max_num_cdd_trials for PP (default 0: no perturbed retry).
        com_height: CM height passed to hpp; default the mean contact height (it does not
            change the answer, see the module docstring).
        quiet: silence hpp's C-level prints during setup and :meth:`contains_many`.
        name: name given to the hpp object.

    Attributes:
        setup_ok: False if hpp could not set the contacts up (queries then answer False).
        setup_message: why, when ``setup_ok`` is False.
        setup_seconds: time spent in hpp's constructor and ``setNewContacts``.
        n_inequalities: PP only, rows of hpp's 6-D polytope (0 otherwise).
        wrench_rank: dimension of the span of the contact wrenches (6 unless the contacts are
            fewer than 3 or collinear); PP needs 6.
        error_count: queries that hit an hpp error so far.
        status_counts: queries per non-OPTIMAL status name so far.

    Raises:
        HppUnavailableError: hpp-centroidal-dynamics cannot be loaded.
        ValueError: malformed input, several friction coefficients, or a non-vertical gravity.
    """

    def __init__(
        self,
        positions: ArrayLike,
        normals: ArrayLike,
        mu: float | Sequence[float] | ArrayLike,
        mass: float,
        edges: int = 4,
        algorithm: Algorithm = "PP",
        gravity: ArrayLike = (0.0, 0.0, -HPP_GRAVITY),
        *,
        solver: Literal["qpoases", "clp"] = "qpoases",
        warm_start: bool = True,
        cdd_trials: int = 0,
        com_height: float | None = None,
        quiet: bool = True,
        name: str = "stanceplan-peer",
    ) -> None:
        P = np.array(positions, dtype=float, ndmin=2)
        N = np.array(normals, dtype=float, ndmin=2)
        if P.ndim != 2 or P.shape[1] != 3 or P.shape[0] == 0:
            raise ValueError(f"positions must be (n, 3) with n >= 1, got shape {P.shape}")
        if N.shape != P.shape:
            raise ValueError(f"normals must have the shape of positions {P.shape}, got {N.shape}")
        if not (np.all(np.isfinite(P)) and np.all(np.isfinite(N))):
            raise ValueError("positions and normals must be finite")
        norms = np.linalg.norm(N, axis=1)
        if np.any(norms < 1e-9):
            raise ValueError("a contact normal is zero")
        if algorithm not in _ALGORITHM_ENUM:
            raise ValueError(f"algorithm must be one of {ALGORITHMS}, got {algorithm!r}")
        if solver not in _SOLVER_ENUM:
            raise ValueError(f"solver must be one of {tuple(_SOLVER_ENUM)}, got {solver!r}")
        if int(edges) != edges or edges < 3:
            raise ValueError(f"edges must be an integer >= 3, got {edges!r}")
        if not (math.isfinite(mass) and mass > 0.0):
            raise ValueError(f"mass must be > 0, got {mass!r}")
        if cdd_trials < 0:
            raise ValueError(f"cdd_trials must be >= 0, got {cdd_trials!r}")

        self.positions: NDArray[np.float64] = np.ascontiguousarray(P)
        self.normals: NDArray[np.float64] = np.ascontiguousarray(N / norms[:, None])
        self.mu: float = _single_mu(mu)
        self.mass: float = float(mass)
        self.hpp_mass: float = _hpp_mass(float(mass), gravity)
        self.edges: int = int(edges)
        self.algorithm: Algorithm = algorithm
        self.solver: str = solver
        self.quiet: bool = quiet
        self.com_height: float = (
            float(np.mean(P[:, 2])) if com_height is None else float(com_height)
        )
        self.setup_ok: bool = True
        self.setup_message: str = ""
        self.n_inequalities: int = 0
        self.wrench_rank: int = _wrench_rank(self.positions, self.normals, self.mu)
        self.error_count: int = 0
        self.status_counts: dict[str, int] = {}

        hpp = load()
        self._is_pp = algorithm == "PP"
        self._com: NDArray[np.float64] = np.array([0.0, 0.0, self.com_height])
        start = time.perf_counter()
        with self._silenced():
            self._eq: Any = hpp.Equilibrium(
                name,
                self.hpp_mass,
                self.edges,
                getattr(hpp, _SOLVER_ENUM[solver]),
                bool(warm_start),
                int(cdd_trials),
            )
            ok = bool(
                self._eq.setNewContacts(
                    self.positions, self.normals, self.mu, getattr(hpp, _ALGORITHM_ENUM[algorithm])
                )
            )
        self.setup_seconds: float = time.perf_counter() - start
        if not ok:
            self._fail("setNewContacts returned False" + (" (cddlib)" if self._is_pp else ""))
        elif self._is_pp and self.wrench_rank < 6:
            self._fail(
                f"the contact wrenches span {self.wrench_rank} < 6 dimensions (fewer than 3 "
                "non-collinear contacts): hpp's PP answers wrongly on such cones"
            )
        elif self._is_pp:
            with self._silenced():
                H, _h = self._eq.getPolytopeInequalities()
            self._check_polytope(np.asarray(H, dtype=float))

    @classmethod
    def from_stance(
        cls, stance: dict[str, Any], edges: int = 4, algorithm: Algorithm = "PP", **kwargs: Any
    ) -> HppEquilibrium:
        """Build from a stance dict ``{"mass", "gravity", "contacts": [{"position", "normal",
        "friction"}]}`` (the format of the stance JSON files)."""
        contacts = stance["contacts"]
        return cls(
            [c["position"] for c in contacts],
            [c["normal"] for c in contacts],
            [c["friction"] for c in contacts],
            float(stance["mass"]),
            edges,
            algorithm,
            stance.get("gravity", (0.0, 0.0, -HPP_GRAVITY)),
            **kwargs,
        )

    def _silenced(self) -> contextlib.AbstractContextManager[None]:
        """A fresh context silencing hpp's prints if ``quiet``, else doing nothing."""
        return native_stdout_silenced() if self.quiet else contextlib.nullcontext()

    def _fail(self, message: str) -> None:
        self.setup_ok = False
        self.setup_message = message

    def _check_polytope(self, H: NDArray[np.float64]) -> None:
        """PP sanity check: hpp answers 'stable' everywhere when its inequality set is empty.

        The binding's ``getPolytopeInequalities`` drops hpp's status and returns a 6 x 6 zero
        matrix when hpp refuses, and a 0-row one when cddlib gave no inequality.
        """
        rows = int(H.shape[0]) if H.ndim == 2 else 0
        if rows == 0 or not np.all(np.isfinite(H)) or not np.any(H != 0.0):
            self._fail(
                "empty, zero or non-finite polytope (cddlib could not project the wrench "
                "cone; fewer than 6 generators in all?)"
            )
        else:
            self.n_inequalities = rows

    def _count(self, status: str, error: bool) -> None:
        self.status_counts[status] = self.status_counts.get(status, 0) + 1
        if error:
            self.error_count += 1

    def evaluate(self, x: float, y: float) -> Query:
        """Answer, status, robustness and error flag for the CM at (x, y)."""
        if not self.setup_ok:
            self._count(SETUP_FAILED, True)
            return Query(False, SETUP_FAILED, math.nan, True)
        com = self._com
        com[0] = x
        com[1] = y
        if self._is_pp:
            raw, value = self._eq.checkRobustEquilibrium(com)
            code = int(raw)
            stable = bool(value)
            robustness = math.nan
        else:
            raw, value = self._eq.computeEquilibriumRobustness(com)
            code = int(raw)
            robustness = float(value) if code == _OPTIMAL else math.nan
            stable = code == _OPTIMAL and robustness >= 0.0
        name = _STATUS_NAMES.get(code, f"STATUS_{code}")
        if code == _OPTIMAL:
            return Query(stable, name, robustness, False)
        if code == _INFEASIBLE:
            self._count(name, False)
            return Query(False, name, math.nan, False)
        if code == _UNBOUNDED and not self._is_pp:
            self._count(name, False)
            return Query(True, name, math.inf, False)
        self._count(name, True)
        return Query(False, name, math.nan, True)

    def contains(self, x: float, y: float) -> bool:
        """Whether the CM at horizontal position (x, y) is in static equilibrium per hpp.

        An hpp error answers False (and is counted in :attr:`error_count`). hpp may print to
        the C stdout here; wrap loops in :func:`native_stdout_silenced` to silence it.
        """
        if not self.setup_ok:
            self._count(SETUP_FAILED, True)
            return False
        com = self._com
        com[0] = x
        com[1] = y
        if self._is_pp:
            raw, value = self._eq.checkRobustEquilibrium(com)
            if raw == _OPTIMAL:
                return bool(value)
        else:
            raw, value = self._eq.computeEquilibriumRobustness(com)
            if raw == _OPTIMAL:
                return bool(value >= 0.0)
        return self._non_optimal(int(raw))

    def _non_optimal(self, code: int) -> bool:
        name = _STATUS_NAMES.get(code, f"STATUS_{code}")
        if code == _INFEASIBLE:
            self._count(name, False)
            return False
        if code == _UNBOUNDED and not self._is_pp:
            self._count(name, False)
            return True
        self._count(name, True)
        return False

    def contains_many(self, points: ArrayLike) -> NDArray[np.bool_]:
        """:meth:`contains` for each row of a (k, 2) array of (x, y); a bool array (k,)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        out = np.zeros(pts.shape[0], dtype=bool)
        with self._silenced():
            contains = self.contains
            for i, (x, y) in enumerate(pts.tolist()):
                out[i] = contains(x, y)
        return out

    def evaluate_many(
        self, points: ArrayLike
    ) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.bool_]]:
        """:meth:`evaluate` for each row of (k, 2) points: (stable, robustness, error) arrays."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        stable = np.zeros(pts.shape[0], dtype=bool)
        robustness = np.full(pts.shape[0], np.nan)
        error = np.zeros(pts.shape[0], dtype=bool)
        with self._silenced():
            for i, (x, y) in enumerate(pts.tolist()):
                q = self.evaluate(x, y)
                stable[i], robustness[i], error[i] = q.stable, q.robustness, q.error
        return stable, robustness, error

    def __repr__(self) -> str:
        return (
            f"HppEquilibrium(n={self.positions.shape[0]}, mu={self.mu}, mass={self.mass}, "
            f"edges={self.edges}, algorithm={self.algorithm!r}, setup_ok={self.setup_ok})"
        )


def _default_stance_dir() -> Path:
    shared = Path("/work/shared/stances")
    return shared if shared.is_dir() else Path(__file__).resolve().parents[1] / "stances"


def _main(argv: Sequence[str] | None = None) -> int:
    """Smoke run: every stance x edges (4, 8, 16) x algorithm (PP, DLP, LP)."""
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--stances", type=Path, default=_default_stance_dir())
    parser.add_argument("--queries", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--margin", type=float, default=0.3, help="box margin around contacts (m)")
    parser.add_argument(
        "--budget",
        type=float,
        default=2.0,
        help="seconds of queries per configuration at most (LP at 16 edges is ms per query)",
    )
    args = parser.parse_args(argv)

    try:
        load()
    except HppUnavailableError as exc:
        print(f"skipped: {exc}")
        return 1
    files = sorted(args.stances.glob("*.json"))
    if not files:
        print(f"no stance files in {args.stances}")
        return 1
    print(f"hpp-centroidal-dynamics {version()}, stances from {args.stances}")
    print(
        f"{'stance':<24}{'edges':>5} {'alg':<4}{'setup':>6}{'build ms':>9}{'hpp ms':>8}"
        f"{'queries':>8}{'us/query':>9}{'stable':>8}{'!=PP':>6}{'errors':>7}"
    )
    t_all = time.perf_counter()
    chunk = 250
    for index, path in enumerate(files):
        stance = json.loads(path.read_text())
        xy = np.array([c["position"][:2] for c in stance["contacts"]], dtype=float)
        lo, hi = xy.min(axis=0) - args.margin, xy.max(axis=0) + args.margin
        rng = np.random.default_rng(args.seed + index)
        points = rng.uniform(lo, hi, size=(args.queries, 2))
        for edges in (4, 8, 16):
            reference: NDArray[np.bool_] | None = None
            for algorithm in ALGORITHMS:
                t0 = time.perf_counter()
                try:
                    eq = HppEquilibrium.from_stance(stance, edges, algorithm)
                except ValueError as exc:
                    print(f"{path.stem:<24}{edges:>5} {algorithm:<4} refused: {exc}")
                    continue
                build_ms = (time.perf_counter() - t0) * 1e3
                done: list[NDArray[np.bool_]] = []
                spent = 0.0
                n = 0
                while n < args.queries and spent < args.budget:
                    block = points[n : n + chunk]
                    t1 = time.perf_counter()
                    done.append(eq.contains_many(block))
                    spent += time.perf_counter() - t1
                    n += block.shape[0]
                result = np.concatenate(done) if done else np.zeros(0, dtype=bool)
                if algorithm == "PP":
                    reference = result if eq.setup_ok else None
                differ = (
                    str(int(np.sum(result != reference[:n])))
                    if reference is not None and algorithm != "PP"
                    else "-"
                )
                print(
                    f"{path.stem:<24}{edges:>5} {algorithm:<4}{'ok' if eq.setup_ok else 'FAIL':>6}"
                    f"{build_ms:>9.2f}{eq.setup_seconds * 1e3:>8.2f}{n:>8}"
                    f"{spent / max(n, 1) * 1e6:>9.1f}{np.mean(result) if n else math.nan:>8.4f}"
                    f"{differ:>6}{eq.error_count:>7}",
                    flush=True,
                )
                if not eq.setup_ok:
                    print(f"    setup failed: {eq.setup_message}")
    print(f"total {time.perf_counter() - t_all:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(_main())

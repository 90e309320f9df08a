"""Small-N evaluation: IK of a few poses and the AR_op-best combination in one loop.

For the paper's few extreme poses one NumPy evaluation is about 130 small array calls (the
IK closed form, ``best_combination``), so its cost is call overhead, not arithmetic. This
module writes the same steps for a batch of designs on one pose set as one scalar loop:

- the IK of every pose, both branches: the closed form of
  :func:`~yanarm_core.kinematics.ik.solve_ik` (paper eqs. 5-8, Paden-Kahan subproblem 2 then
  subproblem 1) written per scalar, the same operations in the same order;
- the singularity margin ``| |t2| - pi/2 |`` (CONVENTIONS: singularity);
- the best branch combination of paper sec. 3 as
  :func:`~yanarm_core.design.indicator.best_combination` with ``search="auto"``: paper mode
  enumerates the ``2^N`` combinations in lexicographic order, consistent mode scores the (at
  most) two single-cell combinations; the first combination within ``AR_OP_TIE_TOL`` of the
  smallest AR_op wins.

The loop (the functions marked ``@_formula``) is written once and run two ways:

- **compiled**: numba compiles the very same functions (``cache=True``) once
  :func:`warm_small_n` has loaded them, which the server, the viewer and the benchmarks do at
  start. Loading costs about 0.8 s (numba's import and its disk cache), so
- **plain Python**: until then the functions run as ordinary Python on floats, for at most
  :data:`PLAIN_FLOAT_DESIGNS` designs a call (one design, a one-shot ``yanarm evaluate``, in
  about 0.2 ms); a larger batch takes the NumPy path (``solve_ik`` and ``best_combination``),
  which then beats both plain Python and numba's load.

``cos(alpha)`` and ``sin(alpha)`` and the rotations in the mechanism frame are computed by
NumPy in the wrapper, as ``solve_ik`` computes them, so every path starts from the same bits;
``hypot``/``sqrt`` are the C library's in the compiled loop (as NumPy's; plain Python's
``math.hypot`` is Python's own, an ulp apart at times), and the loop stops before
the atan2: NumPy's vectorised atan2 of all the designs' arguments at once (the closed form's
bits, about 6x faster than the C library's, which was most of a sweep's time) sits between
:func:`ik_kernel` and :func:`evaluate_kernel`. Tests compare both ways of the loop with the
NumPy path (to ``SMALL_N_TOL``; in practice bit for bit) on random designs and poses,
unreachable and near-singular ones included.

Used for pose sets of at most :data:`SMALL_N_POSES` poses by ``evaluate_design``,
``sweep_alpha`` (and so the fragility window) and ``evaluate_designs``.

Thread safety: the loop and :func:`evaluate_small` are pure functions of their arguments
(the loop writes only the arrays it allocates), safe to call from any number of threads;
:func:`warm_small_n` compiles once under a lock.
"""

from __future__ import annotations

import functools
import math
import threading
import types
from collections.abc import Callable
from typing import Any

import numpy as np

from ..kinematics import ik as _ik
from ..kinematics.ik import _ik_arguments, rotations_in_s, solve_ik, warm_ik
from ..kinematics.so3 import Array
from ..tolerances import AR_OP_TIE_TOL, CELL_TOL
from .indicator import MAX_ENUMERATED_POSES, BestCombination, best_combination

#: Largest pose set evaluated by the loop: the paper-mode enumeration limit (2^12
#: combinations); larger sets take the NumPy path (branch and bound in paper mode).
SMALL_N_POSES = MAX_ENUMERATED_POSES
#: Designs per call that the plain-Python loop takes while the compiled one is not loaded;
#: above, the NumPy path is faster (measured: one design 4 poses 0.1 ms plain against 0.2 ms
#: NumPy; 41 designs, the fragility window, 4 ms plain against 0.5 ms NumPy).
PLAIN_FLOAT_DESIGNS = 1
#: Spread codes of the loop, in ``indicator.SPREADS`` order.
SPREAD_CODES = {"std": 0, "var": 1, "none": 2}

_HALF_PI = math.pi / 2.0
_TWO_PI = 2.0 * math.pi
_DEGREES = 180.0 / math.pi  # np.degrees multiplies by this
_RADIANS = math.pi / 180.0  # np.radians multiplies by this

#: The functions of the loop, by name, in definition order (``_formula``).
_FORMULAS: dict[str, types.FunctionType] = {}
_compiled: dict[str, Any] = {}
_compile_lock = threading.Lock()


def _formula(f: types.FunctionType) -> types.FunctionType:
    """Mark ``f`` as part of the loop: plain Python as written, compiled by :func:`warm_small_n`."""
    _FORMULAS[f.__name__] = f
    return f


@_formula
def _closed(t):
    """atan2 returns [-pi, pi]; the contract's interval is (-pi, pi] (``ik._closed_interval``)."""
    return math.pi if t <= -math.pi else t


@_formula
def _wrap(t):
    """``so3.wrap_angle`` of one angle: ``mod(t + pi, 2 pi) - pi``, +pi kept."""
    out = (t + math.pi) % _TWO_PI - math.pi  # Python's float mod, as NumPy's np.mod
    return math.pi if out <= -math.pi else out


@_formula
def _score(theta, d, rows, m, circular, spread, lo, width, buf):
    """AR_op of design ``d``'s combination ``rows[m] (N,)``: ``indicator._score``
    (``joint_intervals``, ``spread_term``); writes ``lo (3,)``, ``width (3,)``, returns
    ``(ar_op, st123)``."""
    n = theta.shape[1]
    for j in range(3):
        if not circular:
            a = theta[d, 0, rows[m, 0], j]
            z = a
            for i in range(1, n):
                t = theta[d, i, rows[m, i], j]
                a = min(a, t)
                z = max(z, t)
            lo[j] = a
            width[j] = z - a
        else:
            for i in range(n):
                buf[i] = theta[d, i, rows[m, i], j]
            srt = np.sort(buf)
            k = n - 1
            gap = srt[0] + _TWO_PI - srt[n - 1]  # the wrap-around gap comes last
            for i in range(n - 1):
                g = srt[i + 1] - srt[i]
                if g > gap or (g == gap and i < k):
                    gap, k = g, i
            width[j] = _TWO_PI - gap
            lo[j] = _wrap(srt[(k + 1) % n])
    return _ar_op(width[0], width[1], width[2], spread)


@_formula
def _ar_op(w0, w1, w2, spread):
    """``(AR_op, st123)`` of the ranges ``w0..w2``: ``indicator.spread_term`` (std: population
    standard deviation; var: the variance in deg^2 counted as degrees; none: 0) plus the sum."""
    total = w0 + w1 + w2
    if spread == 2:
        return total + 0.0, 0.0
    if spread == 0:
        mean = total / 3.0
        d0, d1, d2 = w0 - mean, w1 - mean, w2 - mean
        st = math.sqrt((d0 * d0 + d1 * d1 + d2 * d2) / 3.0)
    else:
        e0, e1, e2 = w0 * _DEGREES, w1 * _DEGREES, w2 * _DEGREES
        mean = (e0 + e1 + e2) / 3.0
        d0, d1, d2 = e0 - mean, e1 - mean, e2 - mean
        st = ((d0 * d0 + d1 * d1 + d2 * d2) / 3.0) * _RADIANS
    return total + st, st


@_formula
def _enumerate_linear(theta, d, rows, ar, spread, plo, phi):
    """``ar[m]`` of every combination of design ``d`` (paper mode, linear measure), in
    lexicographic order. From one combination to the next only the poses after the highest
    changed one change, so each keeps its prefix minimum/maximum per joint (``plo``/``phi``
    ``(N + 1, 3)``): about two pose updates per combination instead of N."""
    n = theta.shape[1]
    for j in range(3):
        plo[0, j], phi[0, j] = np.inf, -np.inf
    for m in range(ar.shape[0]):
        first = 0
        if m > 0:
            k = 0
            while not (m >> k) & 1:
                k += 1
            first = n - 1 - k  # the poses from here on changed branch
        for i in range(first, n):
            b = rows[m, i]
            for j in range(3):
                t = theta[d, i, b, j]
                plo[i + 1, j] = min(plo[i, j], t)
                phi[i + 1, j] = max(phi[i, j], t)
        ar[m], _ = _ar_op(
            phi[n, 0] - plo[n, 0], phi[n, 1] - plo[n, 1], phi[n, 2] - plo[n, 2], spread
        )


@_formula
def _cell_candidates(theta, d, rows, ok):
    """The two single-cell combinations of design ``d`` in lexicographic order
    (``indicator._single_cell_candidates``): writes ``rows (2, N)`` and ``ok (2,)``."""
    n = theta.shape[1]
    for cell in range(2):
        ok[cell] = True
        for i in range(n):
            a0, a1 = abs(theta[d, i, 0, 1]), abs(theta[d, i, 1, 1])
            if cell == 0:
                in0, in1 = a0 < _HALF_PI - CELL_TOL, a1 < _HALF_PI - CELL_TOL
            else:
                in0, in1 = a0 > _HALF_PI + CELL_TOL, a1 > _HALF_PI + CELL_TOL
            rows[cell, i] = 1 if in1 and not in0 else 0  # argmax: the first branch in the cell
            ok[cell] = ok[cell] and (in0 or in1)
    first = 0
    for i in range(n):
        if rows[0, i] != rows[1, i]:
            first = i
            break
    if rows[0, first] > rows[1, first]:
        for i in range(n):
            rows[0, i], rows[1, i] = rows[1, i], rows[0, i]
        ok[0], ok[1] = ok[1], ok[0]


@_formula
def ik_kernel(c1, s1, c2, s2, R_S):
    """The IK of ``B`` designs (``c1, s1, c2, s2 (B,)`` cos/sin of alpha1 and alpha2) on
    rotations ``R_S (M, N, 3, 3)`` in the mechanism frame (``M`` is 1, shared, or ``B``), up
    to the atan2: ``ik._ik_arguments`` of each design, ``(Y, X (B, N, 2, 3), reachable (B, N))``
    with the joint angles ``atan2(Y, X)``."""
    nb = c1.shape[0]
    n = R_S.shape[1]
    Y = np.empty((nb, n, 2, 3))
    X = np.empty((nb, n, 2, 3))
    reach = np.empty((nb, n), np.bool_)
    W = np.empty((8, n, 2))  # scratch of _ik_arguments
    for d in range(nb):
        r = 0 if R_S.shape[0] == 1 else d
        _ik_arguments(c1[d], s1[d], c2[d], s2[d], R_S[r], 0, n, Y[d], X[d], reach[d], W)
    return Y, X, reach


@_formula
def evaluate_kernel(theta, reach, consistent, circular, spread, tie_tol):
    """The best combination of ``B`` designs from their IK: ``theta (B, N, 2, 3)`` the atan2
    of :func:`ik_kernel`'s arguments (put into (-pi, pi] here, in place) and ``reach (B, N)``.

    Returns ``theta (B, N, 2, 3)``, ``reachable (B, N)``, ``margin (B, N, 2)``,
    ``feasible (B,)``, ``branches (B, N)``, ``ar_spread (B, 2)``, ``intervals (B, 3, 2)``,
    ``ranges (B, 3)``; where a design is infeasible its values are 0 and its branches -1.
    """
    nb, n = reach.shape
    margin = np.empty((nb, n, 2))
    feasible = np.empty(nb, np.bool_)
    branches = np.full((nb, n), -1, np.int64)
    ar_spread = np.zeros((nb, 2))
    intervals = np.zeros((nb, 3, 2))
    ranges = np.zeros((nb, 3))
    # Work arrays, shared by the designs: the candidate combinations and their scores.
    count = 2 if consistent else 1 << n
    rows = np.empty((count, n), np.int64)
    ok = np.ones(count, np.bool_)
    if not consistent:
        for m in range(count):
            for i in range(n):
                rows[m, i] = (m >> (n - 1 - i)) & 1  # lexicographic: pose 0 most significant
    ar = np.empty(count)
    lo = np.empty(3)
    width = np.empty(3)
    buf = np.empty(n)
    plo = np.empty((n + 1, 3))
    phi = np.empty((n + 1, 3))
    for d in range(nb):
        all_reach = True
        for i in range(n):
            all_reach = all_reach and reach[d, i]
            for b in range(2):
                for j in range(3):
                    theta[d, i, b, j] = _closed(theta[d, i, b, j])
                margin[d, i, b] = abs(abs(theta[d, i, b, 1]) - _HALF_PI)
        feasible[d] = False
        if not all_reach:
            continue
        if consistent:
            _cell_candidates(theta, d, rows, ok)
        # The first admissible combination within tie_tol of the smallest AR_op.
        if consistent or circular:
            for m in range(count):
                ar[m], _ = _score(theta, d, rows, m, circular, spread, lo, width, buf)
        else:
            _enumerate_linear(theta, d, rows, ar, spread, plo, phi)
        smallest = np.inf
        for m in range(count):
            if ok[m] and ar[m] < smallest:
                smallest = ar[m]
        pick = -1
        for m in range(count):
            if ok[m] and ar[m] <= smallest + tie_tol:
                pick = m
                break
        if pick < 0:
            continue
        feasible[d] = True
        ar_spread[d, 0], ar_spread[d, 1] = _score(
            theta, d, rows, pick, circular, spread, lo, width, buf
        )
        for i in range(n):
            branches[d, i] = rows[pick, i]
        for j in range(3):
            intervals[d, j, 0] = lo[j]
            intervals[d, j, 1] = lo[j] + width[j]
            ranges[d, j] = width[j]
    return theta, reach, margin, feasible, branches, ar_spread, intervals, ranges


def _run(
    loop: dict[str, Any], c1: Array, s1: Array, c2: Array, s2: Array, R_S: Array, *options: Any
) -> tuple[Array, ...]:
    """:func:`ik_kernel`, NumPy's vectorised atan2 of its arguments (the closed form's bits,
    about 6x the C library's speed), then :func:`evaluate_kernel`, from ``loop`` (compiled or
    plain functions by name)."""
    Y, X, reach = loop["ik_kernel"](c1, s1, c2, s2, R_S)
    return loop["evaluate_kernel"](np.arctan2(Y, X, out=Y), reach, *options)


def kernel(compiled: bool | None = None) -> Callable[..., tuple[Array, ...]]:
    """The loop's entry point ``(c1, s1, c2, s2, R_S, consistent, circular, spread,
    tie_tol) -> evaluate_kernel's outputs``: compiled (``True``; loaded on first use), plain
    Python (``False``), or whichever is loaded now (``None``)."""
    if compiled is None:
        compiled = bool(_compiled)
    if not compiled:
        return functools.partial(_run, _FORMULAS)
    if not _compiled:
        warm_small_n()
    return functools.partial(_run, _compiled)


def evaluate_small(
    alpha: Array,
    R_S: Array,
    *,
    mode: str,
    spread: str,
    range_measure: str,
    alpha2: Array | None = None,
    compiled: bool | None = None,
) -> tuple[Array, Array, Array, BestCombination]:
    """:func:`evaluate_kernel` of ``alpha (B,)`` (rad, validated; ``alpha2 (B,)`` the second
    link angle, None: equal) and ``R_S (M, N, 3, 3)``
    (``M`` 1 or ``B``; ``N <= SMALL_N_POSES``): ``(theta, reachable, margin, best)`` with the
    shapes of ``solve_ik`` and ``best_combination`` on a batch ``(B,)``; options trusted.
    ``compiled``: as :func:`kernel` (default: the compiled loop if loaded, else plain Python)."""
    a = np.ascontiguousarray(alpha, dtype=float)
    a2 = a if alpha2 is None else np.ascontiguousarray(np.broadcast_to(alpha2, a.shape), float)
    theta, reach, margin, feasible, branches, ar_spread, intervals, ranges = kernel(compiled)(
        np.cos(a),
        np.sin(a),
        np.cos(a2),
        np.sin(a2),
        np.ascontiguousarray(R_S, dtype=float),
        mode == "consistent",
        range_measure == "circular",
        SPREAD_CODES[spread],
        AR_OP_TIE_TOL,
    )
    best = BestCombination(
        feasible=feasible,
        ar_op=ar_spread[:, 0],
        ranges=ranges,
        intervals=intervals,
        spread=ar_spread[:, 1],
        branches=branches,
    )
    return theta, reach, margin, best


def compiled_loaded() -> bool:
    """Whether the compiled loop is loaded (:func:`warm_small_n`); it runs without the GIL."""
    return bool(_compiled)


def takes_small_n(designs: int, poses: int) -> bool:
    """Whether ``designs`` designs on ``poses`` poses go through the loop (the compiled one if
    loaded, else plain Python for at most ``PLAIN_FLOAT_DESIGNS``) rather than NumPy."""
    return poses <= SMALL_N_POSES and (bool(_compiled) or designs <= PLAIN_FLOAT_DESIGNS)


def evaluate_many_ik(
    alpha: Array,
    R_J: Array,
    beta1: Array | float,
    beta2: Array | float,
    *,
    mode: str,
    spread: str,
    range_measure: str,
    alpha2: Array | None = None,
) -> tuple[Array, Array, Array, BestCombination]:
    """``(theta (B, N, 2, 3), reachable (B, N), margin (B, N, 2), best)`` of designs
    ``alpha (B,)`` (alpha1; ``alpha2 (B,)`` the second link angle, None: equal) with mounts
    ``beta1, beta2`` (scalars, or ``(B,)``) on rotations ``R_J (N, 3, 3)`` (all trusted): the
    loop where :func:`takes_small_n`, else ``solve_ik`` and ``best_combination`` (paper
    sec. 3). ``theta`` and ``margin`` are the IK of every pose, both branches, as
    ``solve_ik`` gives them (a batch's ``near_singular`` warnings read the chosen branch's)."""
    b1, b2 = np.asarray(beta1, dtype=float), np.asarray(beta2, dtype=float)
    if b1.ndim:
        b1, b2 = b1[:, None], b2[:, None]  # one mount per design
    options = {"mode": mode, "spread": spread, "range_measure": range_measure}
    if takes_small_n(len(alpha), len(R_J)):
        return evaluate_small(alpha, rotations_in_s(R_J[None], b1, b2), alpha2=alpha2, **options)
    a2 = None if alpha2 is None else np.asarray(alpha2, dtype=float)[:, None]
    ik = solve_ik(alpha[:, None], R_J[None], alpha2=a2, beta1=b1, beta2=b2, validate=False)
    best = best_combination(ik.theta, reachable=ik.reachable, **options)
    return ik.theta, ik.reachable, ik.singularity_margin, best


def _compile() -> dict[str, Any]:
    """numba's versions of the ``_formula`` functions (``cache=True``), each calling the
    others' compiled versions: the same code objects with a scope of their own."""
    from numba import njit  # about 0.3 s to import: only here

    scope = dict(globals())
    scope["_ik_arguments"] = _ik._compiled["arguments"]  # loaded by warm_ik
    for name, f in _FORMULAS.items():
        twin = types.FunctionType(f.__code__, scope, name, f.__defaults__, f.__closure__)
        scope[name] = njit(cache=True, nogil=True)(twin)  # threads may share the loop
    return scope


def warm_small_n() -> None:
    """Load (or compile, about 2 s when numba's disk cache is cold) the compiled loop now, on
    a tiny input, so no user request pays for it; later calls take it (:func:`kernel`).
    Loads the compiled path of large IK batches too (``ik.warm_ik``)."""
    warm_ik()
    with _compile_lock:
        if _compiled:
            return
        scope = _compile()
        one = np.ones(1)
        _run(scope, one, one, one, one, np.eye(3)[None, None], False, False, 0, AR_OP_TIE_TOL)
        _compiled.update(scope)

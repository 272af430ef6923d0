"""The propagator: translation then rotation of one grid's occupancy between pings."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import scipy.sparse as sp

from fewbeam.cache import LRU
from fewbeam.checks import bounded
from fewbeam.errors import InputError
from fewbeam.map import PolarGrid
from fewbeam.motion._config import MotionConfig
from fewbeam.motion._distribution import Marginal, MotionDistribution
from fewbeam.motion._rotation import sector_overlap, sector_overlaps
from fewbeam.motion._translation import SparseOperator, ray_directions, translation_operator

__all__ = ["Propagator"]

Key3 = tuple[int, int, int]
FArray = npt.NDArray[np.float64]
_ZERO = Marginal.fixed(0.0)
#: Merged translation samples above which a recurring set's averaged operator is built.
_AVERAGE_FROM = 4
_OFFSET = 1 << 20
#: Grids up to this many cells multiply by their lattice operators stacked into one matrix
#: (one sparse product per ping instead of one per corner; the product's fixed overhead
#: dominates on small grids, memory on large ones).
_STACK_MAX_CELLS = 20_000
#: Stacked operators kept per propagator (one per recurring set of lattice corners).
_STACK_CACHE = 32


#: Translation operators shared by every propagator of the process (see
#: :meth:`Propagator.translation_operator`); bounded, least recently used dropped.
_SHARED_OPERATORS: LRU[tuple[object, Key3], SparseOperator]


def _grid_fingerprint(grid: PolarGrid, cfg: MotionConfig) -> tuple[object, ...]:
    """What a translation operator depends on besides its displacement."""
    return (
        grid.range_edges_m.tobytes(),
        grid.azimuth_edges_rad.tobytes(),
        grid.elevation_edges_rad.tobytes(),
        tuple(cfg.quadrature_points),
        cfg.displacement_step_m,
    )


#: The eight corners of a lattice cell, as 0/1 offsets per axis.
_CORNERS = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=np.int64)
#: Corner weights below this are dropped (a displacement on a lattice point has one corner).
_MIN_CORNER_WEIGHT = 1e-9


_SHARED_OPERATORS = LRU(256)


def _linear_overlaps(edges: FArray) -> tuple[float, FArray, FArray, FArray]:
    """``(limit, W(0), dW/dt for t > 0, dW/dt for t < 0)`` of the azimuth overlaps.

    Each overlap ``|[b0, b1] ∩ [a0 - t, a1 - t]| / (b1 - b0)`` is piecewise linear in the
    shift ``t``, with breaks only where a shifted edge meets an edge: at differences of two
    edges. Below the smallest non-zero difference (``limit``) it is linear on each side of
    zero, so these slopes give it exactly (to rounding).
    """
    diffs = np.abs(edges[:, None] - edges[None, :])
    limit = float(diffs[diffs > 1e-12].min())  # a grid has at least two distinct edges
    h = 0.5 * limit
    w = sector_overlaps(edges, [0.0, h, -h], "angle")
    return limit, w[0], (w[1] - w[0]) / h, (w[0] - w[2]) / h


def _clip01(a: FArray) -> FArray:
    """``a`` clipped to ``[0, 1]`` in place (the same values as ``np.clip``)."""
    np.maximum(a, 0.0, out=a)
    np.minimum(a, 1.0, out=a)
    return a


def _check_scalar(name: str, value: object, low: float, high: float) -> float:
    bad = f"must be finite and within [{low}, {high}], got {{out!r}}"
    return bounded(
        value,
        name,
        lower=low,
        upper=high,
        not_real="must be a real number, got {type}",
        not_finite=bad,
        out_of_range=bad,
    )


class Propagator:
    """Propagates one grid's occupancy probability over a ping interval [Motion Model].

    Translation first, then rotation, as the paper decouples them::

        p'_i = combine_m( W_im p_m ) + (1 - covered_i) · prior

    with ``W`` the velocity-averaged overlap fractions (:func:`translation_operator`,
    :func:`sector_overlap`) and ``covered_i = Σ_m W_im`` the part of destination cell ``i``
    that in-map sources cover; the rest enters from outside the map and takes the prior.
    ``combine="sum"`` is the paper's clamped sum ``min(1, Σ_m W_im p_m + ...)``, applied
    once with the operator averaged over the velocity samples; ``combine="union"`` is the
    independent union ``1 - (1 - (1 - covered_i) prior) Π_m (1 - W_im(v) p_m)`` for each
    velocity sample ``v``, averaged over the samples.

    Translation operators are cached on the lattice ``config.displacement_step_m`` (LRU,
    ``config.cache_size`` entries) and interpolated linearly between a cell's corners; small
    spreads are collapsed to their mean (``config.collapse_spread_m``); for the sum rule
    the velocity-averaged operator is cached as well, built when the same set of more than
    four lattice displacements recurs on consecutive pings (a steady or unknown-navigation
    distribution), so a ping costs one sparse product when the
    distribution repeats and one per distinct lattice displacement when it changes. Rotation
    weights are exact (interval overlaps) and cheap; their velocity averages are cached.

    On a ``"horizontal"`` grid only yaw is applied and on a ``"vertical"`` grid only pitch:
    each plane of the 2 x 2-D map is propagated in its own plane, as in the paper, since
    its out-of-plane extent is the beam's own and has no neighbouring sector to exchange
    with. A ``"3d"`` grid takes both.

    Parameters
    ----------
    grid
        The polar grid.
    config
        Motion settings (:class:`MotionConfig` defaults when ``None``).

    Raises
    ------
    InputError
        ``grid`` is not a :class:`PolarGrid` or ``config`` not a :class:`MotionConfig`.

    Examples
    --------
    >>> from fewbeam.sonar import SonarGeometry
    >>> grid = PolarGrid.from_geometry(SonarGeometry.single_beam(n_bins=8, max_range_m=8.0))
    >>> prop = Propagator(grid)
    >>> p = np.full(grid.shape, 1e-6); p[0, 0, 4] = 0.8          # something at 4..5 m
    >>> d = MotionDistribution.normal([5.0, 0, 0, 0, 0], [0, 0, 0, 0, 0])
    >>> out = prop.propagate(p, d, tau_s=0.2, prior=1e-6)       # 1 m closer
    >>> int(out[0, 0].argmax()), round(float(out[0, 0].max()), 2)
    (3, 0.8)
    >>> bool(np.array_equal(prop.propagate(p, d, tau_s=0.0, prior=1e-6), p))
    True
    """

    def __init__(self, grid: PolarGrid, config: MotionConfig | None = None) -> None:
        if not isinstance(grid, PolarGrid):
            raise InputError(f"grid must be a PolarGrid, got {type(grid).__name__}")
        cfg = MotionConfig() if config is None else config
        if not isinstance(cfg, MotionConfig):
            raise InputError(f"config must be a MotionConfig, got {type(cfg).__name__}")
        self._grid = grid
        self._cfg = cfg
        self._rays = ray_directions(grid, cfg.quadrature_points)
        self._ops: LRU[Key3, SparseOperator] = LRU(cfg.cache_size)
        self._fingerprint = _grid_fingerprint(grid, cfg)
        self._mix: LRU[tuple[tuple[Key3, float], ...], SparseOperator] = LRU(cfg.cache_size)
        self._last_mix: tuple[tuple[Key3, float], ...] | None = None
        self._rot: LRU[tuple[object, ...], FArray] = LRU(cfg.cache_size)
        self._stack: LRU[tuple[Key3, ...], sp.csr_matrix] = LRU(_STACK_CACHE)
        self._use_yaw = grid.kind in ("3d", "horizontal")
        self._use_pitch = grid.kind in ("3d", "vertical")
        self._yaw_linear = _linear_overlaps(grid.azimuth_edges_rad)

    @property
    def grid(self) -> PolarGrid:
        """The polar grid."""
        return self._grid

    @property
    def config(self) -> MotionConfig:
        """The motion settings."""
        return self._cfg

    def cache_info(self) -> dict[str, int]:
        """Sizes and hit/miss counts of the operator caches."""
        return {
            "translation_operators": len(self._ops),
            "translation_hits": self._ops.hits,
            "translation_misses": self._ops.misses,
            "averaged_operators": len(self._mix),
            "averaged_hits": self._mix.hits,
            "rotation_entries": len(self._rot),
        }

    # -------------------------------------------------------------- operators
    def lattice_key(self, displacement_m: npt.ArrayLike) -> Key3:
        """Lattice point ``round(d / step)`` of a displacement (the cache key)."""
        k = np.rint(np.asarray(displacement_m, dtype=np.float64) / self._cfg.displacement_step_m)
        return (int(k[0]), int(k[1]), int(k[2]))

    def translation_operator(self, key: Key3) -> SparseOperator:
        """The cached operator of the lattice displacement ``key · step`` (built on a miss).

        Besides this propagator's own cache, operators are shared through a bounded
        process-wide cache keyed by the grid's edges, the quadrature and the displacement:
        they are pure functions of those, so a replay of several settings or a campaign of
        many runs builds each only once per process, and results never depend on what was
        cached before.
        """
        op = self._ops.get(key)
        if op is None:
            shared_key = (self._fingerprint, key)
            op = _SHARED_OPERATORS.get(shared_key)
            if op is None:
                d = np.asarray(key, dtype=np.float64) * self._cfg.displacement_step_m
                op = translation_operator(self._grid, d, self._cfg.quadrature_points, self._rays)
                _SHARED_OPERATORS.put(shared_key, op)
            self._ops.put(key, op)
        return op

    def warm(self, distribution: MotionDistribution, tau_s: float) -> None:
        """Build (and cache) the translation operators that ``distribution`` needs."""
        keys = tuple(k for k in self._merged_keys(distribution, tau_s) if k != (0, 0, 0))
        for key in keys:
            self.translation_operator(key)
        if keys and self._cfg.combine == "sum" and self._grid.n_cells <= _STACK_MAX_CELLS:
            self._stacked(keys)

    # ------------------------------------------------------------ validation
    def _check(
        self, probability: npt.ArrayLike, distribution: object, tau_s: object, prior: object
    ) -> tuple[FArray, MotionDistribution, float, float]:
        p = np.asarray(probability, dtype=np.float64)
        if p.shape != self._grid.shape:
            raise InputError(
                f"probability must have the grid's shape {self._grid.shape}, got {p.shape}"
            )
        lo, hi = float(p.min()), float(p.max())
        if not (lo >= 0.0 and hi <= 1.0):
            raise InputError(
                f"probability must be finite and within [0, 1], got range [{lo!r}, {hi!r}]"
            )
        if not isinstance(distribution, MotionDistribution):
            raise InputError(
                f"distribution must be a MotionDistribution, got {type(distribution).__name__}"
            )
        tau = _check_scalar("tau_s", tau_s, 0.0, math.inf)
        pr = _check_scalar("prior", prior, 0.0, 1.0)
        return p, distribution, tau, pr

    # ----------------------------------------------------------- translation
    def _merged_keys(self, distribution: MotionDistribution, tau_s: float) -> dict[Key3, float]:
        """Lattice displacements of the distribution's translation samples, with weights.

        A component whose nodes span less than ``collapse_spread_m`` (and at least one
        lattice step) over ``tau_s`` (for example the sway and heave of a navigated
        vehicle, or a surge known to 0.05 m/s) is collapsed to its weighted mean before the
        product of the marginals is formed: its spread is below the map's resolution, and
        without the collapse the navigation noise of every ping would give new lattice keys
        and force new operators (see :class:`MotionConfig`).

        The result depends only on the distribution, ``tau_s`` and the lattice settings,
        so it is memoised on the distribution: the two grids of a 2 x 2-D map propagated
        with one distribution compute it once (the dictionary is never modified).
        """
        step = self._cfg.displacement_step_m
        collapse = max(step, self._cfg.collapse_spread_m)
        memo: dict[tuple[float, float, float], dict[Key3, float]] = (
            distribution.__dict__.setdefault("_merged_keys_memo", {})
        )
        key = (tau_s, step, collapse)
        found = memo.get(key)
        if found is None:
            found = memo[key] = self._compute_merged_keys(distribution, tau_s, step, collapse)
        return found

    def _compute_merged_keys(
        self, distribution: MotionDistribution, tau_s: float, step: float, collapse: float
    ) -> dict[Key3, float]:
        # Beyond the map's reach every displacement empties the map alike; clipping there
        # keeps the lattice keys within their 21 bits and every value castable.
        reach = float(self._grid.range_edges_m[-1]) + 2.0 * step
        marginals = (distribution.surge, distribution.sway, distribution.heave)
        scalar = self._collapsed_positions(marginals, tau_s, step, collapse, reach)
        if scalar is not None:
            return self._merged_corners(*scalar)
        lows, fracs, ws = [], [], []
        for marginal in marginals:
            nodes = np.clip(marginal.nodes * tau_s, -reach, reach)
            if float(nodes.max() - nodes.min()) < collapse:
                nodes, w = np.array([float(marginal.weights @ nodes)]), np.ones(1)
            else:
                w = marginal.weights
            pos = nodes / step
            if marginal.unknown and nodes.size > 1 and float(np.diff(np.sort(pos)).min()) >= 1:
                # The wide default of a component navigation did not give, its nodes at
                # least a lattice step apart: each to its nearest lattice point (at most
                # half a step off) rather than to the 2 corners of its cell. A guessed
                # distribution gains nothing from sub-step interpolation, and it then
                # needs one operator per node, not up to 8 (27 for unknown motion, not
                # 125), so a jittering live ping interval builds few new ones.
                lo, frac = np.rint(pos), np.zeros_like(pos)
            else:
                lo = np.floor(pos)
                frac = pos - lo
            lows.append(lo)
            fracs.append(frac)
            ws.append(w)
        (lu, lv, lw), (fu, fv, fw), (wu, wv, ww) = lows, fracs, ws
        weights_in = wu[:, None, None] * wv[None, :, None] * ww[None, None, :]
        # Linear interpolation between lattice operators: each sample's weight goes to the
        # corners of its lattice cell, w * prod(frac or 1 - frac) (at most 8 corners). The
        # samples are a tensor product, so the corner factors are outer products per axis,
        # laid out (corner bits, samples) as the per-corner loop would concatenate them.
        cu = np.stack((1.0 - fu, fu))[:, None, None, :, None, None]
        cv = np.stack((1.0 - fv, fv))[None, :, None, None, :, None]
        cw = np.stack((1.0 - fw, fw))[None, None, :, None, None, :]
        w_corner = (weights_in[None, None, None] * (cu * cv * cw)).reshape(-1)
        bit = np.arange(2)
        shape = (2, 2, 2, lu.size, lv.size, lw.size)
        ku = np.broadcast_to(bit[:, None, None, None, None, None] + lu[:, None, None], shape)
        kv = np.broadcast_to(bit[None, :, None, None, None, None] + lv[:, None], shape)
        kw = np.broadcast_to(bit[None, None, :, None, None, None] + lw, shape)
        keep = w_corner > _MIN_CORNER_WEIGHT
        corner_keys = [
            np.stack(
                (ku.reshape(-1)[keep], kv.reshape(-1)[keep], kw.reshape(-1)[keep]), axis=1
            ).astype(np.int64)
        ]
        corner_weights = [w_corner[keep]]
        keys = np.concatenate(corner_keys) + _OFFSET
        code = (keys[:, 0] << 42) | (keys[:, 1] << 21) | keys[:, 2]
        uniq, inverse = np.unique(code, return_inverse=True)
        weights = np.bincount(inverse.reshape(-1), weights=np.concatenate(corner_weights))
        weights = weights / weights.sum()
        mask = (1 << 21) - 1
        return {
            (int(c >> 42) - _OFFSET, int((c >> 21) & mask) - _OFFSET, int(c & mask) - _OFFSET): w
            for c, w in zip(uniq.tolist(), weights.tolist(), strict=True)
        }

    @staticmethod
    def _collapsed_positions(
        marginals: tuple[Marginal, Marginal, Marginal],
        tau_s: float,
        step: float,
        collapse: float,
        reach: float,
    ) -> tuple[tuple[int, int, int], tuple[float, float, float]] | None:
        """Lattice cell and fractions of the displacement when every component collapses.

        The usual case (a navigated vehicle: surge known to a few cm/s, sway and heave
        small) in scalar arithmetic, the same operations as the vectorised path of
        :meth:`_compute_merged_keys` element by element; ``None`` when a component's
        spread is at least ``collapse`` (the vectorised path then takes over).
        """
        lows: list[int] = []
        fracs: list[float] = []
        for marginal in marginals:
            nodes = [min(max(x * tau_s, -reach), reach) for x in marginal.nodes.tolist()]
            if max(nodes) - min(nodes) >= collapse:
                return None
            mean = float(marginal.weights @ np.asarray(nodes)) if len(nodes) > 1 else nodes[0]
            pos = mean / step
            lo = math.floor(pos)
            lows.append(lo)
            fracs.append(pos - lo)
        return (lows[0], lows[1], lows[2]), (fracs[0], fracs[1], fracs[2])

    @staticmethod
    def _merged_corners(
        low: tuple[int, int, int], frac: tuple[float, float, float]
    ) -> dict[Key3, float]:
        """:meth:`_merged_keys` for a single displacement sample, in scalar arithmetic.

        The weight of a corner is ``(g_u g_v) g_w`` as in the vectorised path, corners
        sorted by lattice key and normalised by their sum (summed in that order).
        """
        lu, lv, lw = low
        fu, fv, fw = frac
        corners = []
        for a, ga in ((0, 1.0 - fu), (1, fu)):
            for b, gb in ((0, 1.0 - fv), (1, fv)):
                for c, gc in ((0, 1.0 - fw), (1, fw)):
                    w = ga * gb * gc
                    if w > _MIN_CORNER_WEIGHT:
                        corners.append(((lu + a, lv + b, lw + c), w))
        corners.sort()
        total = 0.0
        for _, w in corners:
            total += w
        return {k: w / total for k, w in corners}

    def _translate(
        self, p: FArray, distribution: MotionDistribution, tau_s: float, prior: float
    ) -> FArray:
        if self._cfg.combine == "sum":
            y = self._translate_linear(p.reshape(-1) - prior, distribution, tau_s)
            if y is None:
                return p.copy()
            y += prior
            return _clip01(y).reshape(self._grid.shape)
        merged = self._merged_keys(distribution, tau_s)
        zero = (0, 0, 0)
        if len(merged) == 1 and zero in merged:
            return p.copy()
        flat = p.reshape(-1)
        out = np.zeros_like(flat)
        for key, w in merged.items():
            if key == zero:
                out += w * flat
                continue
            op = self.translation_operator(key)
            m = op.matrix
            with np.errstate(divide="ignore"):
                terms = np.log1p(-m.data * flat[m.indices])
            acc = np.bincount(op.rows, weights=terms, minlength=flat.size)
            out += w * (1.0 - (1.0 - (1.0 - op.covered) * prior) * np.exp(acc))
        result: FArray = _clip01(out).reshape(self._grid.shape)
        return result

    def _translate_linear(
        self, x: FArray, distribution: MotionDistribution, tau_s: float
    ) -> FArray | None:
        """``W x`` of the sum rule for flat ``x = p - prior`` (a new array); ``None`` when
        the distribution does not translate at all (``W`` is the identity)."""
        merged = self._merged_keys(distribution, tau_s)
        zero = (0, 0, 0)
        if len(merged) == 1 and zero in merged:
            return None
        # Averaged operators exist only for sets of more than _AVERAGE_FROM displacements.
        mix_key = tuple(sorted(merged.items())) if len(merged) > _AVERAGE_FROM else None
        mixed = None if mix_key is None else self._mix.get(mix_key)
        y: FArray
        if mixed is not None:
            y = mixed.matrix @ x
        elif self._grid.n_cells <= _STACK_MAX_CELLS:
            # One product with the lattice operators stacked (cached per key set: the
            # same corners recur while the weights change every ping), then the
            # weighted sum of its blocks.
            keys = tuple(k for k in merged if k != zero)
            weights = np.array([merged[k] for k in keys])
            y = weights @ (self._stacked(keys) @ x).reshape(len(keys), -1)
            if zero in merged:
                y += merged[zero] * x
        else:
            y = np.zeros_like(x)
            for key, w in merged.items():
                y += w * (x if key == zero else self.translation_operator(key).matrix @ x)
        if mixed is None:
            if mix_key is not None and mix_key == self._last_mix:
                self._mix.put(mix_key, self._average(merged))
            self._last_mix = mix_key
        return y

    def _stacked(self, keys: tuple[Key3, ...]) -> sp.csr_matrix:
        """The operators of ``keys`` stacked row-wise, ``(len(keys) * n, n)`` (cached)."""
        stack = self._stack.get(keys)
        if stack is None:
            ops = [self.translation_operator(k).matrix for k in keys]
            stack = ops[0] if len(ops) == 1 else sp.csr_matrix(sp.vstack(ops, format="csr"))
            self._stack.put(keys, stack)
        return stack

    def _average(self, merged: dict[Key3, float]) -> SparseOperator:
        n = self._grid.n_cells
        total = sp.csr_matrix((n, n), dtype=np.float64)
        for key, w in merged.items():
            if key == (0, 0, 0):
                total = total + w * sp.identity(n, dtype=np.float64, format="csr")
            else:
                total = total + w * self.translation_operator(key).matrix
        return SparseOperator.from_csr(sp.csr_matrix(total))

    # -------------------------------------------------------------- rotation
    def _averaged_overlap(self, marginal: Marginal, tau_s: float, axis: int) -> FArray | None:
        """Sector overlaps averaged over the marginal's rotations; ``None`` for no rotation."""
        shifts = [x * tau_s for x in marginal.nodes.tolist()]
        if not any(shifts):
            return None
        if axis == 0 and max(abs(t) for t in shifts) < self._yaw_linear[0]:
            # Azimuth overlaps are linear in the shift on each side of zero until an edge
            # meets another: the average is exact from the two one-sided slopes.
            _, w0, up, down = self._yaw_linear
            pos = neg = 0.0
            for w, t in zip(marginal.weights.tolist(), shifts, strict=True):
                if t > 0.0:
                    pos += w * t
                else:
                    neg += w * t
            out: FArray = w0 + pos * up
            out += neg * down
            return out
        key = ("avg", axis, tau_s, marginal.key())
        cached = self._rot.get(key)
        if cached is not None:
            return cached
        edges = self._grid.azimuth_edges_rad if axis == 0 else self._grid.elevation_edges_rad
        stack = sector_overlaps(edges, shifts, "angle" if axis == 0 else "sine")
        n = stack.shape[1]
        out = (marginal.weights @ stack.reshape(len(shifts), n * n)).reshape(n, n)
        self._rot.put(key, out)
        return out

    def _overlap(self, axis: int, shift_rad: float) -> FArray:
        if axis == 0:
            return sector_overlap(self._grid.azimuth_edges_rad, shift_rad, "angle")
        return sector_overlap(self._grid.elevation_edges_rad, shift_rad, "sine")

    def _rotate_linear(
        self, x: FArray, distribution: MotionDistribution, tau_s: float
    ) -> FArray | None:
        """The sum rule's averaged rotation of ``x = p - prior`` (grid-shaped; a new
        array), or ``None`` when the distribution does not rotate this grid."""
        A = self._averaged_overlap(distribution.yaw_rate, tau_s, 0) if self._use_yaw else None
        E = self._averaged_overlap(distribution.pitch_rate, tau_s, 1) if self._use_pitch else None
        if A is None and E is None:
            return None
        n_az, n_el, n_r = self._grid.shape
        if A is not None:
            x = (A @ x.reshape(n_az, n_el * n_r)).reshape(n_az, n_el, n_r)
        if E is not None:
            x = np.matmul(E, x)
        return x

    def _rotate(
        self, p: FArray, distribution: MotionDistribution, tau_s: float, prior: float
    ) -> FArray:
        if self._cfg.combine == "sum":
            x = self._rotate_linear(p - prior, distribution, tau_s)
            if x is None:
                return p.copy()
            x += prior
            return _clip01(x)
        yaw = distribution.yaw_rate if self._use_yaw else _ZERO
        pitch = distribution.pitch_rate if self._use_pitch else _ZERO
        if not (np.any(yaw.nodes * tau_s != 0.0) or np.any(pitch.nodes * tau_s != 0.0)):
            return p.copy()
        n_az, n_el, n_r = self._grid.shape
        sect = p.reshape(n_az * n_el, n_r)
        out = np.zeros_like(sect)
        for a, wa in zip((yaw.nodes * tau_s).tolist(), yaw.weights.tolist(), strict=True):
            for e, we in zip((pitch.nodes * tau_s).tolist(), pitch.weights.tolist(), strict=True):
                out += wa * we * self._union_rotation_sample(sect, a, e, prior)
        return _clip01(out).reshape(self._grid.shape)

    def _union_rotation_sample(
        self, sect: FArray, yaw: float, pitch: float, prior: float
    ) -> FArray:
        if yaw == 0.0 and pitch == 0.0:
            return sect
        W = np.kron(self._overlap(0, yaw), self._overlap(1, pitch))
        dst, src = np.nonzero(W)
        w = W[dst, src]
        covered = W.sum(axis=1)
        with np.errstate(divide="ignore"):
            terms = np.log1p(-w[:, None] * sect[src])
        acc = np.zeros_like(sect)
        np.add.at(acc, dst, terms)
        result: FArray = 1.0 - (1.0 - (1.0 - covered)[:, None] * prior) * np.exp(acc)
        return result

    # ------------------------------------------------------------ public API
    def propagate_translation(
        self,
        probability: npt.ArrayLike,
        distribution: MotionDistribution,
        tau_s: float,
        prior: float,
    ) -> FArray:
        """Translation step only; arguments and result as for :meth:`propagate`."""
        p, dist, tau, pr = self._check(probability, distribution, tau_s, prior)
        return self._translate(p, dist, tau, pr)

    def propagate_rotation(
        self,
        probability: npt.ArrayLike,
        distribution: MotionDistribution,
        tau_s: float,
        prior: float,
    ) -> FArray:
        """Rotation step only; arguments and result as for :meth:`propagate`."""
        p, dist, tau, pr = self._check(probability, distribution, tau_s, prior)
        return self._rotate(p, dist, tau, pr)

    def propagate(
        self,
        probability: npt.ArrayLike,
        distribution: MotionDistribution,
        tau_s: float,
        prior: float,
        *,
        check: bool = True,
    ) -> FArray:
        """Occupancy probability after ``tau_s`` of motion drawn from ``distribution``.

        Parameters
        ----------
        probability
            Occupancy probability, shape ``grid.shape``, values in ``[0, 1]``.
        distribution
            Velocity distribution (body frame; m/s and rad/s).
        tau_s
            Time since the previous ping (s, ``>= 0``). Zero (or zero motion) is exactly
            the identity.
        prior
            Probability given to the parts of cells that enter from outside the map.
        check
            ``False`` skips validating the arguments, for a caller whose state is valid
            by construction (the avoider's own map, every ping); wrong arguments then give
            wrong results instead of an error.

        Returns
        -------
        ndarray
            New probabilities, shape ``grid.shape``, in ``[0, 1]``. With the sum rule the
            translation and rotation are applied as one linear map of ``p - prior``,
            clipped once.

        Raises
        ------
        InputError
            ``probability`` of the wrong shape, non-finite or outside ``[0, 1]``;
            ``distribution`` not a :class:`MotionDistribution`; ``tau_s`` negative or not
            finite; ``prior`` outside ``[0, 1]``.
        """
        if check:
            p, dist, tau, pr = self._check(probability, distribution, tau_s, prior)
        else:
            p, dist, tau, pr = np.asarray(probability), distribution, tau_s, prior
        if self._cfg.combine != "sum":
            return self._rotate(self._translate(p, dist, tau, pr), dist, tau, pr)
        x = p.reshape(-1) - pr
        y = self._translate_linear(x, dist, tau)
        z = self._rotate_linear((x if y is None else y).reshape(self._grid.shape), dist, tau)
        if z is None:
            if y is None:
                return p.copy()
            z = y.reshape(self._grid.shape)
        z += pr
        return _clip01(z)

"""The decision rule: collision probability per action, posterior expected loss, takeover.

Equations (Morency, Stilwell & Krauss, sections Decision Rule, Probabilistic Trajectory and
Path Planning; fewbeam's range index ``i`` is 0-based, the paper's ``i - 1``)::

    w_i          = (I_x - i c_d) / I_x                           near-cell weight
    P(x)         = 1 - Π_{c swept by x} (1 - w_i(c) p_c)          one trajectory x
    P_k          = mean over the trajectories of action k of P(x)
    C0^k         = c · mean over x of arccos(cos φw cos φx cos(θw - θx) + sin φw sin φx)
    L(a^0, H0)   = C0^0,                 L(a^0, H1) = C0^0 + C1
    L(a^k, H0)   = C0^k - C0^0 + C_m,    L(a^k, H1) = C0^k - C0^0 + C_m + C1   (k != 0)
    R_k          = L(a^k, H0)(1 - P_k) + L(a^k, H1) P_k = L(a^k, H0) + C1 P_k
    a*           = argmin_k R_k
    saturated    min_k P_k > P_sat: a* = the action ending most directly away from the
                 evidence e (below), over all actions (argmin_k H_k, H_k = mean over x of
                 Σ -ln(1 - w_i p_c), if e = 0); a committed turn is held
    ties         R_k <= min R + tie_tolerance · C1: the tied action whose final forward
                 vectors point most directly away from the evidence e = Σ_c w_i p_c u_c
                 (u_c the unit vector of cell c's centre direction) is chosen

``log(1 - P(x))`` for every trajectory is one sparse product ``A @ log1p(-w p)`` with
``A`` the 0/1 trajectory-by-cell swept indicator, cached per quantised speed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import numpy.typing as npt
import scipy.sparse as sp

from fewbeam.cache import LRU
from fewbeam.checks import is_finite_real
from fewbeam.decision._config import DecisionConfig
from fewbeam.decision._sweep import swept_cell_operator
from fewbeam.decision._trajectory import TrajectoryEnsemble, TrajectorySet
from fewbeam.errors import ConfigError, InputError
from fewbeam.map import PolarGrid

__all__ = ["DecisionMaker", "DecisionResult", "HelmPlan"]

#: Largest ``w p`` fed to ``log1p(-w p)``: a certain cell gives P = 1 to rounding, not -inf.
_WP_MAX = 1.0 - 2.0**-52

#: The opposite of each side (commitment rule).
_OPPOSITE = {"left": "right", "right": "left", "up": "down", "down": "up"}

#: Quanta of the helm-plan operator cache: relative line heading, cross-track, pitch.
_PLAN_YAW_STEP_RAD = math.radians(2.0)
_PLAN_CROSS_STEP_M = 0.25
_PLAN_PITCH_STEP_RAD = math.radians(1.0)
_PLAN_CACHE_SIZE = 256
#: The plan is not swept when a path through every cell of the map would carry less than
#: this fraction of the release risk (``risk_tolerance · release_factor``).
_PLAN_SKIP_FRACTION = 0.1


@dataclass(frozen=True)
class HelmPlan:
    """What the helm will do when the avoider does not act (``a⁰``), body-relative.

    Parameters
    ----------
    track_yaw_rad
        Heading of the line the guidance follows (or, without a line, of the waypoint),
        relative to the current heading (rad, + to starboard).
    cross_track_m
        Distance of the vehicle from the line (m, + to starboard of it); 0 without a line.
    lookahead_m
        Look-ahead of the line-of-sight guidance (m); ``inf``: a constant heading command.
    pitch_rad
        Pitch the helm commands relative to the current one (rad, + up).
    """

    track_yaw_rad: float
    cross_track_m: float = 0.0
    lookahead_m: float = math.inf
    pitch_rad: float = 0.0


#: Actions scored on each grid of the 2 x 2-D approximation.
_PLANE_ACTIONS = {
    "horizontal": ("straight", "left", "right"),
    "vertical": ("straight", "up", "down"),
}


@dataclass(frozen=True, eq=False)
class DecisionResult:
    """What the decision rule chose for one ping.

    Attributes
    ----------
    action
        The command to execute: ``"straight"`` (helm keeps control) unless ``takeover``.
    takeover
        Whether the avoider takes control from the helm.
    best_action
        ``a*``, the action of least expected loss, whether or not the avoider takes over.
    collision_probability
        ``P_k``, probability of collision over the horizon for each action.
    expected_loss
        ``R_k``, posterior expected loss of each action (with the false-alarm offset).
    waypoint_cost
        ``C0^k = c · angle(final heading, waypoint)``, before the offset (0 without a
        waypoint).
    plan_collision_probability
        ``P(collision | a⁰)``, the risk the takeover and the release are judged on: the
        helm's plan (``config.a0 = "helm_plan"`` with a :class:`HelmPlan`), otherwise
        ``straight``'s.
    side_reversals
        Reversals of the committed side since the avoider took control.
    """

    action: str
    takeover: bool
    best_action: str
    collision_probability: Mapping[str, float]
    expected_loss: Mapping[str, float]
    waypoint_cost: Mapping[str, float]
    plan_collision_probability: float = 0.0
    side_reversals: int = 0


@dataclass(frozen=True, eq=False)
class _Operator:
    """A speed's swept-cell operator with what the per-ping scoring needs of its paths."""

    matrix: sp.csr_matrix
    trajectories: TrajectorySet
    #: Final forward vectors ``(cos φ cos θ, cos φ sin θ, sin φ)`` of every trajectory,
    #: action-major, ``(n_actions · n_trajectories, 3)``: the waypoint cost's basis.
    final_forward: npt.NDArray[np.float64]
    #: Per action, the mean over its trajectories of the final forward vector's starboard
    #: and up components, ``(n_actions, 2)``: the tie-break's basis.
    mean_side_up: npt.NDArray[np.float64]

    @classmethod
    def build(cls, matrix: sp.csr_matrix, ts: TrajectorySet) -> _Operator:
        th, ph = ts.final_yaw_rad, ts.final_pitch_rad
        forward = np.stack((np.cos(ph) * np.cos(th), np.cos(ph) * np.sin(th), np.sin(ph)), -1)
        side_up = np.stack(((np.cos(ph) * np.sin(th)).mean(axis=1), np.sin(ph).mean(axis=1)), -1)
        return cls(matrix, ts, forward.reshape(-1, 3), side_up)


def _weighted_side_up(grid: PolarGrid, weight: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """``weight`` times the (starboard, up) components of each cell's centre direction."""
    a = grid.azimuth_centres_rad[:, None, None]
    e = grid.elevation_centres_rad[None, :, None]
    ones = np.ones(grid.shape)
    side = (np.cos(e) * np.sin(a) * ones).reshape(-1)
    up = (np.sin(e) * ones).reshape(-1)
    return np.stack([weight * side, weight * up], axis=1)


class DecisionMaker:
    """Scores the avoidance actions on the polar map and applies the takeover rule.

    Parameters
    ----------
    grids
        ``(grid_3d,)`` for the full 3-D map, or ``(horizontal, vertical)`` for the
        2 x 2-D approximation. In 3-D every action is scored on the one grid. In 2 x 2-D
        ``left``/``right`` are scored on the horizontal grid, ``up``/``down`` on the
        vertical grid, and ``straight`` on both, with the vertical grid's centre sector
        (the centre beam, observed identically in both maps) counted once, from the
        horizontal grid.
    config
        Settings; :class:`DecisionConfig` defaults if omitted.
    rng
        Generator for the trajectory draws, used once here; if omitted,
        ``numpy.random.default_rng(config.trajectory_seed)``.

    Raises
    ------
    InputError
        If ``grids`` is not one 3-D grid or a (horizontal, vertical) pair with equal range
        bins.
    ConfigError
        If the trajectories at ``config.max_speed_mps`` over ``config.horizon_s`` reach
        beyond the map's maximum range (the part of a trajectory outside the map would
        count as free).

    Examples
    --------
    >>> from fewbeam.sonar import SonarGeometry
    >>> grids = PolarGrid.pair_from_geometry(SonarGeometry.paper_9beam())
    >>> dm = DecisionMaker(grids, DecisionConfig(n_trajectories=4), np.random.default_rng(0))
    >>> empty = tuple(np.full(g.shape, 1e-6) for g in grids)
    >>> res = dm.choose(empty, speed_mps=1.5)
    >>> res.action, res.takeover, res.collision_probability["straight"] < 1e-3
    ('straight', False, True)
    >>> wall = tuple(p.copy() for p in empty)
    >>> wall[0][2, 0, 40:44] = 0.9          # echo in the centre beam 9-10 m ahead
    >>> res = dm.choose(wall, speed_mps=1.5)
    >>> res.takeover, res.action in ("left", "right", "up", "down")
    (True, True)
    """

    def __init__(
        self,
        grids: Sequence[PolarGrid],
        config: DecisionConfig | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        cfg = DecisionConfig() if config is None else config
        if not isinstance(cfg, DecisionConfig):
            raise InputError(f"config must be a DecisionConfig, got {type(cfg).__name__}")
        gs = tuple(grids)
        kinds = tuple(g.kind if isinstance(g, PolarGrid) else None for g in gs)
        if kinds not in (("3d",), ("horizontal", "vertical")):
            raise InputError(
                "grids must be (PolarGrid of kind '3d',) or (horizontal, vertical) PolarGrids, "
                f"got kinds {kinds}"
            )
        if len(gs) == 2 and not np.array_equal(gs[0].range_edges_m, gs[1].range_edges_m):
            raise InputError("the horizontal and vertical grids must have the same range bins")
        self._grids = gs
        self._config = cfg
        gen = np.random.default_rng(cfg.trajectory_seed) if rng is None else rng
        self._ensemble = TrajectoryEnsemble.sample(
            cfg.trajectory_model, cfg.actions, cfg.n_trajectories, gen
        )
        max_range = float(gs[0].range_edges_m[-1])
        reach = cfg.reach_m(self._ensemble.max_speed_factor(), max_range)
        self._max_range_m = max_range
        if reach > max_range:
            raise ConfigError(
                f"the horizon (horizon_s = {cfg.horizon_s:g} s at max_speed_mps = "
                f"{cfg.max_speed_mps:g} m/s, horizon_min_m = {cfg.horizon_min_m:g} m) "
                f"(with the speed spread and the {cfg.tube_radius_m:g} m tube) reaches "
                f"{reach:.3g} m, beyond the map's {max_range:g} m; shorten the horizon or "
                "lower max_speed_mps",
                key="horizon_s",
            )
        self._actions = cfg.actions
        self._n_act = len(cfg.actions)
        self._i_straight = cfg.actions.index("straight")
        bin_m = min(float(np.diff(g.range_edges_m).min()) for g in gs)
        self._step_m = min(0.5 * bin_m, 0.5 * cfg.tube_radius_m)
        n_r = gs[0].n_r
        # Near-cell weight w_i = (I_x - i c_d) / I_x, i 0-based, broadcast over (az, el, r).
        w = (n_r - np.arange(n_r) * cfg.c_d) / n_r
        self._weights = tuple(np.ascontiguousarray(np.broadcast_to(w, g.shape)).ravel() for g in gs)
        self._n_cells = sum(g.n_cells for g in gs)
        # Cells inside the blanking range are never swept (see DecisionConfig.blanking_m).
        self._blank = tuple(
            np.broadcast_to(g.range_edges_m[1:] <= cfg.blanking_m, g.shape).ravel() for g in gs
        )
        self._excluded = self._shared_centre_cells() | self._blank[1] if len(gs) == 2 else None
        self._cache: LRU[int, _Operator] = LRU(cfg.cache_size)
        self._plan_cache: LRU[tuple[int, ...], sp.csr_matrix] = LRU(_PLAN_CACHE_SIZE)
        self._held: str | None = None
        self._held_count = 0
        self._committed: dict[str, str] = {}
        self._reversals = 0
        # Per grid, the near-cell weight times the starboard and up components of every
        # cell's centre direction, (n_cells, 2): the tie-break's evidence is p @ this.
        self._side_up = tuple(
            _weighted_side_up(g, w) for g, w in zip(gs, self._weights, strict=True)
        )

    # ------------------------------------------------------------ properties
    @property
    def config(self) -> DecisionConfig:
        """The settings."""
        return self._config

    @property
    def grids(self) -> tuple[PolarGrid, ...]:
        """The grids actions are scored on."""
        return self._grids

    @property
    def actions(self) -> tuple[str, ...]:
        """Action names, in the configured order."""
        return self._actions

    @property
    def ensemble(self) -> TrajectoryEnsemble:
        """The trajectory draws (fixed at construction)."""
        return self._ensemble

    # ---------------------------------------------------------- operators
    def _shared_centre_cells(self) -> npt.NDArray[np.bool_]:
        """Vertical-grid cells in the horizontal grid's elevation sector (the centre beam)."""
        h, v = self._grids
        el_h = h.elevation_edges_rad
        el_v = v.elevation_edges_rad
        shared = (np.abs(el_v[:-1] - el_h[0]) < 1e-9) & (np.abs(el_v[1:] - el_h[-1]) < 1e-9)
        mask = np.zeros(v.shape, dtype=bool)
        mask[:, shared, :] = True
        return mask.ravel()

    def _key(self, speed_mps: float) -> int:
        return round(speed_mps / self._config.speed_step_mps)

    def _operator(self, key: int) -> _Operator:
        op = self._cache.get(key)
        if op is not None:
            return op
        cfg = self._config
        speed = min(key * cfg.speed_step_mps, cfg.max_speed_mps)
        ts = self._ensemble.at_speed(
            speed, horizon_s=cfg.horizon_at(speed, self._max_range_m), step_m=self._step_m
        )
        paths = ts.points_m.reshape(-1, *ts.points_m.shape[2:])
        n_per = self._ensemble.n_per_action
        act_of_row = np.repeat(np.array(self._actions), n_per)
        rho = cfg.tube_radius_m
        if len(self._grids) == 1:
            matrix = swept_cell_operator(self._grids[0], paths, rho, excluded_cells=self._blank[0])
        else:
            h, v = self._grids
            rows_h = np.isin(act_of_row, _PLANE_ACTIONS["horizontal"])
            rows_v = np.isin(act_of_row, ("up", "down"))
            a_h = swept_cell_operator(h, paths, rho, rows=rows_h, excluded_cells=self._blank[0])
            a_v = swept_cell_operator(v, paths, rho, rows=rows_v, excluded_cells=self._blank[1])
            a_v0 = swept_cell_operator(
                v,
                paths,
                rho,
                rows=act_of_row == "straight",
                excluded_cells=self._excluded,
            )
            matrix = sp.hstack((a_h, a_v + a_v0), format="csr")
        matrix.sort_indices()
        op = _Operator.build(matrix, ts)
        self._cache.put(key, op)
        return op

    def _sweep_like_straight(self, paths: npt.NDArray[np.float64]) -> sp.csr_matrix:
        """Swept-cell operator of paths scored as ``straight`` is (both grids in 2 x 2-D)."""
        rho = self._config.tube_radius_m
        if len(self._grids) == 1:
            return swept_cell_operator(self._grids[0], paths, rho, excluded_cells=self._blank[0])
        h, v = self._grids
        a_h = swept_cell_operator(h, paths, rho, excluded_cells=self._blank[0])
        a_v = swept_cell_operator(v, paths, rho, excluded_cells=self._excluded)
        return sp.hstack((a_h, a_v), format="csr")

    def _plan_operator(self, key: int, plan: HelmPlan) -> sp.csr_matrix | None:
        """The plan's swept-cell operator, or ``None`` when the plan is ``straight``."""
        la = plan.lookahead_m
        pk = (
            key,
            round(plan.track_yaw_rad / _PLAN_YAW_STEP_RAD),
            round(plan.cross_track_m / _PLAN_CROSS_STEP_M) if math.isfinite(la) else 0,
            round(la) if math.isfinite(la) else -1,
            round(plan.pitch_rad / _PLAN_PITCH_STEP_RAD),
        )
        heading_err = pk[1] * _PLAN_YAW_STEP_RAD
        if math.isfinite(la):
            heading_err -= math.atan(pk[2] * _PLAN_CROSS_STEP_M / max(la, 1e-9))
        if abs(heading_err) < 0.5 * _PLAN_YAW_STEP_RAD and pk[4] == 0:
            return None  # on the line, heading along it: the helm holds its course
        cached = self._plan_cache.get(pk)
        if cached is not None:
            return cached
        cfg = self._config
        quantised = HelmPlan(
            pk[1] * _PLAN_YAW_STEP_RAD,
            pk[2] * _PLAN_CROSS_STEP_M if math.isfinite(la) else 0.0,
            float(pk[3]) if math.isfinite(la) else math.inf,
            pk[4] * _PLAN_PITCH_STEP_RAD,
        )
        paths = self._plan_paths(min(key * cfg.speed_step_mps, cfg.max_speed_mps), quantised)
        op = self._sweep_like_straight(paths)
        op.sort_indices()
        self._plan_cache.put(pk, op)
        return op

    def plan_trajectories(self, speed_mps: float, plan: HelmPlan) -> npt.NDArray[np.float64]:
        """The helm plan's sampled trajectories at a speed, ``(n_trajectories, n_t, 3)`` (m)."""
        return self._plan_paths(self._check_speed(speed_mps), plan)

    def _plan_paths(self, speed: float, plan: HelmPlan) -> npt.NDArray[np.float64]:
        """The plan's trajectories at ``speed`` over the horizon, ``(n_trajectories, n_t, 3)``."""
        cfg = self._config
        ts = self._ensemble.plan_at_speed(
            speed,
            horizon_s=cfg.horizon_at(speed, self._max_range_m),
            step_m=self._step_m,
            track_yaw_rad=plan.track_yaw_rad,
            cross_track_m=plan.cross_track_m,
            lookahead_m=plan.lookahead_m,
            pitch_cmd_rad=plan.pitch_rad,
        )
        out: npt.NDArray[np.float64] = ts.points_m[0]
        return out

    def swept_operator(self, speed_mps: float) -> sp.csr_matrix:
        """The 0/1 trajectory-by-cell operator used at a speed.

        Rows are trajectories, action-major (``n_actions · n_trajectories``); columns are
        the flat cells of the grids, concatenated in the order of ``grids``.
        """
        return self._operator(self._key(self._check_speed(speed_mps))).matrix

    def trajectories(self, speed_mps: float) -> Mapping[str, npt.NDArray[np.float64]]:
        """Sampled trajectory points per action at a speed, ``(n_trajectories, n_t, 3)`` (m).

        Body frame (x fwd, y stbd, z down) of the current attitude; for plotting.
        """
        ts = self._operator(self._key(self._check_speed(speed_mps))).trajectories
        return MappingProxyType({a: ts.points_m[k] for k, a in enumerate(self._actions)})

    # -------------------------------------------------------------- choose
    def _check_speed(self, speed_mps: float) -> float:
        if not is_finite_real(speed_mps) or speed_mps < 0.0:
            raise InputError(f"speed_mps must be a finite number >= 0, got {speed_mps!r}")
        s = float(speed_mps)
        if s > self._config.max_speed_mps * (1.0 + 1e-9):
            raise InputError(
                f"speed_mps = {s:g} exceeds config.max_speed_mps = {self._config.max_speed_mps:g}"
            )
        return s

    def _log_free(
        self, probabilities: Sequence[npt.ArrayLike], check: bool = True
    ) -> npt.NDArray[np.float64]:
        """``log1p(-w p)`` of every cell of the grids, concatenated (a new array)."""
        if len(probabilities) != len(self._grids):
            raise InputError(
                f"probabilities must hold {len(self._grids)} array(s), one per grid "
                f"({', '.join(g.kind for g in self._grids)}), got {len(probabilities)}"
            )
        out = np.empty(self._n_cells)
        start = 0
        for g, w, p_in in zip(self._grids, self._weights, probabilities, strict=True):
            p = np.asarray(p_in, dtype=np.float64)
            if check:
                if p.shape != g.shape and p.shape != (g.n_cells,):
                    raise InputError(
                        f"probabilities of the {g.kind} grid must have shape {g.shape}, "
                        f"got {p.shape}"
                    )
                lo, hi = p.min(), p.max()
                if not (lo >= 0.0 and hi <= 1.0):
                    raise InputError(
                        f"probabilities of the {g.kind} grid must lie in [0, 1], got range "
                        f"[{lo!r}, {hi!r}]"
                    )
            np.multiply(w, p.reshape(-1), out=out[start : start + g.n_cells])
            start += g.n_cells
        np.minimum(out, _WP_MAX, out=out)
        np.negative(out, out=out)
        return np.log1p(out, out=out)

    def collision_probabilities(
        self, probabilities: Sequence[npt.ArrayLike], speed_mps: float
    ) -> npt.NDArray[np.float64]:
        """``P(x)`` of every trajectory, shape ``(n_actions, n_trajectories)``."""
        op = self._operator(self._key(self._check_speed(speed_mps)))
        log_free = op.matrix @ self._log_free(probabilities)
        p_traj: npt.NDArray[np.float64] = np.clip(-np.expm1(log_free), 0.0, 1.0)
        return p_traj.reshape(self._n_act, -1)

    def _waypoint_cost(self, op: _Operator, waypoint: tuple[float, float] | None) -> list[float]:
        if waypoint is None:
            return [0.0] * self._n_act
        try:
            yaw_w, pitch_w = (float(waypoint[0]), float(waypoint[1]))
            ok = len(waypoint) == 2 and math.isfinite(yaw_w) and math.isfinite(pitch_w)
        except (TypeError, ValueError, IndexError):
            ok = False
        if not ok:
            raise InputError(
                f"waypoint must be None or (yaw_rad, pitch_rad), two finite numbers, "
                f"got {waypoint!r}"
            )
        # cos(angle) = cos φw cos φx cos(θw - θx) + sin φw sin φx, as a dot product of the
        # two forward vectors.
        cp = math.cos(pitch_w)
        toward = np.array([cp * math.cos(yaw_w), cp * math.sin(yaw_w), math.sin(pitch_w)])
        cos_angle = op.final_forward @ toward
        np.clip(cos_angle, -1.0, 1.0, out=cos_angle)
        angle = np.arccos(cos_angle, out=cos_angle).reshape(self._n_act, -1)
        c = self._config.waypoint_cost_c
        return [c * a for a in (np.add.reduce(angle, axis=1) / angle.shape[1]).tolist()]

    def choose(
        self,
        probabilities: Sequence[npt.ArrayLike],
        speed_mps: float,
        waypoint: tuple[float, float] | None = None,
        *,
        plan: HelmPlan | None = None,
        check: bool = True,
    ) -> DecisionResult:
        """Score every action on the map and apply the takeover rule.

        Parameters
        ----------
        probabilities
            Occupancy probability of every cell of each grid, one array per grid in the
            order of ``grids``, each shaped ``grid.shape`` (or flat ``(grid.n_cells,)``),
            values in [0, 1].
        speed_mps
            Speed through the water (m/s), in ``[0, config.max_speed_mps]``.
        waypoint
            Direction to the waypoint relative to the current forward axis,
            ``(yaw_rad, pitch_rad)`` (yaw + to starboard, pitch + up), or None (no waypoint
            cost).
        plan
            The helm's plan, ``a⁰`` (used when ``config.a0 == "helm_plan"``); ``None``:
            ``straight``.
        check
            ``False`` skips the shape and range checks of ``probabilities`` (for the
            avoider, whose map is valid by construction).

        Returns
        -------
        DecisionResult

        Raises
        ------
        InputError
            If the probabilities have the wrong number, shape or range, the speed is
            negative, not finite or above ``max_speed_mps``, or the waypoint is malformed.
        """
        cfg = self._config
        key = self._key(self._check_speed(speed_mps))
        op = self._operator(key)
        cells_log_free = self._log_free(probabilities, check)
        log_free = op.matrix @ cells_log_free
        # Hazard H_k = mean over k's trajectories of Σ -ln(1 - w p): the expected number of
        # occupied cells swept, which still orders actions where P_k has saturated at 1.
        hazard = (
            np.add.reduce(log_free.reshape(self._n_act, -1), axis=1)
            / -(log_free.size // self._n_act)
        ).tolist()
        p_traj = np.expm1(log_free, out=log_free).reshape(self._n_act, -1)
        # P_k = mean of 1 - Π(1 - w p) = -mean(expm1(log_free)), clipped to [0, 1].
        sums = (np.add.reduce(p_traj, axis=1) / -p_traj.shape[1]).tolist()
        p_act = [min(max(v, 0.0), 1.0) for v in sums]
        c0 = self._waypoint_cost(op, waypoint)
        i0 = self._i_straight
        # False-alarm offset (paper, Decision Rule): C0^k - C0^0 for k != 0, C0^0 for k = 0.
        loss_h0 = [c - c0[i0] + cfg.manoeuvre_cost_cm for c in c0]
        loss_h0[i0] = c0[i0]
        risk = [loss + cfg.collision_cost_c1 * p for loss, p in zip(loss_h0, p_act, strict=True)]
        saturated = min(p_act) > cfg.saturation_probability
        if saturated:
            # Every action is more likely than not to collide: the waypoint costs mean
            # nothing against that, and the wide sectors no longer tell the way out (a wall
            # across the fan fills every trajectory's path). Turn away from what the sonar
            # sees, as the tie-break does; the least hazard if it sees nothing to either side.
            i_least = min(range(self._n_act), key=hazard.__getitem__)
            best = self._actions[self._away(list(range(self._n_act)), op, probabilities, i_least)]
        else:
            best = self._actions[self._best(risk, op, probabilities)]
        p_by = dict(zip(self._actions, p_act, strict=True))
        risk_by = dict(zip(self._actions, risk, strict=True))
        p_plan = p_by["straight"]
        if cfg.a0 == "helm_plan" and plan is not None:
            # Upper bound of any path's risk: one that sweeps every cell of the map. When
            # even that is negligible, the plan need not be swept (nor its operator built).
            bound = float(-np.expm1(np.add.reduce(cells_log_free)))
            if bound <= _PLAN_SKIP_FRACTION * cfg.risk_tolerance * cfg.release_factor:
                p_plan = bound
            else:
                plan_op = self._plan_operator(key, plan)
                if plan_op is not None:
                    lp = plan_op @ cells_log_free
                    p_plan = min(max(float(-np.expm1(lp).mean()), 0.0), 1.0)
        takeover, action = self._takeover(p_by, risk_by, best, p_plan, saturated)
        return DecisionResult(
            action=action,
            takeover=takeover,
            best_action=best,
            collision_probability=MappingProxyType(p_by),
            expected_loss=MappingProxyType(risk_by),
            waypoint_cost=MappingProxyType(dict(zip(self._actions, c0, strict=True))),
            plan_collision_probability=p_plan,
            side_reversals=self._reversals,
        )

    def _best(
        self, risk: list[float], op: _Operator, probabilities: Sequence[npt.ArrayLike]
    ) -> int:
        """Index of the action of least expected loss, ties broken away from the evidence."""
        i_best = min(range(len(risk)), key=risk.__getitem__)  # the first least, as argmin
        tol = self._config.tie_tolerance * self._config.collision_cost_c1
        limit = risk[i_best] + tol
        tied = [i for i, r in enumerate(risk) if r <= limit]
        if tol <= 0.0 or len(tied) < 2:
            return i_best
        return self._away(tied, op, probabilities, i_best)

    def _away(
        self,
        candidates: list[int],
        op: _Operator,
        probabilities: Sequence[npt.ArrayLike],
        default: int,
    ) -> int:
        """The candidate whose trajectories end pointing most directly away from the evidence."""
        # Evidence e = Σ_c w_i p_c u_c (starboard and up components).
        side, up = 0.0, 0.0
        for side_up, p in zip(self._side_up, probabilities, strict=True):
            e = np.asarray(p, dtype=np.float64).reshape(-1) @ side_up
            side += float(e[0])
            up += float(e[1])
        if side == 0.0 and up == 0.0:
            return default
        # Mean final forward vectors (body frame, y starboard, z up here) against it.
        toward = op.mean_side_up[candidates] @ np.array([side, up])
        return candidates[int(np.argmin(toward))]

    # ----------------------------------------------------------- hysteresis
    def _takeover(
        self,
        p: Mapping[str, float],
        risk: Mapping[str, float],
        best: str,
        p0: float,
        saturated: bool = False,
    ) -> tuple[bool, str]:
        """The takeover state machine (see :meth:`reset` and the module notes).

        HELM --P(a⁰) > tol--> AVOID(a*); AVOID stays while P(a⁰) > tol · release_factor
        or fewer than ``hold_min_decisions`` decisions have passed since takeover; during
        the hold it keeps its action unless that action's own risk exceeds tol, else
        follows a*. With ``commit_side`` the choice is restricted to the committed sides.
        """
        cfg = self._config
        if self._held is None:
            if p0 > cfg.risk_tolerance:
                self._committed, self._reversals = {}, 0
                choice = self._commit(p, risk, best, saturated)
                self._held, self._held_count = choice, 1
                return True, choice
            return False, "straight"
        self._held_count += 1
        in_hold = self._held_count <= cfg.hold_min_decisions
        if not in_hold and p0 <= cfg.risk_tolerance * cfg.release_factor:
            self._held, self._held_count = None, 0
            self._committed = {}
            return False, "straight"
        if not (in_hold and p[self._held] <= cfg.risk_tolerance):
            self._held = self._commit(p, risk, best, saturated)
        return True, self._held

    def _commit(
        self, p: Mapping[str, float], risk: Mapping[str, float], best: str, saturated: bool
    ) -> str:
        """``best`` unless it abandons the committed manoeuvre; commits to the first one.

        Rule: the first manoeuvre (left, right, up or down) chosen during a takeover is
        committed. Another one is taken only when the committed one is more likely than
        not to collide (``P > saturation_probability``) and the other's risk is within the
        tolerance and below half of the committed one's (a switch; counted as a side
        reversal between left and right). A committed climb or dive gives way to a turn
        sooner, once its own risk passes the tolerance: the commitment is there against
        port-starboard dithering, and a wall through the water column shows in the
        vertical beams only after the centre beam, so a climb chosen on the centre beam's
        evidence alone must not be flown into it. Otherwise the committed manoeuvre goes on,
        unless ``straight`` (hold the course reached so far) has a lower expected loss by
        more than the tie tolerance and is no riskier. When every action is saturated, a
        committed turn goes on (turning away until the way is clear, however long that
        takes); a committed climb or dive gives way to the turn away from the evidence.
        """
        if not self._config.commit_side:
            return best
        held = self._committed.get("manoeuvre")
        if saturated:
            if held in ("left", "right"):
                return held
            if best in _OPPOSITE:
                self._committed["manoeuvre"] = best
            return best
        choice = best
        if held is not None and best not in (held, "straight"):
            tol = self._config.risk_tolerance
            bar = self._config.saturation_probability
            if held in ("up", "down") and best in ("left", "right"):
                bar = min(bar, tol)
            if p[held] > bar and p[best] <= min(tol, 0.5 * p[held]):
                if {held, best} == {"left", "right"}:
                    self._reversals += 1
            else:
                # Hold the course reached only when that is clearly better (beyond the
                # tie tolerance) and no riskier: between equals, the avoidance goes on.
                margin = self._config.tie_tolerance * self._config.collision_cost_c1
                better = risk["straight"] < risk[held] - margin
                choice = "straight" if better and p["straight"] <= p[held] else held
        if choice in _OPPOSITE:
            self._committed["manoeuvre"] = choice
        return choice

    def reset(self) -> None:
        """Return control to the helm and forget the hysteresis state (keeps the cache)."""
        self._held, self._held_count = None, 0
        self._committed, self._reversals = {}, 0

    @property
    def in_control(self) -> bool:
        """Whether the avoider currently holds control (hysteresis state)."""
        return self._held is not None

"""The avoider's cases of the benchmark: the step, its parts, their oracles' checks.

Every case builds its inputs from fixed seeds, checks the result against a reference
(:mod:`fewbeam.bench._oracles` or a stated property) and only then times it. A failed
check raises :class:`~fewbeam.bench.BenchmarkCheckError`; no figure is reported for code
that gives wrong answers.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from fewbeam.avoider import Avoider, AvoiderConfig, Waypoint
from fewbeam.bench._base import Progress, check, stats_us
from fewbeam.bench._oracles import (
    bayes_update_oracle,
    collision_oracle,
    llr_oracle,
    propagate_oracle,
)
from fewbeam.decision import DecisionMaker, DecisionResult, HelmPlan
from fewbeam.map import PolarMap
from fewbeam.measurement import (
    BackgroundEstimator,
    CrossBeamAttribution,
    dilated_background_db,
    log_likelihood_ratio,
)
from fewbeam.motion import (
    Propagator,
    motion_distribution_from_nav,
    ray_directions,
    translation_operator,
)
from fewbeam.navigation import NavState
from fewbeam.sonar import Ping, SonarGeometry

__all__ = [
    "WAYPOINT",
    "AvoiderParts",
    "StepSequence",
    "bench_avoider",
    "check_scripted_approach",
]

BACKGROUND_DB = 60.0
ECHO_DB = 20.0
SPEED_MPS = 1.5


# ------------------------------------------------------------------------------ inputs
@dataclass(frozen=True)
class StepSequence:
    """A scripted run: navigation changing every ping and background pings with echoes.

    The speed, sway and yaw rate are random walks (new values every ping, as a DVL and
    gyro give them), so the motion model sees a new velocity distribution every ping.
    An echo 20 dB over the background closes in the centre beam from 45 m every 300
    pings, so the decision sees both quiet and threatening maps.
    """

    geometry: SonarGeometry
    navs: tuple[NavState, ...]
    seed: int

    @classmethod
    def make(
        cls, geometry: SonarGeometry, n: int, seed: int, walk: float = 1.0, sway: bool = True
    ) -> StepSequence:
        """``n`` pings; ``walk`` scales the random walks' steps (0.005 m/s, 0.002 rad/s);
        ``sway=False`` keeps the sway at zero (fewer lattice corners on large grids)."""
        rng = np.random.default_rng(seed)
        speed = np.clip(SPEED_MPS + np.cumsum(rng.normal(0.0, 0.005 * walk, n)), 0.8, 2.2)
        sway_walk = np.cumsum(rng.normal(0.0, 0.002 * walk, n)) * (1.0 if sway else 0.0)
        sway_mps = np.clip(sway_walk, -0.2, 0.2)
        yaw = np.clip(np.cumsum(rng.normal(0.0, 0.002 * walk, n)), -0.2, 0.2)
        dt = geometry.ping_interval_s
        navs = tuple(
            NavState(
                t_s=i * dt,
                speed_mps=float(speed[i]),
                speed_std_mps=0.05,
                sway_mps=float(sway_mps[i]),
                sway_std_mps=0.05,
                heave_mps=0.0,
                heave_std_mps=0.05,
                yaw_rate_rps=float(yaw[i]),
                yaw_rate_std_rps=math.radians(0.5),
                pitch_rate_rps=0.0,
                pitch_rate_std_rps=math.radians(0.5),
                heading_rad=0.0,
                pitch_rad=0.0,
            )
            for i in range(n)
        )
        return cls(geometry, navs, seed)

    def __len__(self) -> int:
        return len(self.navs)

    def pings(self) -> Iterator[Ping]:
        """The pings, drawn lazily from the sequence's own generator (same every call)."""
        g = self.geometry
        rng = np.random.default_rng(self.seed + 1)
        centre = _centre_beam(g)
        base = np.full((g.n_beams, g.n_bins), 10.0 ** (BACKGROUND_DB / 10.0))
        for i, nav in enumerate(self.navs):
            mean = base
            r = 45.0 - SPEED_MPS * g.ping_interval_s * ((i % 300) - 50)
            b = int(r / g.bin_length_m)
            if i % 300 >= 50 and 0 <= b < g.n_bins:
                mean = base.copy()
                mean[centre, b] *= 10.0 ** (ECHO_DB / 10.0)
            level = 10.0 * np.log10(mean * rng.standard_exponential(mean.shape))
            yield Ping(nav.t_s, level)


def _centre_beam(g: SonarGeometry) -> int:
    return int(np.argmin([abs(b.azimuth_rad) + abs(b.elevation_rad) for b in g.beams]))


#: The waypoint every case steers toward: 0.05 rad to starboard of the start heading, level.
WAYPOINT = Waypoint(heading_rad=0.05, pitch_rad=0.0)


# ------------------------------------------------------------------ avoider: the check
def check_scripted_approach(
    geometry: SonarGeometry, representation: str, quiet_pings: int = 300
) -> dict[str, Any]:
    """The avoider's decisions on a scripted approach (the behavioural test's reference).

    40 background pings, then an echo 20 dB over the background closing in the centre
    beam from 45 m at 1.5 m/s: the avoider must take over with a manoeuvre before the
    echo is within 10 m. Then ``quiet_pings`` background-only pings on a fresh avoider:
    at most one takeover (the issue's false-alarm goal is 1 in 1,000).
    """
    av = Avoider(geometry, AvoiderConfig(representation=representation))  # type: ignore[arg-type]
    rng = np.random.default_rng(1)
    g = geometry
    centre = _centre_beam(g)
    base = np.full((g.n_beams, g.n_bins), 10.0 ** (BACKGROUND_DB / 10.0))

    def nav(t: float) -> NavState:
        return NavState(
            t_s=t,
            speed_mps=SPEED_MPS,
            speed_std_mps=0.05,
            sway_mps=0.0,
            sway_std_mps=0.05,
            heave_mps=0.0,
            heave_std_mps=0.05,
            yaw_rate_rps=0.0,
            pitch_rate_rps=0.0,
        )

    def ping(t: float, r: float | None) -> Ping:
        mean = base.copy()
        if r is not None and 0 <= int(r / g.bin_length_m) < g.n_bins:
            mean[centre, int(r / g.bin_length_m)] *= 10.0 ** (ECHO_DB / 10.0)
        return Ping(t, 10.0 * np.log10(mean * rng.standard_exponential(mean.shape)))

    n = 0
    for n in range(40):
        av.step(ping(0.1 * n, None), nav(0.1 * n))
    first: float | None = None
    r = 45.0
    while r > 1.0 and first is None:
        n += 1
        d = av.step(ping(0.1 * n, r), nav(0.1 * n))
        if d.takeover and d.action != "straight":
            first = r
        r -= SPEED_MPS * 0.1
    check(first is not None and first > 10.0, f"{representation}: takeover before 10 m ({first})")
    quiet = Avoider(geometry, AvoiderConfig(representation=representation))  # type: ignore[arg-type]
    takeovers = sum(
        quiet.step(ping(0.1 * k, None), nav(0.1 * k)).takeover for k in range(quiet_pings)
    )
    check(
        takeovers <= 1,
        f"{representation}: {takeovers} takeovers in {quiet_pings} background pings",
    )
    return {
        "first_takeover_range_m": first,
        "background_pings": quiet_pings,
        "background_takeovers": int(takeovers),
    }


# ---------------------------------------------------------- the parts, from public pieces
class AvoiderParts:
    """The avoider's pipeline rebuilt from its public parts, to time each part alone.

    Built exactly as :class:`~fewbeam.Avoider` builds its own (same settings, same
    trajectory seed); it runs propagate → update → choose without the health screening,
    through the public, checked calls (``Propagator.propagate``,
    ``log_likelihood_ratio`` + ``PolarMap.add_beam_log_likelihood_ratio`` +
    ``BackgroundEstimator.update``, ``DecisionMaker.choose``). The benchmark times its
    parts; ``tests/core/test_step_fast_paths.py`` checks ``Avoider.step`` against it.

    Parameters
    ----------
    geometry
        The sonar.
    cfg
        The avoider's settings.
    share
        An avoider whose operator caches (propagators and decision maker) are shared,
        so that a warmed-up avoider's caches serve the parts too; ``None`` builds fresh
        ones.

    Examples
    --------
    >>> from fewbeam import AvoiderConfig, SonarGeometry
    >>> seq = StepSequence.make(SonarGeometry.paper_9beam(), 3, seed=0)
    >>> parts = AvoiderParts(seq.geometry, AvoiderConfig())
    >>> for nav, ping in zip(seq.navs, seq.pings()):
    ...     parts.propagate(nav)
    ...     parts.update(ping)
    >>> parts.decide(seq.navs[-1])
    False
    """

    def __init__(
        self, geometry: SonarGeometry, cfg: AvoiderConfig, share: Avoider | None = None
    ) -> None:
        self.cfg = cfg
        self.map = PolarMap(
            geometry, cfg.representation, prior=cfg.prior, p_min=cfg.p_min, p_max=cfg.p_max
        )
        # The operator caches of an avoider already warmed up are shared when given (its
        # propagators and decision maker hold no per-ping state but caches and hysteresis).
        if share is not None:
            self.props: tuple[Propagator, ...] = share.propagators
            self.decider: DecisionMaker = share.decision_maker
        else:
            self.props = tuple(Propagator(g.grid, cfg.motion) for g in self.map.grids)
            self.decider = DecisionMaker(
                tuple(g.grid for g in self.map.grids),
                cfg.decision,
                np.random.default_rng(cfg.decision.trajectory_seed),
            )
        self.background = BackgroundEstimator(
            geometry.n_beams,
            geometry.n_bins,
            cfg.background_time_constant_s,
            min_pings=cfg.background_min_pings,
            min_level_db=cfg.measurement.min_level_db,
            max_level_db=cfg.measurement.max_level_db,
        )
        self.attribution = CrossBeamAttribution.for_model(geometry, cfg.measurement)
        self.last_t: float | None = None

    def reset(self) -> None:
        """Forget the map, the background, the decision's hysteresis and the last time."""
        self.map.reset()
        self.background.reset()
        self.decider.reset()
        self.last_t = None

    def propagate(self, nav: NavState) -> None:
        """Propagate every grid over the time since the last call (none on the first)."""
        tau = 0.0 if self.last_t is None else nav.t_s - self.last_t
        self.last_t = nav.t_s
        if tau <= 0.0:
            return
        dist = motion_distribution_from_nav(nav, self.cfg.motion)
        for grid, prop in zip(self.map.grids, self.props, strict=True):
            grid.set_probability(prop.propagate(grid.probability(), dist, tau, self.cfg.prior))

    def update(self, ping: Ping) -> None:
        """Add the ping's evidence to the map (once the background is ready), then learn
        the background from it (bright samples excluded)."""
        exclude = None
        if self.background.ready:
            m = self.cfg.measurement
            bg = dilated_background_db(
                self.background.background_db, self.cfg.background_dilation_bins
            )
            res = log_likelihood_ratio(ping.level_db, bg, m)
            evidence = res.llr
            if self.attribution is not None:
                sat = res.saturated if m.saturation_db is not None else None
                evidence = self.attribution.evidence(
                    ping.level_db, bg, m, m.sensitivity_db, res.valid, sat, res.llr
                )
            self.map.add_beam_log_likelihood_ratio(evidence, res.valid)
            exclude = res.llr > 5.0
        self.background.update(ping.level_db, ping.t_s, exclude=exclude)

    def choose(self, nav: NavState) -> DecisionResult:
        """The decision on the map as it stands, toward :data:`WAYPOINT`."""
        probs = tuple(g.probability() for g in self.map.grids)
        speed = min(max(float(nav.speed_mps or 0.0), 0.0), self.cfg.decision.max_speed_mps)
        plan = None
        if self.cfg.decision.a0 == "helm_plan":
            # Without a track the helm's plan is the turn towards the waypoint.
            plan = HelmPlan(WAYPOINT.heading_rad, 0.0, math.inf, 0.0)
        return self.decider.choose(probs, speed, (WAYPOINT.heading_rad, 0.0), plan=plan)

    def decide(self, nav: NavState) -> bool:
        """Whether :meth:`choose` takes over."""
        return self.choose(nav).takeover


def _check_parts(parts: AvoiderParts, seq: StepSequence) -> dict[str, float]:
    """Each part against its oracle, on the sequence's state after a warm-up."""
    cfg = parts.cfg
    pings = seq.pings()
    n_warm = min(len(seq) - 2, cfg.background_min_pings + 10)
    for nav, ping in zip(seq.navs[:n_warm], pings, strict=False):
        parts.propagate(nav)
        parts.update(ping)
    nav = seq.navs[n_warm]
    ping = next(pings)
    # Propagation: from a smooth field (the lattice's interpolation error is documented
    # on smooth fields), every grid, against fresh exact per-sample operators; the surge
    # spread is wide enough not to be collapsed, so the lattice interpolation is exercised.
    spread = dataclasses.replace(nav, speed_std_mps=0.1, sway_std_mps=0.0, heave_std_mps=0.0)
    dist = motion_distribution_from_nav(spread, cfg.motion)
    tau = nav.t_s - seq.navs[n_warm - 1].t_s
    worst_prop = 0.0
    for grid, prop in zip(parts.map.grids, parts.props, strict=True):
        g = grid.grid
        r = g.range_centres_m
        smooth = 0.3 + 0.2 * np.sin(r / r.max() * 3.0)[None, None, :] * np.ones(g.shape)
        fast = prop.propagate(smooth, dist, tau, cfg.prior)
        slow = propagate_oracle(g, smooth, dist, tau, cfg.prior, cfg.motion.quadrature_points)
        worst_prop = max(worst_prop, float(np.abs(fast - slow).max()))
    check(worst_prop < 5e-3, f"propagation differs from the oracle by {worst_prop:.2e}")
    # Measurement update: the LLR and the clamped Bayes update, cell by cell.
    bg = parts.background.background_db
    res = log_likelihood_ratio(ping.level_db, bg, cfg.measurement)
    ref, used = llr_oracle(ping.level_db, bg, cfg.measurement)
    check(bool(used.any()), "no sample was comparable with the LLR oracle")
    worst_llr = float(np.abs(res.llr[used] - ref[used]).max())
    check(worst_llr < 1e-9, f"LLR differs from the oracle by {worst_llr:.2e}")
    worst_bayes = 0.0
    for grid in parts.map.grids:
        before = grid.log_odds.copy()
        expected = bayes_update_oracle(grid.grid, before, res.llr, res.valid, grid.log_odds_bounds)
        tmp = PolarMap(
            seq.geometry, cfg.representation, prior=cfg.prior, p_min=cfg.p_min, p_max=cfg.p_max
        )
        for t_grid, s_grid in zip(tmp.grids, parts.map.grids, strict=True):
            t_grid.set_log_odds(s_grid.log_odds)
        tmp.add_beam_log_likelihood_ratio(res.llr, res.valid)
        got = next(t for t in tmp.grids if t.grid.kind == grid.grid.kind).log_odds
        worst_bayes = max(worst_bayes, float(np.abs(got - expected).max()))
    check(worst_bayes < 1e-12, f"Bayes update differs from the oracle by {worst_bayes:.2e}")
    # Decision: collision probabilities per action against the loop over swept cells.
    probs = [g.probability() for g in parts.map.grids]
    for occ, p in zip(parts.map.grids, probs, strict=True):  # an obstacle ahead at 12 m
        p[occ.grid.n_az // 2, :, int(12.0 / seq.geometry.bin_length_m)] = 0.8
    speed = float(nav.speed_mps or SPEED_MPS)
    fast_p = parts.decider.collision_probabilities(probs, speed).mean(axis=1)
    slow_p = collision_oracle(parts.decider, probs, speed)
    worst_dec = float(np.abs(fast_p - slow_p).max())
    check(worst_dec < 1e-9, f"collision probabilities differ from the oracle by {worst_dec:.2e}")
    check(bool(slow_p.max() > 0.5), "an obstacle ahead at 12 m gives no collision risk")
    parts.reset()
    return {
        "propagation_max_abs_error": worst_prop,
        "llr_max_abs_error": worst_llr,
        "bayes_max_abs_error": worst_bayes,
        "collision_probability_max_abs_error": worst_dec,
    }


def _oracle_speedups(
    parts: AvoiderParts, seq: StepSequence, times: dict[str, float]
) -> dict[str, Any]:
    """Time the oracles on one ping against the fast parts' p50."""
    cfg = parts.cfg
    nav0, nav1 = seq.navs[0], seq.navs[1]
    dist = motion_distribution_from_nav(nav1, cfg.motion)
    tau = nav1.t_s - nav0.t_s
    ping = next(seq.pings())
    bg = np.full_like(ping.level_db, BACKGROUND_DB)

    def prop() -> None:
        for grid in parts.map.grids:
            propagate_oracle(grid.grid, grid.probability(), dist, tau, cfg.prior)

    def upd() -> None:
        llr, used = llr_oracle(ping.level_db, bg, cfg.measurement)
        for grid in parts.map.grids:
            bayes_update_oracle(grid.grid, grid.log_odds, llr, used, grid.log_odds_bounds)

    probs = [g.probability() for g in parts.map.grids]
    speed = float(nav1.speed_mps or SPEED_MPS)
    oracle_us = {
        "propagation": _timed(prop, 1)[1] * 1e6,
        "measurement_update": _timed(upd, 1)[1] * 1e6,
        "decision": _timed(lambda: collision_oracle(parts.decider, probs, speed), 1)[1] * 1e6,
    }
    return {
        name: {
            "oracle_us": oracle_us[name],
            "fast_p50_us": times[name],
            "speedup": oracle_us[name] / times[name] if times[name] > 0 else math.inf,
        }
        for name in oracle_us
    }


# ---------------------------------------------------------------- avoider: the timing
def _warm(av: Avoider, seq: StepSequence) -> None:
    """Fill the avoider's operator caches for every velocity the sequence visits.

    As a vehicle's first minutes at sea would: translation operators (and their stacks)
    for each ping's lattice corners, the decision's swept-cell operators for each speed.
    """
    props, decider, cfg = av.propagators, av.decision_maker, av.config
    for prev, nav in zip(seq.navs[:-1], seq.navs[1:], strict=True):
        dist = motion_distribution_from_nav(nav, cfg.motion)
        for prop in props:
            prop.warm(dist, nav.t_s - prev.t_s)
        decider.swept_operator(
            min(max(float(nav.speed_mps or 0.0), 0.0), decider.config.max_speed_mps)
        )


def bench_avoider(
    geometry: SonarGeometry,
    representation: str,
    n_pings: int,
    *,
    seed: int = 7,
    with_checks: bool = True,
    with_oracles: bool = False,
    progress: Progress | None = None,
    walk: float = 1.0,
    sway: bool = True,
    cache_miss: bool = False,
) -> dict[str, Any]:
    """Time ``Avoider.step`` and its parts over ``n_pings`` pings after a warm-up.

    The warm-up runs the whole sequence once (it fills the translation, rotation and
    decision operator caches for every velocity the sequence visits, as a vehicle's
    first minutes at sea do), then the avoider is reset (caches kept), the first
    ``background_min_pings + 10`` pings are run untimed (the background estimator warms
    up) and the next ``n_pings`` are timed one by one with ``time.perf_counter``; the
    process time of the whole timed loop is reported too (it excludes time the process
    waited for the CPU on a loaded machine). With ``cache_miss``, also what a ping pays
    on a cache miss (:func:`_cache_miss_ms`).
    """
    cfg = AvoiderConfig(representation=representation)  # type: ignore[arg-type]
    n_lead = cfg.background_min_pings + 10
    seq = StepSequence.make(geometry, n_pings + n_lead, seed, walk, sway)
    out: dict[str, Any] = {
        "geometry": f"{geometry.n_beams} beams x {geometry.n_bins} bins",
        "representation": representation,
    }
    av = Avoider(geometry, cfg)
    out["n_cells"] = int(sum(g.grid.n_cells for g in av.map.grids))
    if with_checks:
        out["checks"] = _check_parts(AvoiderParts(geometry, cfg), seq)
    if progress:
        progress(f"avoider {representation} {out['geometry']}: warm-up")
    _warm(av, seq)
    # Pings are drawn before timing, kept in memory when that is small (< 40 MB).
    small = len(seq) * geometry.n_beams * geometry.n_bins <= 5_000_000
    pings = list(seq.pings()) if small else None
    out["step_us"], out["takeover_fraction"] = _time_steps(av, seq, pings, n_lead)
    # The parts, on the avoider's pieces (its caches are warm: no second warm-up pass).
    if progress:
        progress(f"avoider {representation} {out['geometry']}: parts")
    parts = AvoiderParts(geometry, cfg, share=av)
    out["parts_us"] = _time_parts(parts, seq, pings, n_lead)
    out["cache"] = [p.cache_info() for p in parts.props]
    if cache_miss:
        out["cache_miss_ms"] = _cache_miss_ms(parts, seq)
    if with_oracles:
        fast = {k: out["parts_us"][k]["p50"] for k in ("propagation", "measurement_update")}
        fast["decision"] = out["parts_us"]["decision"]["p50"]
        out["oracle_speedup"] = _oracle_speedups(parts, seq, fast)
    return out


def _cache_miss_ms(parts: AvoiderParts, seq: StepSequence, repeats: int = 3) -> dict[str, float]:
    """The operators a ping builds on a cache miss, built afresh (ms, min of ``repeats``).

    ``translation_operators``: one lattice displacement's operator for every grid of the
    map (what a new velocity costs per lattice corner); ``swept_cell_operator``: the
    decision's operator at a new speed, on a fresh :class:`~fewbeam.decision.DecisionMaker`.
    Checked first: each fresh operator equals the cached one the timed pings used.
    """
    cfg = parts.cfg
    nav = seq.navs[-1]
    tau = nav.t_s - seq.navs[-2].t_s
    velocity = np.array([nav.speed_mps or 0.0, nav.sway_mps or 0.0, nav.heave_mps or 0.0])
    q = cfg.motion.quadrature_points
    t_translation = 0.0
    for prop in parts.props:
        key = prop.lattice_key(velocity * tau)
        d = np.asarray(key, dtype=np.float64) * cfg.motion.displacement_step_m
        rays = ray_directions(prop.grid, q)
        fresh, t = _timed(functools.partial(translation_operator, prop.grid, d, q, rays), repeats)
        worst = float(abs(fresh.matrix - prop.translation_operator(key).matrix).max())
        check(worst < 1e-12, f"a fresh translation operator differs from the cached by {worst:.2e}")
        t_translation += t
    speed = min(max(float(nav.speed_mps or 0.0), 0.0), cfg.decision.max_speed_mps)
    grids = tuple(g.grid for g in parts.map.grids)
    t_swept = math.inf
    for _ in range(repeats):  # a new maker each time: its cache is empty
        rng = np.random.default_rng(cfg.decision.trajectory_seed)
        maker = DecisionMaker(grids, cfg.decision, rng)
        swept, t = _timed(functools.partial(maker.swept_operator, speed), 1)
        t_swept = min(t_swept, t)
    changed = (swept != parts.decider.swept_operator(speed)).nnz
    check(changed == 0, f"a fresh swept-cell operator differs from the cached in {changed} cells")
    return {"translation_operators": t_translation * 1e3, "swept_cell_operator": t_swept * 1e3}


def _timed(build: Callable[[], Any], repeats: int) -> tuple[Any, float]:
    """``build()``'s last result and its least wall time over ``repeats`` calls (s)."""
    best = math.inf
    result = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = build()
        best = min(best, time.perf_counter() - t0)
    return result, best


def _replay(seq: StepSequence, pings: list[Ping] | None) -> Iterator[Ping]:
    """The sequence's pings: those drawn before timing, else drawn afresh (the same)."""
    return iter(pings) if pings is not None else seq.pings()


def _time_steps(
    av: Avoider, seq: StepSequence, pings: list[Ping] | None, n_lead: int
) -> tuple[dict[str, float], float]:
    """``Avoider.step`` timed ping by ping after ``n_lead`` untimed pings.

    Returns the step's figures (µs; with the CPU-time mean, the best mean of 10
    consecutive steps and the real-time margin) and the fraction of timed pings that
    took over.
    """
    n_pings = len(seq) - n_lead
    times = np.empty(n_pings)
    cpu = 0.0
    takeovers = 0
    it = _replay(seq, pings)
    for i, nav in enumerate(seq.navs):
        ping = next(it)
        if i < n_lead:
            av.step(ping, nav, WAYPOINT)
            continue
        c0 = time.process_time()
        t0 = time.perf_counter()
        d = av.step(ping, nav, WAYPOINT)
        times[i - n_lead] = time.perf_counter() - t0
        cpu += time.process_time() - c0
        takeovers += d.takeover
    step = stats_us(times)
    # CPU time of the timed steps (excludes time spent waiting for a core on a busy machine).
    step["process_time_mean"] = cpu / n_pings * 1e6
    # Means of 10 consecutive steps; their minimum is robust to other processes' bursts.
    chunks = (
        times[: n_pings - n_pings % 10].reshape(-1, 10).mean(axis=1) if n_pings >= 10 else times
    )
    step["min_chunk_mean"] = float(chunks.min() * 1e6)
    step["realtime_margin"] = seq.geometry.ping_interval_s / (step["p99"] * 1e-6)
    return step, takeovers / n_pings


def _time_parts(
    parts: AvoiderParts, seq: StepSequence, pings: list[Ping] | None, n_lead: int
) -> dict[str, dict[str, float]]:
    """Propagation, measurement update and decision timed one by one, after ``n_lead``."""
    n_pings = len(seq) - n_lead
    t_prop, t_upd, t_dec = (np.empty(n_pings) for _ in range(3))
    it = _replay(seq, pings)
    for i, nav in enumerate(seq.navs):
        ping = next(it)
        t0 = time.perf_counter()
        parts.propagate(nav)
        t1 = time.perf_counter()
        parts.update(ping)
        t2 = time.perf_counter()
        parts.decide(nav)
        t3 = time.perf_counter()
        if i >= n_lead:
            k = i - n_lead
            t_prop[k], t_upd[k], t_dec[k] = t1 - t0, t2 - t1, t3 - t2
    return {
        "propagation": stats_us(t_prop),
        "measurement_update": stats_us(t_upd),
        "decision": stats_us(t_dec),
        "propagate_plus_update": stats_us(t_prop + t_upd),
    }

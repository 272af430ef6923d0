"""Hypothesis fuzzing of :meth:`fewbeam.Avoider.step` (issue 8).

Each example is a short sequence of steps on one avoider (reset first; avoiders are
reused across examples so that their operator caches stay warm): arbitrary pings (the
right shape with NaN, ±inf, huge or out-of-range samples; the wrong shape; objects that
are not pings at all), arbitrary times (repeats, steps back, clock jumps of any size),
arbitrary navigation (fields missing or extreme; objects that are not a ``NavState``) and
arbitrary waypoints. Invariants: no exception escapes, the outputs are finite, the
probabilities stay in [0, 1], and the health names what was wrong.

``FEWBEAM_FUZZ_EXAMPLES`` (default 2000) sets the number of examples of the main test; the
paper-geometry test runs a tenth of it. Plausible navigation and time steps come from small
sets: the motion operators are built per distinct displacement, and continuous values would
make each step rebuild them (see ``docs/robustness.md``); implausible values, which the
avoider replaces with its wide defaults, and times that do not propagate (repeats, steps
back, jumps beyond ``gap_reset_s``) are drawn from the whole float range.
"""

from __future__ import annotations

import math
import os
from collections import Counter
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from robustness_checks import check

from fewbeam import Avoider, AvoiderConfig, NavState, Ping, SonarGeometry, Waypoint
from fewbeam.avoider import HealthFlag
from fewbeam.measurement import MeasurementModel

N_EXAMPLES = int(os.environ.get("FEWBEAM_FUZZ_EXAMPLES", "2000"))
SMALL = SonarGeometry.cross(3, n_bins=40)
PAPER = SonarGeometry.paper_9beam()
CONFIGS = {
    "stock": AvoiderConfig(),
    "default": AvoiderConfig(background_min_pings=3),
    "model": AvoiderConfig(background="model", background_min_pings=3),
    "noise+sat": AvoiderConfig(
        boat_noise_rejection=True,
        background_min_pings=3,
        dead_beam_pings=3,
        measurement=MeasurementModel(saturation_db=90.0),
    ),
    "3d": AvoiderConfig(representation="3d", background_min_pings=3),
}
AVOIDERS = {("small", k): Avoider(SMALL, c) for k, c in CONFIGS.items()} | {
    ("paper", "default"): Avoider(PAPER, AvoiderConfig(background_min_pings=3))
}

NAV_FAULTS = HealthFlag.NAV_MISSING | HealthFlag.NAV_STALE | HealthFlag.NAV_IMPLAUSIBLE
LIMITS = {
    "speed_mps": 4.0,
    "sway_mps": 4.0,
    "heave_mps": 4.0,
    "yaw_rate_rps": 1.0,
    "pitch_rate_rps": 1.0,
    "speed_std_mps": 4.0,
    "sway_std_mps": 4.0,
    "heave_std_mps": 4.0,
    "yaw_rate_std_rps": 1.0,
    "pitch_rate_std_rps": 1.0,
}
PLAUSIBLE = {
    "speed_mps": [0.0, 0.5, 1.5, 2.0, -0.2],
    "sway_mps": [0.0, 0.1],
    "heave_mps": [0.0, -0.1],
    "yaw_rate_rps": [0.0, 0.1, -0.2],
    "pitch_rate_rps": [0.0, 0.05],
    "speed_std_mps": [0.0, 0.05],
    "sway_std_mps": [0.05],
    "heave_std_mps": [0.05],
    "yaw_rate_std_rps": [0.0, 0.02],
    "pitch_rate_std_rps": [0.02],
}
FREE = ("heading_rad", "pitch_rad", "depth_m", "altitude_m")
HUGE = st.floats(-1e300, 1e300, allow_nan=False)
ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True)

T0 = st.one_of(st.just(0.0), st.floats(-1e300, 1e300, allow_nan=False))
SPECIAL = [math.nan, math.inf, -math.inf, 0.0, 95.0, 1e6, -1e6, 300.5, -150.5]

TALLY: Counter[str] = Counter()


@pytest.fixture(scope="module", autouse=True)
def tally() -> Iterator[Counter[str]]:
    """Counts of examples, steps and health flags, printed at the end of the module."""
    yield TALLY
    flags = ", ".join(f"{k[5:]}={v}" for k, v in sorted(TALLY.items()) if k.startswith("flag:"))
    print(
        f"\nfuzz avoider: {TALLY['examples']} examples, {TALLY['steps']} steps, "
        f"{TALLY['exceptions']} exceptions; flags: {flags}"
    )


# ---------------------------------------------------------------- strategies
# Strategies are built once: building them inside every draw costs more than the steps.
JUNK = st.one_of(
    st.none(),
    st.text(max_size=4),
    st.integers(),
    ANY_FLOAT,
    st.booleans(),
    st.lists(ANY_FLOAT, max_size=4),
    st.dictionaries(st.text(max_size=3), ANY_FLOAT, max_size=2),
    hnp.arrays(
        st.sampled_from(["f8", "f4", "i8", "u1", "c16", "U3", "?", "O"]),
        hnp.array_shapes(min_dims=0, max_dims=3, max_side=6),
    ),
    st.just(np.zeros((5, 40))),  # a bare array of the right shape: no time
)
SEED = st.integers(0, 2**32 - 1)
N_FAULTS = st.integers(0, 4)
ONE_IN_10 = st.integers(0, 9)
ONE_IN_20 = st.integers(0, 19)
FAULT_VALUE = st.one_of(ANY_FLOAT, st.sampled_from(SPECIAL))
NAV_DT = st.one_of(st.sampled_from([0.0, 0.0, -0.05, -0.3, -2.0, 0.3, 10.0]), HUGE)
FIELD_KIND = st.sampled_from(["none", "plausible", "extreme"])
SIGN = st.sampled_from([1.0, -1.0])
EXTREME = {name: st.floats(limit * 1.01, 1e300) for name, limit in LIMITS.items()}
PLAUSIBLE_ST = {name: st.sampled_from(v) for name, v in PLAUSIBLE.items()}
STEP_KIND = st.sampled_from(["good"] * 6 + ["shape", "junk"])
NAV_KIND = st.sampled_from(["nav"] * 5 + ["none", "junk"])
WAYPOINT = st.one_of(
    st.none(),
    st.builds(Waypoint, ANY_FLOAT, ANY_FLOAT),
    st.builds(Waypoint, st.one_of(st.none(), st.text(max_size=2))),
    JUNK,
)
NOT_PROPAGATING = st.one_of(
    st.sampled_from([0.0, -0.1, -1.0, -2.5]), st.floats(2.01, 1e300), st.floats(-1e300, -2.01)
)
TIME_STEP = {
    False: st.one_of(st.sampled_from([0.1] * 6 + [0.05, 0.2, 0.5, 1.5]), NOT_PROPAGATING),
    True: st.one_of(st.just(0.1), NOT_PROPAGATING),
}


def _per_geometry(g: SonarGeometry) -> dict[str, st.SearchStrategy[Any]]:
    return {
        "beam": st.integers(0, g.n_beams - 1),
        "bin": st.integers(0, g.n_bins - 1),
        "length": st.sampled_from([1, 3, g.n_bins]),
        "shape": hnp.array_shapes(min_dims=2, max_dims=2, max_side=50).filter(
            lambda s: s != (g.n_beams, g.n_bins)
        ),
        "background": st.one_of(
            st.just(np.full((g.n_beams, g.n_bins), 60.0)),
            hnp.arrays("f8", (g.n_beams, g.n_bins), elements=ANY_FLOAT),
            JUNK,
        ),
    }


GEOMETRY_ST = {id(g): _per_geometry(g) for g in (SMALL, PAPER)}


def make_levels(g: SonarGeometry, seed: int, faults: list[tuple[int, int, int, float]],
                whole: float | None) -> np.ndarray:  # fmt: skip
    """Background levels with faults: bins, runs or whole beams set to arbitrary values."""
    rng = np.random.default_rng(seed)
    lv = 60.0 + 10.0 * np.log10(rng.standard_exponential((g.n_beams, g.n_bins)))
    for beam, start, length, value in faults:
        lv[beam, start : start + length] = value
    if whole is not None:
        lv[:] = whole  # one value everywhere
    return lv


def _nav_fields(paper: bool) -> st.SearchStrategy[dict[str, Any]]:
    fields: dict[str, st.SearchStrategy[Any]] = {}
    for name in LIMITS:
        extreme = EXTREME[name] if "_std_" in name else st.builds(
            lambda v, sign: v * sign, EXTREME[name], SIGN
        )  # fmt: skip
        if paper:
            plausible = st.just(1.5) if name == "speed_mps" else st.none()
        else:
            plausible = PLAUSIBLE_ST[name]
        fields[name] = st.one_of(st.none(), plausible, extreme)
    for name in FREE:
        fields[name] = st.one_of(st.none(), HUGE)
    return st.fixed_dictionaries(fields)


@st.composite
def _step(draw: st.DrawFn, g: SonarGeometry, paper: bool) -> dict[str, Any]:
    """One step's raw draws; times are resolved against the running clock in the test."""
    gs = GEOMETRY_ST[id(g)]
    kind = draw(STEP_KIND)
    out: dict[str, Any] = {"kind": kind}
    if draw(ONE_IN_10) == 0:
        out["time"] = ("abs", draw(HUGE))
    else:
        out["time"] = ("rel", draw(TIME_STEP[paper]))
    if kind == "good":
        faults = draw(
            st.lists(st.tuples(gs["beam"], gs["bin"], gs["length"], FAULT_VALUE), max_size=4)
        )
        whole = draw(FAULT_VALUE) if draw(ONE_IN_20) == 0 else None
        out["levels"] = (draw(SEED), faults, whole)
    elif kind == "shape":
        out["shape"] = (draw(gs["shape"]), draw(ANY_FLOAT))
    else:
        out["junk"] = draw(JUNK)
    nav_kind = draw(NAV_KIND)
    out["nav"] = (
        (nav_kind, draw(NAV_DT), draw(NAV_FIELDS[paper]))
        if nav_kind == "nav"
        else (nav_kind, None, draw(JUNK) if nav_kind == "junk" else None)
    )
    out["waypoint"] = draw(WAYPOINT)
    out["background"] = draw(gs["background"])
    return out


NAV_FIELDS = {paper: _nav_fields(paper) for paper in (False, True)}
SEQUENCE = {
    paper: st.lists(_step(PAPER if paper else SMALL, paper), min_size=1, max_size=6 if paper else 8)
    for paper in (False, True)
}


# ------------------------------------------------------------------- model
def expected_nav_flag(nav: object, t_eval: float) -> HealthFlag:
    if not isinstance(nav, NavState):
        return HealthFlag.NAV_MISSING
    if nav.t_s - t_eval > 0.5:
        return HealthFlag.NAV_IMPLAUSIBLE
    if t_eval - nav.t_s > 0.5:
        return HealthFlag.NAV_STALE
    if nav.speed_mps is not None and not -0.5 <= nav.speed_mps <= 4.0:
        return HealthFlag.NAV_IMPLAUSIBLE
    for name, limit in LIMITS.items():
        v = getattr(nav, name)
        if v is not None and abs(v) > limit:
            return HealthFlag.NAV_IMPLAUSIBLE
    return HealthFlag.OK


def waypoint_usable(wp: object, nav: object) -> bool:
    return (
        isinstance(wp, Waypoint)
        and isinstance(nav, NavState)
        and nav.heading_rad is not None
        and all(
            isinstance(v, float | int) and not isinstance(v, bool) and math.isfinite(v)
            for v in (wp.heading_rad, wp.pitch_rad)
        )
    )


def run_sequence(key: tuple[str, str], t_gen: float, steps: list[dict[str, Any]]) -> None:
    av = AVOIDERS[key]
    av.reset()
    g = av.geometry
    model_bg = av.config.background == "model"
    last_t: float | None = None
    TALLY["examples"] += 1
    for spec in steps:
        kind = spec["kind"]
        if kind != "junk":
            how, value = spec["time"]
            nxt = value if how == "abs" else t_gen + value
            t_gen = nxt if math.isfinite(nxt) else t_gen
        if kind == "good":
            ping: object = Ping(t_gen, make_levels(g, *spec["levels"]))
        elif kind == "shape":
            shape, value = spec["shape"]
            ping = Ping(t_gen, np.full(shape, value))
        else:
            ping = spec["junk"]
        # Time: accepted, rejected, or a clock jump back (reset, then accepted).
        flags_expected = HealthFlag.OK
        accepted = False
        if isinstance(ping, Ping):
            t = ping.t_s
            if last_t is not None and last_t - t > 2.0:
                flags_expected |= HealthFlag.TIME_BACKWARDS
                last_t = None
            if last_t is not None and t == last_t:
                flags_expected |= HealthFlag.PING_DUPLICATE
            elif last_t is not None and t < last_t:
                flags_expected |= HealthFlag.TIME_BACKWARDS
            else:
                accepted = True
        if kind != "good":
            flags_expected |= HealthFlag.PING_MALFORMED
        t_eval = ping.t_s if accepted else (0.0 if last_t is None else last_t)  # type: ignore[attr-defined]
        nav_kind, nav_dt, payload = spec["nav"]
        if nav_kind == "nav":
            t_nav = t_eval + nav_dt if math.isfinite(t_eval + nav_dt) else t_eval
            nav: object = NavState(t_s=t_nav, **payload)
        else:
            nav = payload
        wp: object = spec["waypoint"]
        bg: object = spec["background"] if model_bg else None
        try:
            d = av.step(ping, nav, wp, background_db=bg)  # type: ignore[arg-type]
        except Exception:
            TALLY["exceptions"] += 1
            raise
        TALLY["steps"] += 1
        for f in HealthFlag:
            if f and f in d.health.flags:
                TALLY[f"flag:{f.name}"] += 1
        check(av, d)
        flags = d.health.flags
        assert flags_expected & flags == flags_expected, (flags_expected, flags)
        if accepted:
            assert d.t_s == ping.t_s  # type: ignore[attr-defined]
            last_t = ping.t_s  # type: ignore[attr-defined]
            if kind == "good":
                lv = ping.level_db  # type: ignore[attr-defined]
                assert (HealthFlag.LEVELS_MISSING in flags) == bool(np.isnan(lv).any())
                with np.errstate(invalid="ignore"):
                    bad = ~np.isnan(lv) & ~((lv >= -150.0) & (lv <= 300.0))
                assert (HealthFlag.LEVELS_INVALID in flags) == bool(bad.any())
        else:
            assert d.t_s == (0.0 if last_t is None else last_t)
        nav_flag = expected_nav_flag(nav, t_eval)
        assert flags & NAV_FAULTS == nav_flag, (nav_flag, flags)
        if wp is not None:
            assert (HealthFlag.WAYPOINT_UNUSABLE in flags) != waypoint_usable(wp, nav)
        else:
            assert HealthFlag.WAYPOINT_UNUSABLE not in flags


FUZZ = settings(
    max_examples=N_EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@FUZZ
@given(
    config=st.sampled_from(["default"] * 3 + ["stock", "model", "noise+sat", "3d"]),
    t0=T0,
    steps=SEQUENCE[False],
)
def test_fuzz_step_small_geometry(config: str, t0: float, steps: list[dict[str, Any]]) -> None:
    run_sequence(("small", config), t0, steps)


@settings(FUZZ, max_examples=max(N_EXAMPLES // 10, 1))
@given(t0=T0, steps=SEQUENCE[True])
def test_fuzz_step_paper_geometry(t0: float, steps: list[dict[str, Any]]) -> None:
    run_sequence(("paper", "default"), t0, steps)

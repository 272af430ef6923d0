"""Cross-beam attribution: an echo's leakage into overlapping beams explained away.

Wide beams overlap: a 20° beam 15° off axis passes an echo from dead ahead at about
-12 dB two-way, and sidelobes pass a bright echo from far across the fan. Read beam by
beam (the paper's model) that leakage is evidence for every sector at the target's range.
This module reads the levels of all beams in a range bin together, through the beams'
known two-way patterns, as amplitude-comparison (monopulse) direction finding does.

The model is the simulator's (``docs/simulator.md``, cross-beam fading): one scatterer in
direction ``d`` has one complex amplitude per bin, shared by every beam, and beam ``b``
receives its power ``P`` through its two-way intensity pattern ``G_b(d)``, on top of a
background of mean intensity ``B_b``. If the scatterer lies in sector ``s`` (the footprint
of beam ``s``), beam ``s`` measures its power as ``P G_s(d) ≈ I_s - B_s`` and beam ``j``
receives the leakage ``P G_j(d) = (I_s - B_s) G_j(d) / G_s(d)``. Where in the sector the
scatterer lies is unknown, so the leakage is bounded by the sector's envelope::

    R_js = max_{d ∈ footprint(s)} G_j(d) / G_s(d)        (computed on a fine grid)
    ρ_js = min(R_js, ρ_max)
    L_j  = Σ_{s ∈ S} ρ_js (I_s - B_s)⁺                    (leakage bound into beam j)

``ρ_max`` (default -6 dB) keeps the sectors on both sides of an edge: a scatterer on the
edge between two sectors is seen equally by both beams (and ``R`` exceeds 1 where a
sector's corner lies nearer a neighbour's axis than its own), so a neighbour within 6 dB
of the source is taken to see the scatterer near their common edge and keeps its own
evidence; a map cell cannot say "on the edge" otherwise.

``S``, the set of sources, is built greedily in a bright bin: beams in decreasing order of
excess ``I - B``; a beam whose excess exceeds the leakage ``L`` the sources found so far
put into it is a source itself (a second scatterer at the same range, say two pilings).
Every other beam's sample is scored against hypotheses that both contain the leakage::

    H0: mean B_j + L_j,      H1: mean r B_j + L_j      (r = 10^(Δ/10))

i.e. the per-beam likelihood with the background raised to ``B_j + L_j`` and the
sensitivity lowered to ``10 log10((r B_j + L_j) / (B_j + L_j))``, capped at
``−KL(H0 ‖ H1)`` (``ln r − 1 + 1/r`` for the exponential family, ``Δ² / 2σ²`` for the
log-normal): the evidence a background sample carries on average. A beam whose level the
sources explain (every beam that is not a source) is thus scored as a background sample
of its own sector: one scatterer explains the bin, as a monopulse processor assigns the
echo to one direction. (Without the cap a sample far below its leakage says nothing
either way, and the motion model's spreading of a bright 20° sector's occupancy across the
edge, a few tenths of a percent of a cell per ping, would fill the neighbour unopposed.)
An echo brighter than any leakage is a source and keeps its per-beam evidence. The joint
reading never gives more evidence of an obstacle than the per-beam one (where it is positive, the
per-beam log-likelihood ratio is at least as large: both are linear in ``I_j``, the joint
one with the smaller slope and the larger zero crossing). The attribution only reads a bin
whose strongest beam is ``min_excess_db`` above its background, where a leakage 12 dB
down would matter; elsewhere the two models agree.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from fewbeam.errors import ConfigError
from fewbeam.measurement._likelihood import _LN10_OVER_10, llr_values
from fewbeam.measurement._model import MeasurementModel
from fewbeam.sonar import BeamPatterns, SonarGeometry

__all__ = ["CrossBeamAttribution", "leakage_envelope"]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


def leakage_envelope(geometry: SonarGeometry, samples: int = 41) -> FloatArray:
    """``R[j, s] = max over beam s's footprint of G_j(d) / G_s(d)``, ``(n_beams, n_beams)``.

    The footprint of beam ``s`` is the map sector it observes (``geometry.beam_sectors``:
    its azimuth sector × its elevation sector), sampled ``samples × samples``; ``G`` is the
    two-way intensity pattern of :class:`~fewbeam.sonar.BeamPatterns`. The diagonal is 1.

    Examples
    --------
    >>> g = SonarGeometry.paper_9beam()
    >>> r = leakage_envelope(g)
    >>> i, c = g.beam_index("H+1"), g.beam_index("C")
    >>> round(float(r[c, i]), 3)   # at H+1's inner edge both beams see a target equally
    1.0
    >>> round(10 * math.log10(r[i, c]), 1)   # C's corners are nearer H+1's axis than C's
    4.2
    """
    patterns = BeamPatterns.from_geometry(geometry)
    frac = np.linspace(-0.5, 0.5, samples)
    n = geometry.n_beams
    out = np.empty((n, n))
    az_edges, el_edges = geometry.azimuth_edges_rad, geometry.elevation_edges_rad
    for s in range(n):
        j, k = geometry.beam_sectors[s]
        az = 0.5 * (az_edges[j] + az_edges[j + 1]) + frac * (az_edges[j + 1] - az_edges[j])
        el = 0.5 * (el_edges[k] + el_edges[k + 1]) + frac * (el_edges[k + 1] - el_edges[k])
        aa, ee = np.meshgrid(az, el, indexing="ij")
        ce = np.cos(ee)
        d = np.stack([ce * np.cos(aa), ce * np.sin(aa), -np.sin(ee)], axis=-1).reshape(-1, 3)
        gain = patterns.two_way(d)  # (n_beams, m)
        out[:, s] = (gain / np.maximum(gain[s], 1e-300)).max(axis=1)
    np.fill_diagonal(out, 1.0)
    out.flags.writeable = False
    return out


class CrossBeamAttribution:
    """Scores every beam's sample with the leakage of the bin's brighter beams explained.

    Parameters
    ----------
    geometry
        The sonar; its beam patterns are the simulator's.
    min_excess_db
        A bin is read jointly when its strongest valid beam is at least this far above
        its background (dB, >= 0).
    max_leakage_db
        ``ρ_max`` (dB, <= 0): the largest share of a source's excess a neighbour may be
        explained by.

    Raises
    ------
    ConfigError
        ``min_excess_db`` negative or not finite, ``max_leakage_db`` positive.

    Examples
    --------
    >>> g = SonarGeometry.paper_9beam()
    >>> att = CrossBeamAttribution(g)
    >>> m = MeasurementModel(sensitivity_db=7.0)
    >>> bg = np.full((9, 1), 60.0)
    >>> # A bright echo dead ahead: C 40 dB above the background, the others its leakage.
    >>> d = np.array([[1.0, 0.0, 0.0]])
    >>> gain_db = 10 * np.log10(BeamPatterns.from_geometry(g).two_way(d)[:, 0])
    >>> level = 60.0 + 10 * np.log10(1 + 10 ** ((40 + gain_db[:, None]) / 10))
    >>> per_beam = llr_values(level, bg, m, 7.0, None, None)
    >>> len(np.flatnonzero(per_beam[:, 0] > 1))   # main lobes and sidelobes: every beam
    9
    >>> joint = att.evidence(level, bg, m, 7.0, None, None, per_beam)
    >>> [g.beam_names[b] for b in np.flatnonzero(joint[:, 0] > 1)]
    ['C']
    """

    def __init__(
        self, geometry: SonarGeometry, *, min_excess_db: float = 10.0, max_leakage_db: float = -6.0
    ) -> None:
        if not math.isfinite(min_excess_db) or min_excess_db < 0.0:
            raise ConfigError(
                f"must be a finite number >= 0 dB, got {min_excess_db!r}",
                key="attribution_min_excess_db",
            )
        if not math.isfinite(max_leakage_db) or max_leakage_db > 0.0:
            raise ConfigError(
                f"must be a finite number <= 0 dB, got {max_leakage_db!r}", key="max_leakage_db"
            )
        self._min_excess_db = float(min_excess_db)
        envelope = np.minimum(leakage_envelope(geometry), 10.0 ** (max_leakage_db / 10.0))
        envelope.flags.writeable = False
        self._envelope: FloatArray = envelope

    @classmethod
    def for_model(
        cls, geometry: SonarGeometry, model: MeasurementModel
    ) -> CrossBeamAttribution | None:
        """The attribution a measurement model asks for, or ``None`` (per-beam model, or a
        sonar of one beam)."""
        if model.attribution != "joint" or geometry.n_beams < 2:
            return None
        return cls(geometry, min_excess_db=model.attribution_min_excess_db)

    @property
    def envelope(self) -> FloatArray:
        """``ρ = min(R, ρ_max)``, the leakage shares in use (``R``: :func:`leakage_envelope`)."""
        return self._envelope

    def evidence(
        self,
        level_db: FloatArray,
        background_db: FloatArray,
        model: MeasurementModel,
        sensitivity_db: float | FloatArray,
        valid: BoolArray | None,
        saturated: BoolArray | None,
        per_beam: FloatArray,
    ) -> FloatArray:
        """Log-likelihood ratios with cross-beam leakage explained (``per_beam`` elsewhere).

        Parameters
        ----------
        level_db, background_db
            Levels and their background, ``(n_beams, n_bins)`` (dB, one reference).
        model, sensitivity_db
            The measurement model and the sensitivity in use (scalar or ``(n_beams, 1)``).
        valid, saturated
            Masks as for :func:`~fewbeam.measurement._likelihood.llr_values`.
        per_beam
            The per-beam model's log-likelihood ratios of the same samples.

        Returns
        -------
        numpy.ndarray
            A new array; the samples of bright bins that other beams' leakage reaches are
            scored against the raised hypotheses (module notes), the rest are ``per_beam``.
        """
        n_beams = level_db.shape[0]
        if n_beams < 2:
            return per_beam.copy()
        with np.errstate(invalid="ignore"):
            excess_db = level_db - background_db
        ok = np.isfinite(excess_db) if valid is None else valid & np.isfinite(excess_db)
        masked = np.where(ok, excess_db, -np.inf)
        active = np.flatnonzero(masked.max(axis=0) >= self._min_excess_db)
        out = per_beam.copy()
        if active.size == 0:
            return out
        ok_a = ok[:, active]
        # Linear powers relative to each bin's largest level or background, so that no
        # level the model admits (nor a model background) overflows; the hypotheses below
        # only use ratios.
        lv_a = np.where(ok_a, level_db[:, active], -np.inf)
        bg_a = np.where(ok_a, background_db[:, active], -np.inf)
        ref = np.maximum(lv_a.max(axis=0), bg_a.max(axis=0))
        with np.errstate(under="ignore"):
            bg_lin = np.exp(_LN10_OVER_10 * (bg_a - ref))
            power = np.exp(_LN10_OVER_10 * (lv_a - ref))
        excess = np.maximum(power - bg_lin, 0.0) * ok_a  # (n_beams, n_act)
        # Greedy sources: brightest excess first (relative to the background). An invalid
        # sample has no excess and never becomes a source.
        order = np.argsort(-np.where(ok_a, excess_db[:, active], -np.inf), axis=0, kind="stable")
        cols = np.arange(active.size)
        leak = np.zeros_like(excess)
        source = np.zeros(excess.shape, dtype=bool)
        envelope = self._envelope
        for b in order:  # the beam of each rank, one per bin
            e_b = excess[b, cols]
            new = e_b > leak[b, cols]
            if not new.any():
                continue
            source[b, cols] = new
            leak += envelope[:, b] * np.where(new, e_b, 0.0)
        leak[source] = 0.0
        if not (~source & ok_a & (leak > 0.0)).any():
            return out
        # Per-beam hypotheses with the leakage in both: background B + L, and the
        # sensitivity 10 log10((r B + L) / (B + L)).
        sens = np.broadcast_to(np.asarray(sensitivity_db, dtype=np.float64), level_db.shape)
        r = np.exp(_LN10_OVER_10 * sens[:, active])
        raised_bg = bg_lin + leak
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            mu0 = np.log(raised_bg) / _LN10_OVER_10 + ref
            delta = np.log((r * bg_lin + leak) / raised_bg) / _LN10_OVER_10
        # A background that underflowed relative to its bin's level (a sample hundreds of
        # dB above it) keeps the per-beam evidence.
        usable = ok_a & np.isfinite(mu0) & np.isfinite(delta)
        sat = None if saturated is None else saturated[:, active]
        mu0 = np.where(usable, mu0, 0.0)
        delta = np.where(usable, delta, 0.0)
        scored = llr_values(level_db[:, active], mu0, model, delta, usable, sat)
        # An explained sample is a background sample of its sector: at most the evidence a
        # background sample carries on average, -KL(H0 || H1) (Occam: one scatterer
        # explains the bin, as a monopulse processor assigns the echo to one direction).
        if model.family == "exponential":
            kl = np.log(r) - 1.0 + 1.0 / r
        else:
            kl = 0.5 * (sens[:, active] / model.lognormal_sigma_db) ** 2
        scored = np.minimum(scored, -kl)
        out[:, active] = np.where(source | ~usable, out[:, active], scored)
        return out

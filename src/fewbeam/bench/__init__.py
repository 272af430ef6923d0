"""``fewbeam bench``: will the avoider keep up on this computer? Real-time figures and growth.

:func:`run_benchmarks` runs, with fixed seeds and warm-up, and returns a
:class:`BenchReport` (printable as a table, :func:`format_table`; saved as JSON):

- ``avoider_step_us``: the full :meth:`~fewbeam.Avoider.step` (propagate, update, choose)
  of the prototype sonar with 2 × 2-D and 3-D maps, with the velocity changing every
  ping: p50, p99 and max over at least 1,000 pings, and the real-time margin (ping
  interval ÷ p99);
- ``avoider_parts_us``: propagation, measurement update and decision, p50/p99 each,
  and the operators a ping builds on a cache miss (``cache_miss_ms``: a translation
  operator per grid for a new lattice corner, the swept-cell operator for a new speed);
- ``simulate_ping_us``: one ping synthesised in the field-trial world;
- ``closed_loop_realtime_factor``: simulated mission seconds per wall second for the
  ``claytor`` scenario (a shortened run with ``quick``);
- ``scaling``: the step for 219 / 438 / 876 bins and 9-, 33- and 128-beam fans, with the
  growth exponent fitted against the number of cells;
- ``import_s``: cold import of the onboard core (``import fewbeam``) and of the whole
  toolkit, in fresh interpreters;
- ``oracle_speedup``: each part against the simplest correct implementation;
- ``machine``: CPU, cores, load, Python, numpy, scipy, BLAS.

Every figure is measured only after its case checked its result against a reference
(slow oracles, the avoider's decisions on a scripted approach, a ping's mean against its
expected levels, a closed-loop run without collision); a failed check raises
:class:`BenchmarkCheckError`. See ``docs/performance.md`` for how to read the table.
Not part of the onboard core: it reads the clock, starts subprocesses and writes files.

The pieces a case is built from are public too, for tests that check the avoider
against them: :class:`StepSequence` (the scripted navigation and pings),
:class:`AvoiderParts` (the pipeline rebuilt from the public, checked calls),
:data:`WAYPOINT` and :func:`check`.
"""

from fewbeam.bench._avoider import WAYPOINT, AvoiderParts, StepSequence
from fewbeam.bench._base import BenchmarkCheckError, check
from fewbeam.bench._report import BenchReport, format_table
from fewbeam.bench._run import run_benchmarks

__all__ = [
    "WAYPOINT",
    "AvoiderParts",
    "BenchReport",
    "BenchmarkCheckError",
    "StepSequence",
    "check",
    "format_table",
    "run_benchmarks",
]

"""The ``fewbeam`` command line: parse, load, call, save, report, exit code.

Three layers (after rosbags' CLI):

1. the parser (typer): options and arguments, nothing else;
2. command functions ``cmd_*``: validate the input, call the library, print results, and
   return an exit code; they never raise for bad input;
3. library functions (``fewbeam.scenario``, ``fewbeam.io``, ...) that raise and never exit.

Exit codes: 0 success; 1 a failure of the run (or a command this build lacks); 2 bad input
(:class:`~fewbeam.errors.ConfigError`, :class:`~fewbeam.errors.InputError`,
:class:`~fewbeam.errors.FileFormatError`, or a usage error); 130 interrupted. Errors are one
line each on stderr, ``error: ...``; ``--debug`` shows the traceback instead.
See ``docs/cli.md``.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from fewbeam import __version__
from fewbeam.errors import ConfigError, FewbeamError, FileFormatError, InputError

if TYPE_CHECKING:
    from fewbeam.live import LiveContext

__all__ = ["EXIT_BAD_INPUT", "EXIT_FAILURE", "EXIT_INTERRUPTED", "EXIT_OK", "app", "main"]

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130

#: Errors that mean "the input is wrong" (exit 2) rather than "the run failed" (exit 1).
BAD_INPUT_ERRORS: tuple[type[FewbeamError], ...] = (ConfigError, InputError, FileFormatError)


class _UnavailableError(Exception):
    """A command whose library function is not part of this build."""


#: The top-level package of each optional dependency -> the extra that installs it
#: (pyproject.toml's ``[project.optional-dependencies]``).
EXTRA_OF_PACKAGE: dict[str, str] = {
    **dict.fromkeys(
        ("xarray", "netCDF4", "rosbags", "dask", "distributed", "pyarrow", "matplotlib",
         "cmocean", "pydantic", "typer", "rich"),
        "tools",
    ),
    **dict.fromkeys(("brping", "cyclonedds", "pymoos2", "foxglove", "mcap"), "live"),
}  # fmt: skip


def missing_extra(exc: ModuleNotFoundError) -> str | None:
    """The extra that provides the module ``exc`` could not import, or ``None``.

    >>> missing_extra(ModuleNotFoundError("No module named 'pyarrow'", name="pyarrow.parquet"))
    'tools'
    """
    top = (exc.name or "").split(".")[0]
    return EXTRA_OF_PACKAGE.get(top)


def _stderr() -> Console:
    return Console(file=sys.stderr, soft_wrap=True, highlight=False, markup=False)


def _stdout() -> Console:
    return Console(file=sys.stdout, soft_wrap=True, highlight=False)


@contextmanager
def _entry_point(command: str) -> Iterator[None]:
    """Import the library functions behind ``command`` in this block.

    Each command imports what it calls when it runs (``fewbeam --help`` stays quick, and a
    command whose optional part is missing fails alone), by name, so mypy checks every
    call against the library's signature. A fewbeam module or function missing from this
    build raises :class:`_UnavailableError`; a missing optional dependency (``pyarrow``,
    ...) passes through, for :func:`guarded` to name the extra that installs it.
    """
    try:
        yield
    except ImportError as exc:
        if (exc.name or "").split(".")[0] == "fewbeam":
            raise _UnavailableError(command) from None
        raise


def error_lines(exc: BaseException) -> list[str]:
    """``error: ...`` lines for an exception: one per line of its message.

    >>> error_lines(ConfigError("a.toml: x: expected a number (got 'q')"))
    ["error: a.toml: x: expected a number (got 'q')"]
    """
    text = str(exc).strip() or type(exc).__name__
    return [f"error: {line}" for line in text.splitlines() if line.strip()]


def guarded(command: str, func: Callable[[], int], *, debug: bool = False) -> int:
    """Run a command function, turning errors into ``error:`` lines and exit codes.

    Parameters
    ----------
    command
        The command's name (for "not available" messages).
    func
        The command body; returns an exit code.
    debug
        Let exceptions through with their tracebacks.
    """
    err = _stderr()
    try:
        return func()
    except KeyboardInterrupt:
        if debug:
            raise
        err.print("interrupted")
        return EXIT_INTERRUPTED
    except _UnavailableError as exc:
        err.print(f"error: {exc} is not available in this build")
        return EXIT_FAILURE
    except ModuleNotFoundError as exc:
        extra = missing_extra(exc)
        if extra is None or debug:
            raise
        top = (exc.name or "").split(".")[0]
        err.print(
            f"error: fewbeam {command} needs {top}, which is not installed: "
            f"pip install 'fewbeam[{extra}]'"
        )
        return EXIT_BAD_INPUT
    except BAD_INPUT_ERRORS as exc:
        if debug:
            raise
        for line in error_lines(exc):
            err.print(line)
        return EXIT_BAD_INPUT
    except FewbeamError as exc:
        if debug:
            raise
        for line in error_lines(exc):
            err.print(line)
        return EXIT_FAILURE
    except OSError as exc:
        if debug:
            raise
        where = f"{exc.filename}: " if exc.filename else ""
        err.print(f"error: {where}{exc.strerror or exc}")
        return EXIT_FAILURE


# --------------------------------------------------------------------- command functions
def cmd_scenarios() -> int:
    """List the shipped scenarios."""
    from fewbeam.scenario import list_scenarios

    table = Table(show_header=True, header_style="bold", box=None)
    table.add_column("name")
    table.add_column("description")
    for name, description in list_scenarios():
        table.add_row(name, description)
    _stdout().print(table)
    return EXIT_OK


def _print_summary(summary: dict[str, Any], out_dir: Path) -> None:
    console = _stdout()
    keys = (
        "scenario",
        "seed",
        "n_pings",
        "collided",
        "min_clearance_m",
        "first_takeover_range_m",
        "takeover_fraction",
        "false_alarm_count",
        "mission_completed",
    )
    table = Table(show_header=False, box=None)
    table.add_column("key", style="bold")
    table.add_column("value")
    for key in keys:
        if key in summary:
            value = summary[key]
            text = f"{value:.3g}" if isinstance(value, float) else json.dumps(value)
            table.add_row(key, text)
    console.print(table)
    console.print(f"outputs in {out_dir}")


def cmd_run(scenario: str, out: Path | None, sets: Sequence[str], *, quiet: bool = False) -> int:
    """Run a scenario (a file or a shipped name) in closed loop and write its outputs."""
    from fewbeam.config import parse_overrides
    from fewbeam.scenario import load_scenario

    sc = load_scenario(scenario, overrides=parse_overrides(sets))
    with _entry_point("run"):
        from fewbeam.plots import run_figures
        from fewbeam.scenario import run_scenario

    out_dir = out if out is not None else Path("runs") / sc.scenario.name
    if quiet or not sys.stderr.isatty():
        result = run_scenario(sc, out_dir, figures=run_figures)
    else:
        with Progress(
            TextColumn(f"[bold]{sc.scenario.name}"),
            BarColumn(),
            TextColumn("{task.percentage:>3.0f}%"),
            TimeRemainingColumn(),
            console=_stderr(),
            transient=True,
        ) as bar:
            task = bar.add_task("run", total=1.0)

            def progress(fraction: float) -> None:
                bar.update(task, completed=min(max(float(fraction), 0.0), 1.0))

            result = run_scenario(sc, out_dir, progress=progress, figures=run_figures)
    _print_summary(result, out_dir)
    return EXIT_OK


def parse_sensitivities(text: str) -> tuple[float, ...]:
    """``"4,7,10"`` → ``(4.0, 7.0, 10.0)``; each a finite number >= 0 (dB).

    >>> parse_sensitivities("4, 7,10")
    (4.0, 7.0, 10.0)
    >>> parse_sensitivities("4,x")
    Traceback (most recent call last):
    ...
    fewbeam.errors.InputError: --sensitivity: expected numbers of dB >= 0, e.g. 4,7,10 (got '4,x')
    """
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        values = ()
    if not values or any(not (v >= 0.0 and v < float("inf")) for v in values):
        raise InputError(f"--sensitivity: expected numbers of dB >= 0, e.g. 4,7,10 (got {text!r})")
    return values


def _existing(path: Path, what: str) -> Path:
    if not path.exists():
        raise InputError(f"{path}: no such {what}")
    return path


def cmd_replay(
    log: Path,
    sensitivity: str | None,
    sets: Sequence[str],
    out: Path | None,
    *,
    boat_noise_rejection: bool = False,
    adaptive_sensitivity: bool = False,
    planner: bool = False,
    method: Literal["paper", "toolkit"] = "paper",
) -> int:
    """Replay a recorded run (log or bag) through the avoider with other settings."""
    from fewbeam.config import parse_overrides

    _existing(log, "run log or bag")
    sens = parse_sensitivities(sensitivity) if sensitivity is not None else None
    parse_overrides(sets)  # validate the --set syntax before any work
    with _entry_point("replay"):
        from fewbeam.replay import replay_command

    out_dir = out if out is not None else Path("runs") / f"replay-{log.stem}"
    summary = replay_command(
        log,
        sens,
        list(sets),
        out_dir,
        boat_noise_rejection=boat_noise_rejection,
        adaptive_sensitivity=adaptive_sensitivity,
        planner=planner,
        method=method,
    )
    _print_replay(summary, out_dir)
    return EXIT_OK


def _print_replay(summary: dict[str, Any], out_dir: Path) -> None:
    """One row per setting of a replay summary."""
    columns = (
        ("label", "setting"),
        ("first_detection_time_s", "first detection (s)"),
        ("first_detection_range_m", "at clearance (m)"),
        ("first_takeover_time_s", "first takeover (s)"),
        ("takeover_fraction", "takeover fraction"),
        ("false_alarm_rate", "false takeover s / min"),
        ("false_alarm_events_per_min", "false alarms / min"),
        ("side_switches_before_commit", "side switches"),
        ("snapshot_beams", "beams at snapshot"),
    )
    table = Table(box=None)
    for _, title in columns:
        table.add_column(title)
    for entry in summary.get("entries", []):
        cells = []
        for key, _ in columns:
            value = entry.get(key)
            if isinstance(value, list):
                cells.append(" ".join(value) or "none")
            else:
                cells.append(f"{value:.3g}" if isinstance(value, float) else str(value))
        table.add_row(*cells)
    console = _stdout()
    console.print(table)
    console.print(f"outputs in {out_dir}")


def cmd_export(log: Path, to: Path, storage: Literal["sqlite3", "mcap"]) -> int:
    """Export a NetCDF run log to a ROS 2 bag."""
    _existing(log, "run log")
    with _entry_point("export"):
        from fewbeam.io import export_bag, read_run_log

    written = export_bag(read_run_log(log), to, storage)
    _stdout().print(f"wrote {written}")
    return EXIT_OK


def cmd_import(bag: Path, to: Path, layout: Literal["range-major", "beam-major"]) -> int:
    """Import a ROS 2 bag into a NetCDF run log."""
    _existing(bag, "bag")
    with _entry_point("import"):
        from fewbeam.io import import_bag, write_run_log

    written = write_run_log(to, import_bag(bag, layout=layout))
    _stdout().print(f"wrote {written}")
    return EXIT_OK


def cmd_campaign(
    campaign: str,
    workers: int | None,
    scheduler: str | None,
    out: Path | None,
    only: Sequence[str] = (),
) -> int:
    """Run a Monte Carlo campaign (serial, local Dask workers, or a Dask scheduler).

    ``campaign`` is a file or the name of a shipped campaign (``fewbeam campaign beams``).
    Exit 1 when some runs are still missing at the end (run the command again to do them).
    """
    if workers is not None and scheduler is not None:
        raise InputError("--workers and --scheduler: give one or the other, not both")
    if workers is not None and workers < 0:
        raise InputError(f"--workers: expected an integer >= 0 (got {workers})")
    with _entry_point("campaign"):
        from fewbeam.campaign import load_campaign, rich_progress, run_campaign
        from fewbeam.plots import campaign_figures

    spec = load_campaign(campaign)  # validates before anything is written
    out_dir = out if out is not None else Path("runs") / Path(campaign).stem
    with rich_progress(_stderr()) as progress:
        result = run_campaign(
            spec,
            out_dir,
            workers=workers,
            scheduler=scheduler,
            progress=progress,
            only=list(only) or None,
            figures=campaign_figures,
        )
    _stdout().print(str(result))
    return EXIT_OK if result.complete else EXIT_FAILURE


def cmd_bench(quick: bool, json_file: Path | None) -> int:
    """Run the benchmark suite."""
    with _entry_point("bench"):
        from fewbeam.bench import run_benchmarks

    result = run_benchmarks(quick=quick, json_path=json_file)
    _stdout().print(str(result))
    return EXIT_OK


def cmd_live(
    config: str,
    out: Path | None,
    rate: float | None,
    max_pings: int | None,
    duration_s: float | None,
    sets: Sequence[str],
) -> int:
    """Run the avoider live until interrupted; print where the run went and what it did."""
    with _entry_point("live"):
        from fewbeam.live import live_command

    err = _stderr()

    def ready(context: LiveContext, run_dir: Path) -> None:
        g = context.geometry
        err.print(
            f"fewbeam live {context.name}: {g.n_beams} beams x {g.n_bins} bins to "
            f"{g.max_range_m:g} m, writing {run_dir}; Ctrl-C stops cleanly"
        )

    summary = live_command(
        config,
        out=out if out is not None else Path("runs/live"),
        rate=rate,
        max_pings=max_pings,
        duration_s=duration_s,
        sets=sets,
        on_ready=ready,
    )
    d = summary.as_dict()
    lat = d["latency_ms"]
    _stdout().print(
        f"stopped ({d['stopped_by']}): {d['pings']} pings, {d['takeover_pings']} under "
        f"takeover, {d['safe_commands']} safe commands, {d['input_faults']} rejected inputs, "
        f"{d['sink_failures']} sink failures; latency p50 {lat['p50']:.1f} ms, "
        f"p99 {lat['p99']:.1f} ms"
    )
    _stdout().print(f"run log: {d['log'] or '(no ping, none written)'}")
    _stdout().print(f"event log: {d['event_log']}")
    return EXIT_OK


def cmd_emulate(
    config: str, targets: Sequence[str], seed: int, after_s: float, duration_s: float | None
) -> int:
    """Serve emulated Ping2s on a ping2_fan configuration's loopback addresses until Ctrl-C."""
    import threading

    with _entry_point("emulate"):
        from fewbeam.live import emulate_fan, load_live_config

    cfg = load_live_config(config)
    stop = threading.Event()
    out = _stdout()
    try:
        sent = emulate_fan(
            cfg, targets, seed=seed, after_s=after_s, duration_s=duration_s, stop=stop,
            say=lambda line: out.print(line, markup=False),
        )  # fmt: skip
    except KeyboardInterrupt:
        stop.set()
        return EXIT_OK
    out.print(f"stopped: {sent} profiles sent")
    return EXIT_OK


def cmd_validate(file: Path) -> int:
    """Check a scenario or campaign file and report what it holds."""
    from fewbeam.config import load_toml
    from fewbeam.scenario import build_run_setup, load_scenario

    data = load_toml(file)
    sonar = data.get("sonar")
    if "live" in data or (isinstance(sonar, dict) and "driver" in sonar):
        from fewbeam.live import build_live_geometry, live_avoider_config, load_live_config

        cfg = load_live_config(file)
        live_avoider_config(cfg, str(file))
        what = (
            f"a replay of {cfg.sonar.path}"  # type: ignore[union-attr]
            if cfg.sonar.driver == "replay"
            else f"{build_live_geometry(cfg).n_beams} beams x {cfg.sonar.n_bins} bins"  # type: ignore[union-attr]
        )
        _stdout().print(
            f"ok: {file}: live configuration {cfg.live.name!r}, {cfg.sonar.driver} sonar "
            f"({what}), {cfg.navigation.driver} navigation, "
            f"{len(cfg.sinks)} sink(s): {', '.join(k.kind for k in cfg.sinks) or 'none'}"
        )
        return EXIT_OK
    if "campaign" in data:
        with _entry_point("validate of campaign files"):
            from fewbeam.campaign import load_campaign

        load_campaign(file)
        _stdout().print(f"ok: {file}: a valid campaign")
        return EXIT_OK
    sc = load_scenario(file)
    setup = build_run_setup(sc)
    _stdout().print(
        f"ok: {file}: scenario {sc.scenario.name!r}, {sc.scenario.duration_s:g} s, "
        f"{len(setup.world.targets)} target(s), {len(setup.world.boats)} boat(s), "
        f"{setup.geometry.n_beams} beams x {setup.geometry.n_bins} bins, "
        f"{sc.vehicle.model} vehicle, {len(setup.mission.waypoints)} waypoints"
    )
    return EXIT_OK


def cmd_fit_trajectories(log: Path, out: Path | None, min_duration_s: float = 2.0) -> int:
    """Fit the decision's trajectory model to a run log; print it as a scenario table."""
    from fewbeam.io import write_text_atomic

    _existing(log, "run log")
    if not (min_duration_s > 0.0 and min_duration_s < float("inf")):
        raise InputError(f"--min-duration: expected a number of seconds > 0 (got {min_duration_s})")
    with _entry_point("fit-trajectories"):
        from fewbeam.io import fit_trajectory_log, trajectory_model_toml

    fit = fit_trajectory_log(log, min_duration_s=min_duration_s)
    title = (
        f"fewbeam fit-trajectories {log.name}: {fit.n_turns} turn(s) {fit.turn_s:.1f} s, "
        f"{fit.n_climbs} climb(s) {fit.climb_s:.1f} s, {fit.n_holds} straight hold(s)"
    )
    text = trajectory_model_toml(fit.model, fit.notes, title=title)
    console = _stdout()
    console.print(text, markup=False, emoji=False, end="")
    if out is not None:
        written = write_text_atomic(out, text)
        _stderr().print(f"wrote {written}")
    return EXIT_OK


# ------------------------------------------------------------------------------- parser
app = typer.Typer(
    name="fewbeam",
    help="Collision avoidance for small AUVs with a few-beam forward-looking sonar.",
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _finish(ctx: typer.Context, command: str, func: Callable[[], int]) -> None:
    debug = bool(isinstance(ctx.obj, dict) and ctx.obj.get("debug"))
    code = guarded(command, func, debug=debug)
    if code != EXIT_OK:
        raise typer.Exit(code)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"fewbeam {__version__}")
        raise typer.Exit(EXIT_OK)


@app.callback()
def _root(
    ctx: typer.Context,
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
    debug: Annotated[
        bool, typer.Option("--debug", help="Show tracebacks instead of one-line errors.")
    ] = False,
) -> None:
    """Collision avoidance for small AUVs with a few-beam forward-looking sonar."""
    del version  # handled by its callback
    ctx.obj = {"debug": debug}


SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        metavar="KEY=VALUE",
        help="Override a dotted key with a TOML value, e.g. avoider.sensitivity_db=4 (repeatable).",
    ),
]
OutOption = Annotated[Path | None, typer.Option("--out", help="Output directory.")]


@app.command("scenarios")
def _scenarios(ctx: typer.Context) -> None:
    """List the shipped scenarios."""
    _finish(ctx, "scenarios", cmd_scenarios)


@app.command("run")
def _run(
    ctx: typer.Context,
    scenario: Annotated[str, typer.Argument(help="A scenario file, or a shipped name.")],
    out: OutOption = None,
    sets: SetOption = None,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
) -> None:
    """Run a scenario in closed loop; write run.nc, summary.json and figures."""
    _finish(ctx, "run", lambda: cmd_run(scenario, out, sets or [], quiet=quiet))


@app.command("demo")
def _demo(ctx: typer.Context, out: OutOption = None) -> None:
    """Re-enact the Claytor Lake field trial (the claytor scenario) into runs/demo."""
    _finish(
        ctx, "demo", lambda: cmd_run("claytor", out if out is not None else Path("runs/demo"), [])
    )


@app.command("replay")
def _replay(
    ctx: typer.Context,
    log: Annotated[Path, typer.Argument(help="A run log (.nc) or a ROS 2 bag.")],
    sensitivity: Annotated[
        str | None,
        typer.Option("--sensitivity", help="Sensitivities to compare (dB), e.g. 4,7,10."),
    ] = None,
    sets: SetOption = None,
    out: OutOption = None,
    boat_noise_rejection: Annotated[
        bool,
        typer.Option(
            "--boat-noise-rejection", help="Also replay each sensitivity with boat-noise rejection."
        ),
    ] = False,
    adaptive_sensitivity: Annotated[
        bool,
        typer.Option("--adaptive-sensitivity", help="Also replay with adaptive sensitivity."),
    ] = False,
    planner: Annotated[
        bool,
        typer.Option(
            "--planner",
            help="Keep the path planner (waypoint cost, helm's plan) from the log's mission; "
            "default: purely reactive.",
        ),
    ] = False,
    method: Annotated[
        Literal["paper", "toolkit"],
        typer.Option(
            "--method",
            help="How the sensitivities decide: the paper's method (with one entry of "
            "fewbeam's default beside it) or the recorded settings (fewbeam's default).",
        ),
    ] = "paper",
) -> None:
    """Replay a recorded mission through the avoider with other settings."""
    _finish(
        ctx,
        "replay",
        lambda: cmd_replay(
            log,
            sensitivity,
            sets or [],
            out,
            boat_noise_rejection=boat_noise_rejection,
            adaptive_sensitivity=adaptive_sensitivity,
            planner=planner,
            method=method,
        ),
    )


@app.command("export")
def _export(
    ctx: typer.Context,
    log: Annotated[Path, typer.Argument(help="A run log (.nc).")],
    to: Annotated[Path, typer.Option("--to", help="The bag directory to write.")],
    storage: Annotated[
        Literal["sqlite3", "mcap"], typer.Option("--storage", help="Bag storage.")
    ] = "sqlite3",
) -> None:
    """Export a run log to a ROS 2 bag."""
    _finish(ctx, "export", lambda: cmd_export(log, to, storage))


@app.command("import")
def _import(
    ctx: typer.Context,
    bag: Annotated[Path, typer.Argument(help="A ROS 2 bag (directory or .mcap).")],
    to: Annotated[Path, typer.Option("--to", help="The run log (.nc) to write.")],
    layout: Annotated[
        Literal["range-major", "beam-major"],
        typer.Option("--layout", help="Image layout of the pings in the bag."),
    ] = "range-major",
) -> None:
    """Import a ROS 2 bag into a run log."""
    _finish(ctx, "import", lambda: cmd_import(bag, to, layout))


@app.command("campaign")
def _campaign(
    ctx: typer.Context,
    campaign: Annotated[
        str, typer.Argument(help="A campaign file (TOML) or a shipped campaign's name.")
    ],
    workers: Annotated[
        int | None,
        typer.Option("--workers", help="Local worker processes (0: serial, no Dask)."),
    ] = None,
    scheduler: Annotated[
        str | None, typer.Option("--scheduler", help="Address of a Dask scheduler.")
    ] = None,
    out: OutOption = None,
    only: Annotated[
        list[str] | None,
        typer.Option("--only", metavar="RUN_ID", help="Run only this run id (repeatable)."),
    ] = None,
) -> None:
    """Run a Monte Carlo campaign; results as Parquet, resumable."""
    _finish(ctx, "campaign", lambda: cmd_campaign(campaign, workers, scheduler, out, only or []))


@app.command("bench")
def _bench(
    ctx: typer.Context,
    quick: Annotated[bool, typer.Option("--quick", help="A short run.")] = False,
    json_file: Annotated[
        Path | None, typer.Option("--json", help="Also write the results as JSON.")
    ] = None,
) -> None:
    """Benchmark the avoider and the simulator on this machine."""
    _finish(ctx, "bench", lambda: cmd_bench(quick, json_file))


@app.command("live")
def _live(
    ctx: typer.Context,
    config: Annotated[
        str, typer.Argument(help="A live configuration file, or a shipped name (docs/live.md).")
    ],
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Parent of the run's directory (default runs/live)."),
    ] = None,
    rate: Annotated[
        float | None,
        typer.Option("--rate", min=1e-3, help="Pace of a replayed log (1 = real time)."),
    ] = None,
    max_pings: Annotated[
        int | None, typer.Option("--max-pings", min=1, help="Stop after this many pings.")
    ] = None,
    duration: Annotated[
        float | None, typer.Option("--duration", min=0.0, help="Stop after this many seconds.")
    ] = None,
    sets: SetOption = None,
) -> None:
    """Run the avoider on a vehicle: sonar and navigation in, decisions out, until Ctrl-C."""
    _finish(ctx, "live", lambda: cmd_live(config, out, rate, max_pings, duration, sets or []))


@app.command("emulate")
def _emulate(
    ctx: typer.Context,
    config: Annotated[
        str, typer.Argument(help="A ping2_fan live configuration (a file or a shipped name).")
    ],
    target: Annotated[
        list[str] | None,
        typer.Option(
            "--target",
            metavar="BEAM:RANGE_M:LEVEL_DB[:CLOSING_MPS]",
            help="A point target in one beam's device, e.g. S:15:45 (repeatable).",
        ),
    ] = None,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of the echo noise.")] = 0,
    after: Annotated[
        float, typer.Option("--after", min=0.0, help="Targets appear after this many seconds.")
    ] = 3.0,
    duration: Annotated[
        float | None, typer.Option("--duration", min=0.0, help="Stop after this many seconds.")
    ] = None,
) -> None:
    """Emulate the Ping2 echosounders of a ping2_fan configuration on 127.0.0.1 (no hardware)."""
    _finish(ctx, "emulate", lambda: cmd_emulate(config, target or [], seed, after, duration))


@app.command("validate")
def _validate(
    ctx: typer.Context, file: Annotated[Path, typer.Argument(help="A scenario or campaign file.")]
) -> None:
    """Check a scenario or campaign file and report."""
    _finish(ctx, "validate", lambda: cmd_validate(file))


@app.command("fit-trajectories")
def _fit_trajectories(
    ctx: typer.Context,
    log: Annotated[Path, typer.Argument(help="A run log (.nc).")],
    out: Annotated[
        Path | None, typer.Option("--out", help="Also write the TOML table to this file.")
    ] = None,
    min_duration: Annotated[
        float,
        typer.Option("--min-duration", help="Shortest held action to fit from (s)."),
    ] = 2.0,
) -> None:
    """Fit the avoider's trajectory model to the manoeuvres held in a run log."""
    _finish(ctx, "fit-trajectories", lambda: cmd_fit_trajectories(log, out, min_duration))


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point: run the CLI and return its exit code.

    Parameters
    ----------
    argv
        Arguments without the program name (default: ``sys.argv[1:]``).
    """
    try:
        app(
            args=list(argv) if argv is not None else None, prog_name="fewbeam", standalone_mode=True
        )
    except SystemExit as exc:
        code = exc.code
        if code is None:
            return EXIT_OK
        return code if isinstance(code, int) else EXIT_FAILURE
    return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

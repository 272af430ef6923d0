"""The ``fewbeam`` CLI, run in-process: exit codes, one-line errors, no tracebacks."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

import fewbeam
from fewbeam import cli
from fewbeam.errors import CampaignError, ConfigError

MINIMAL = """
[scenario]
name = "t"
duration_s = 10.0

[vehicle]
model = "kinematic"

[sonar]
layout = "paper_9beam"

[mission]
kind = "waypoints"
waypoints_ned_m = [[50.0, 0.0, 10.0]]
"""


@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


def invoke(runner: CliRunner, *args: str) -> Any:
    return runner.invoke(cli.app, list(args), prog_name="fewbeam")


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_version(runner: CliRunner) -> None:
    result = invoke(runner, "--version")
    assert result.exit_code == 0
    assert result.stdout.strip() == f"fewbeam {fewbeam.__version__}"


def test_scenarios_lists_claytor(runner: CliRunner) -> None:
    result = invoke(runner, "scenarios")
    assert result.exit_code == 0
    assert "claytor" in result.stdout
    assert "head_on_sphere" in result.stdout


def test_run_with_misspelled_key_prints_one_line_and_exits_2(
    runner: CliRunner, tmp_path: Path
) -> None:
    path = write(tmp_path, MINIMAL.replace("[sonar]", "[sonar]\nlayuot = 3"))
    out = tmp_path / "out"
    result = invoke(runner, "run", str(path), "--out", str(out))
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        f"error: {path}: sonar.layuot: unknown key; did you mean 'layout'?"
    ]
    assert "Traceback" not in result.output
    assert not out.exists()  # nothing half-written


def test_run_set_is_validated_like_the_file(runner: CliRunner, tmp_path: Path) -> None:
    path = write(tmp_path, MINIMAL)
    result = invoke(runner, "run", str(path), "--set", "avoider.c_d=1.5")
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        f"error: {path}: avoider.c_d: expected a value <= 1.0 (got 1.5, from --set)"
    ]
    result = invoke(runner, "run", str(path), "--set", "avoider.c_d")
    assert result.exit_code == 2
    assert result.stderr.startswith("error: --set 'avoider.c_d': expected key=value")


def test_run_calls_the_runner_with_overrides_and_prints_summary(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[tuple[Any, Path]] = []

    def fake_run(
        scenario: Any, out_dir: Path, progress: Any = None, figures: Any = None
    ) -> dict[str, Any]:
        calls.append((scenario, out_dir))
        return {"scenario": scenario.scenario.name, "collided": False, "n_pings": 100}

    monkeypatch.setattr("fewbeam.scenario.run_scenario", fake_run)
    path = write(tmp_path, MINIMAL)
    out = tmp_path / "o"
    result = invoke(runner, "run", str(path), "--out", str(out), "--set", "scenario.seed=9")
    assert result.exit_code == 0, result.output
    ((scenario, out_dir),) = calls
    assert scenario.scenario.seed == 9
    assert out_dir == out
    assert "collided" in result.stdout
    assert "false" in result.stdout
    result = invoke(runner, "demo")
    assert result.exit_code == 0
    assert calls[-1][0].scenario.name == "claytor"
    assert calls[-1][1] == Path("runs/demo")


def test_the_commands_hand_in_the_figure_functions(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Issue 15: scenario and campaign code draws nothing; run and campaign hand it in."""
    from fewbeam.campaign import CampaignResult
    from fewbeam.plots import campaign_figures, run_figures

    handed: dict[str, Any] = {}

    def fake_run(scenario: Any, out_dir: Path, progress: Any = None, figures: Any = None) -> Any:
        handed["run"] = figures
        return {"scenario": scenario.scenario.name}

    def fake_campaign(campaign: Any, out_dir: Path, **kw: Any) -> CampaignResult:
        handed["campaign"] = kw["figures"]
        counts = dict.fromkeys(("n_runs", "n_skipped", "n_ran", "n_errors", "n_lost"), 0)
        return CampaignResult(
            name=campaign.campaign.name, out_dir=out_dir, **counts, n_done=0, n_workers=0,
            wall_time_s=0.0, results_path=None, summary_path=None, report_path=None,
        )  # fmt: skip

    monkeypatch.setattr("fewbeam.scenario.run_scenario", fake_run)
    monkeypatch.setattr("fewbeam.campaign.run_campaign", fake_campaign)
    assert invoke(runner, "run", str(write(tmp_path, MINIMAL))).exit_code == 0
    result = invoke(runner, "campaign", "beams", "--out", str(tmp_path / "c"))
    assert result.exit_code == 0, result.output
    assert handed == {"run": run_figures, "campaign": campaign_figures}


def test_validate(runner: CliRunner, tmp_path: Path) -> None:
    result = invoke(runner, "validate", str(write(tmp_path, MINIMAL)))
    assert result.exit_code == 0
    assert result.stdout.startswith("ok: ")
    broken = write(tmp_path, MINIMAL + "\n[lake\n", "broken.toml")
    result = invoke(runner, "validate", str(broken))
    assert result.exit_code == 2
    (line,) = result.stderr.splitlines()
    assert line.startswith(f"error: {broken}: line ")
    assert "invalid TOML" in line
    result = invoke(runner, "validate", str(tmp_path / "none.toml"))
    assert result.exit_code == 2
    assert result.stderr.strip() == f"error: {tmp_path / 'none.toml'}: no such file"


def test_bad_options_exit_2(runner: CliRunner, tmp_path: Path) -> None:
    log = write(tmp_path, "", "run.nc")
    result = invoke(runner, "replay", str(log), "--sensitivity", "4,x")
    assert result.exit_code == 2
    assert result.stderr.startswith("error: --sensitivity: expected numbers")
    camp = write(tmp_path, "[campaign]\n", "c.toml")
    result = invoke(runner, "campaign", str(camp), "--workers", "2", "--scheduler", "tcp://x")
    assert result.exit_code == 2
    result = invoke(runner, "export", str(tmp_path / "missing.nc"), "--to", str(tmp_path / "b"))
    assert result.exit_code == 2
    assert result.stderr.strip() == f"error: {tmp_path / 'missing.nc'}: no such run log"
    assert invoke(runner, "no-such-command").exit_code == 2


def test_guarded_maps_errors_to_exit_codes(capsys: pytest.CaptureFixture[str]) -> None:
    def raises(exc: BaseException) -> Any:
        def body() -> int:
            raise exc

        return body

    assert cli.guarded("x", raises(ConfigError("f.toml: k: expected a number"))) == 2
    assert capsys.readouterr().err == "error: f.toml: k: expected a number\n"
    assert cli.guarded("x", raises(CampaignError("results file is foreign"))) == 1
    assert capsys.readouterr().err == "error: results file is foreign\n"
    assert cli.guarded("x", raises(KeyboardInterrupt())) == 130
    assert capsys.readouterr().err == "interrupted\n"
    assert cli.guarded("bench", raises(cli._UnavailableError("bench"))) == 1
    assert capsys.readouterr().err == "error: bench is not available in this build\n"
    with pytest.raises(ConfigError):
        cli.guarded("x", raises(ConfigError("boom")), debug=True)


def test_unavailable_entry_point() -> None:
    with pytest.raises(cli._UnavailableError), cli._entry_point("bench"):
        import fewbeam.no_such_module  # type: ignore[import-not-found]  # noqa: F401
    with pytest.raises(cli._UnavailableError), cli._entry_point("bench"):
        from fewbeam.errors import no_such_function  # type: ignore[attr-defined]  # noqa: F401


def test_main_returns_exit_code(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, MINIMAL.replace("duration_s = 10.0", "duration_s = -1.0"))
    assert cli.main(["validate", str(path)]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert cli.main(["--version"]) == 0


def test_replay_planner_on_a_log_without_a_mission_exits_2(
    runner: CliRunner, tmp_path: Path
) -> None:
    import numpy as np

    from fewbeam.io import Navigation, Provenance, RunLog, write_run_log
    from fewbeam.sonar import SonarGeometry

    t = np.arange(20) * 0.1
    lv = 60 + 10 * np.log10(np.random.default_rng(0).standard_exponential((20, 9, 219)))
    log = RunLog(
        SonarGeometry.paper_9beam(),
        t,
        Navigation(t, speed_mps=np.full(20, 1.5)),
        Provenance("0", "doc", "2025-01-01T00:00:00+00:00"),
        level_db=lv,
    )
    path = write_run_log(tmp_path / "run.nc", log)
    result = invoke(runner, "replay", str(path), "--planner", "--out", str(tmp_path / "out"))
    assert result.exit_code == 2
    assert "no [mission] table" in result.stderr


def test_a_missing_extra_is_one_line_naming_it(tmp_path: Path) -> None:
    """Issue 15: without pyarrow, ``fewbeam campaign`` was a traceback."""
    code = (
        "import sys; sys.modules['pyarrow'] = None\n"
        "from fewbeam.cli import main\n"
        f"raise SystemExit(main(['campaign', 'beams', '--out', {str(tmp_path / 'c')!r}]))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False
    )
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert lines == [
        "error: fewbeam campaign needs pyarrow, which is not installed: "
        "pip install 'fewbeam[tools]'"
    ]


def test_debug_shows_the_traceback_and_leaves_no_state(runner: CliRunner, tmp_path: Path) -> None:
    """--debug is the root command's option (typer's context), not a module global."""
    missing = str(tmp_path / "none.toml")
    result = runner.invoke(cli.app, ["--debug", "validate", missing], prog_name="fewbeam")
    assert isinstance(result.exception, ConfigError)
    result = invoke(runner, "validate", missing)  # the next run is not in debug mode
    assert result.exit_code == 2
    assert result.exception is None or isinstance(result.exception, SystemExit)

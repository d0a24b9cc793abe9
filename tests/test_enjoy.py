"""``python -m eqsb3.enjoy`` on a saved run."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
from conftest import run_cli

from eqsb3 import enjoy


def test_enjoy_prints_mean_steps_to_the_goal(eq_run: Path, tmp_path: Path) -> None:
    proc = run_cli("eqsb3.enjoy", ["--run", str(eq_run), "--episodes", "3"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "3 episodes, greedy: mean steps to the goal" in proc.stdout
    assert len(proc.stdout.splitlines()[1].split(":")[1].split()) == 3  # three episode lengths


def test_enjoy_stochastic_is_seeded_and_takes_a_checkpoint(
    eq_run: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    checkpoint = sorted((eq_run / "checkpoints").glob("model_*_steps.zip"))[0]
    outputs = []
    for _ in range(2):
        assert (
            enjoy.main(["--run", str(eq_run), "--model", str(checkpoint), "--stochastic", "--episodes", "4"])
            == 0
        )
        outputs.append(capsys.readouterr().out)
    assert outputs[0] == outputs[1]
    assert f", {checkpoint.name})" in outputs[0] and "stochastic" in outputs[0]


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--run", "."], "eqsb3.enjoy: error: --run: expected a run folder with a config.yaml"),
        (["--video", "out.avi"], "eqsb3.enjoy: error: --video: expected a .gif or .mp4 file"),
        (["--episodes", "0"], "eqsb3.enjoy: error: --episodes: expected a positive integer"),
        (["--model", "missing.zip"], "eqsb3.enjoy: error: --model: expected a model .zip"),
    ],
)
def test_enjoy_usage_errors(
    eq_run: Path,
    args: list[str],
    expected: str,
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(tmp_path)
    argv = ["--run", str(eq_run), *args] if args[0] != "--run" else args
    assert enjoy.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(expected) and "\n" not in err


def test_video_without_imageio_names_the_extra(
    eq_run: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name.startswith("imageio") else real(name, *a)
    )
    assert enjoy.main(["--run", str(eq_run), "--video", "out.mp4"]) == 2
    err = capsys.readouterr().err.strip()
    assert (
        err == "eqsb3.enjoy: error: --video: expected imageio to be installed for .mp4 videos: "
        "pip install 'eqsb3[video]'"
    )


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_video_is_recorded(
    eq_run: Path, tmp_path: Path, suffix: str, capsys: pytest.CaptureFixture[str]
) -> None:
    iio = pytest.importorskip("imageio.v3")
    if suffix == ".mp4":
        pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / f"agent{suffix}"
    assert enjoy.main(["--run", str(eq_run), "--episodes", "1", "--video", str(out)]) == 0
    printed = capsys.readouterr().out
    frames = int(printed.rsplit("(", 1)[1].split()[0])
    length = int(printed.splitlines()[1].split(":")[1])
    assert frames == length + 1  # the reset frame and one per step
    if suffix == ".gif":
        video = iio.imread(out)
        assert video.shape[0] == frames and video.shape[-1] == 3
    else:
        assert out.stat().st_size > 0

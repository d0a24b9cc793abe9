"""``python -m eqsb3.train`` end to end: run folders, TensorBoard tags, resume, Ctrl-C."""

from __future__ import annotations

import io
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import TINY, cli_env, run_cli, run_dirs, scalar_tags, sets

from eqsb3.config import load_config, resolve_algorithm
from eqsb3.evaluation import read_evaluations
from eqsb3.train import want_progress_bar

COMMON_TAGS = {
    "rollout/ep_len_mean",
    "rollout/ep_rew_mean",
    "eval/mean_steps_to_goal",
    "eval/success_rate",
    "eval/mean_reward",
    "eval/mean_steps_to_goal_stochastic",
    "eval/success_rate_stochastic",
}
EQ_TAGS = {"eq/n_basis", "eq/td_error"}


def check_run_folder(run_dir: Path, trials: int, eval_trials: list[int]) -> dict:
    """Check what every completed run leaves behind; return its status."""
    for name in ("config.yaml", "status.json", "model.zip", "evaluations.csv", "progress.csv"):
        assert (run_dir / name).is_file(), name
    assert list(run_dir.glob("events.out.tfevents.*"))
    assert not list(run_dir.glob(".*.tmp*")), "temporary files left behind"
    status = json.loads((run_dir / "status.json").read_text())
    assert status["status"] == "completed"
    assert status["trials"] == trials
    rows = read_evaluations(run_dir / "evaluations.csv")
    assert sorted({r["trials"] for r in rows}) == eval_trials
    assert {r["rule"] for r in rows} == {"greedy", "stochastic"}
    assert set(status["final_evaluation"]) == {"greedy", "stochastic"}
    checkpoints = sorted((run_dir / "checkpoints").glob("model_*_steps.zip"))
    assert checkpoints
    assert all(c.with_suffix(".json").is_file() for c in checkpoints)
    config = load_config(str(run_dir / "config.yaml"))
    model = resolve_algorithm(config.algo.name).load(run_dir / "model.zip")
    assert model.num_timesteps == status["timesteps"]
    return status


# ----------------------------------------------------------------------------- end to end
def test_eq_run(eq_run: Path) -> None:
    status = check_run_folder(eq_run, trials=6, eval_trials=[2, 4, 6])
    assert eq_run.parent.name == "ball_eq" and eq_run.name.startswith("eq_seed0_")
    assert (eq_run / "unification.npz").is_file()
    assert list((eq_run / "checkpoints").glob("model_unification_*_steps.npz"))
    tags = scalar_tags(eq_run)
    assert COMMON_TAGS | EQ_TAGS | {"eq/merges"} <= set(tags)
    n_basis = [v for _, v in tags["eq/n_basis"]]
    assert n_basis[-1] == status["n_basis"] < 16  # merged from the 4 x 4 grid
    config = yaml.safe_load((eq_run / "config.yaml").read_text())
    assert config["seeds"] == [0] and config["name"] == "ball_eq"
    assert config["budget"]["n_episodes"] == 6


def test_eq_run_repeats_exactly_from_its_config(eq_run: Path, tmp_path: Path) -> None:
    proc = run_cli(
        "eqsb3.train", ["--config", str(eq_run / "config.yaml"), "--log-dir", str(tmp_path)], tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    (again,) = run_dirs(tmp_path)
    assert again.parent.name == "ball_eq"
    assert (again / "evaluations.csv").read_text() == (eq_run / "evaluations.csv").read_text()
    first, second = (json.loads((d / "status.json").read_text()) for d in (eq_run, again))
    assert (first["timesteps"], first["n_basis"]) == (second["timesteps"], second["n_basis"])


def test_qlearning_runs_several_seeds(tmp_path: Path) -> None:
    args = [
        "--config",
        "configs/ball_qlearning.yaml",
        "--seed",
        "1",
        "2",
        "--log-dir",
        str(tmp_path / "runs"),
    ]
    proc = run_cli("eqsb3.train", [*args, *sets(*TINY)], Path(__file__).resolve().parents[1])
    assert proc.returncode == 0, proc.stderr
    dirs = run_dirs(tmp_path / "runs")
    assert [d.name.split("_")[1] for d in dirs] == ["seed1", "seed2"]
    for run_dir in dirs:
        status = check_run_folder(run_dir, trials=6, eval_trials=[2, 4, 6])
        assert status["n_basis"] == 16  # rectangular, no unification
        assert not (run_dir / "unification.npz").exists()
        tags = scalar_tags(run_dir)
        assert set(tags) >= COMMON_TAGS | EQ_TAGS
        assert "eq/merges" not in tags
    assert "basis functions: 16" in proc.stdout
    assert proc.stdout.count("completed: 6 trials") == 2


def test_dqn_run(tmp_path: Path) -> None:
    extra = sets(
        "algo.kwargs.learning_starts=10",
        "algo.kwargs.buffer_size=1000",
        "algo.kwargs.target_update_interval=20",
        "algo.policy_kwargs.net_arch=[16]",
    )
    proc = run_cli(
        "eqsb3.train", ["--config", "ball_dqn", "--log-dir", str(tmp_path), *sets(*TINY), *extra], tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    (run_dir,) = run_dirs(tmp_path)
    assert run_dir.name.startswith("dqn_seed0_")
    status = check_run_folder(run_dir, trials=6, eval_trials=[2, 4, 6])
    assert status["n_basis"] is None
    tags = scalar_tags(run_dir)
    assert set(tags) >= COMMON_TAGS
    assert not any(tag.startswith("eq/") for tag in tags)


def test_ppo_run(tmp_path: Path) -> None:
    extra = sets(
        "algo.name=ppo",
        "algo.policy=null",
        "algo.kwargs={n_steps: 32, batch_size: 16, n_epochs: 1}",
        "algo.policy_kwargs={net_arch: [16]}",
        "callbacks.unification.enabled=false",
        "callbacks.growth.enabled=false",
    )
    proc = run_cli(
        "eqsb3.train", ["--config", "ball_eq", "--log-dir", str(tmp_path), *sets(*TINY), *extra], tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    (run_dir,) = run_dirs(tmp_path)
    assert run_dir.name.startswith("ppo_seed0_")
    check_run_folder(run_dir, trials=6, eval_trials=[2, 4, 6])
    assert set(scalar_tags(run_dir)) >= COMMON_TAGS
    assert yaml.safe_load((run_dir / "config.yaml").read_text())["algo"]["policy"] == "MlpPolicy"


# ----------------------------------------------------------------------------- resume
def test_resume_from_a_checkpoint(eq_run: Path, tmp_path: Path) -> None:
    checkpoint = sorted(
        (eq_run / "checkpoints").glob("model_*_steps.zip"), key=lambda p: int(p.stem.split("_")[1])
    )[0]
    at = json.loads(checkpoint.with_suffix(".json").read_text())
    proc = run_cli(
        "eqsb3.train",
        ["--resume", str(checkpoint), "--log-dir", str(tmp_path), *sets("budget.n_episodes=9")],
        tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    (run_dir,) = run_dirs(tmp_path)
    assert run_dir.parent.name == "ball_eq"  # the config came from the checkpoint's run
    status = json.loads((run_dir / "status.json").read_text())
    assert status["status"] == "completed"
    assert status["resumed_from"] == str(checkpoint.resolve())
    assert status["trials"] == 9
    assert status["timesteps"] > at["timesteps"] == status["timesteps_at_start"]
    rows = read_evaluations(run_dir / "evaluations.csv")
    assert all(r["trials"] > at["trials"] for r in rows)
    assert all(r["timesteps"] > at["timesteps"] for r in rows)
    tags = scalar_tags(run_dir)
    assert min(step for step, _ in tags["rollout/ep_len_mean"]) > at["timesteps"]  # the x axis continues
    config = yaml.safe_load((run_dir / "config.yaml").read_text())
    assert config["resume"] == str(checkpoint.resolve())


def test_resume_restores_the_unification_state(eq_run: Path, tmp_path: Path) -> None:
    from eqsb3.config import check_config
    from eqsb3.train import build_callbacks, build_model, make_env

    checkpoint = sorted((eq_run / "checkpoints").glob("model_*_steps.zip"))[0]
    config = check_config(load_config(None, resume=str(checkpoint)))
    env = make_env(config, 0)
    model, trials = build_model(config, env, 0)
    assert trials == json.loads(checkpoint.with_suffix(".json").read_text())["trials"]
    _, named = build_callbacks(config, tmp_path, trials, checkpoint)
    saved = np.load(
        checkpoint.with_name(checkpoint.name.replace("model_", "model_unification_")).with_suffix(".npz")
    )
    assert np.array_equal(named["unification"].S, saved["S"])
    assert named["unification"].S.shape == (model.policy.n_basis, model.policy.n_basis)
    env.close()


# ----------------------------------------------------------------------------- Ctrl-C
def start_endless_training(
    log_dir: Path, cwd: Path, *overrides: str, new_session: bool = False
) -> subprocess.Popen[str]:
    """``python -m eqsb3.train`` on ball_eq with a budget it never reaches, in the background
    (``new_session``: in a process group of its own, as a terminal's foreground job)."""
    args = [
        *("--config", "ball_eq", "--log-dir", str(log_dir)),
        *sets("budget.n_episodes=null", "budget.n_timesteps=100000000", "logging.progress_bar=false"),
        *sets(*overrides),
    ]
    return subprocess.Popen(
        [sys.executable, "-m", "eqsb3.train", *args],
        cwd=cwd,
        env=cli_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=new_session,
    )


def test_sigint_saves_a_loadable_model_and_exits_130(tmp_path: Path) -> None:
    proc = start_endless_training(
        tmp_path, tmp_path, "callbacks.evaluation.at_trials=null", "callbacks.checkpoint.enabled=false"
    )
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()  # printed just before learn() starts
        assert "training eq" in line, line + proc.stderr.read()  # type: ignore[union-attr]
        (run_dir,) = run_dirs(tmp_path)
        events = list(run_dir.glob("events.out.tfevents.*"))
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (events and events[0].stat().st_size > 200):
            time.sleep(0.1)  # wait until training has logged something
            events = list(run_dir.glob("events.out.tfevents.*"))
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    status = json.loads((run_dir / "status.json").read_text())
    assert status["status"] == "interrupted"
    assert status["timesteps"] > 0
    assert "interrupted" in out
    config = load_config(str(run_dir / "config.yaml"))
    model = resolve_algorithm(config.algo.name).load(run_dir / "model.zip")
    assert model.num_timesteps == status["timesteps"]
    assert (run_dir / "unification.npz").is_file()


# ----------------------------------------------------------------------------- progress bar
class Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_settings(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    from stable_baselines3.common import callbacks as sb3_callbacks

    monkeypatch.delenv("CI", raising=False)
    monkeypatch.setattr(sb3_callbacks, "tqdm", object())  # as if tqdm and rich were installed
    assert want_progress_bar(False, Tty()) is False
    assert want_progress_bar("auto", io.StringIO()) is False  # not a terminal
    assert want_progress_bar("auto", Tty()) is True
    assert want_progress_bar(True, io.StringIO()) is True
    monkeypatch.setenv("CI", "true")
    assert want_progress_bar("auto", Tty()) is False
    monkeypatch.setattr(sb3_callbacks, "tqdm", None)
    assert want_progress_bar(True, Tty()) is False
    assert "needs tqdm and rich" in capsys.readouterr().err


def test_trial_progress_bar_counts_trials(monkeypatch: pytest.MonkeyPatch) -> None:
    from stable_baselines3.common import callbacks as sb3_callbacks
    from stable_baselines3.common.env_util import make_vec_env

    from eqsb3 import EQ
    from eqsb3.callbacks import StopTrainingOnMaxTrials, TrialProgressBarCallback

    class FakeBar:
        def __init__(self, total: int, unit: str) -> None:
            self.total, self.n = total, 0

        def update(self, n: int) -> None:
            self.n += n

        def refresh(self) -> None: ...

        def close(self) -> None: ...

    monkeypatch.setattr(sb3_callbacks, "tqdm", FakeBar)
    env = make_vec_env("eqsb3/BallChase-v0", env_kwargs={"max_episode_steps": 10})
    model = EQ("RBFPolicy", env, policy_kwargs={"grid": [2, 2]}, seed=0)
    bar = TrialProgressBarCallback(4)
    model.learn(1000, callback=[bar, StopTrainingOnMaxTrials(4)])
    assert bar.pbar.total == 4 and bar.pbar.n == 4


def test_a_ctrl_c_during_a_checkpoint_waits_for_it() -> None:
    from eqsb3.io import deferred_sigint

    done = []
    # Python's own handler, also where the shell ignores SIGINT (a background job: pytest &)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt), deferred_sigint():
            signal.raise_signal(signal.SIGINT)
            done.append("still saving")
        assert done == ["still saving"]
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, previous)


def test_resume_picks_the_newest_complete_checkpoint(tmp_path: Path) -> None:
    from eqsb3.config import resolve_resume

    checkpoints = tmp_path / "checkpoints"
    checkpoints.mkdir()
    for steps in (100, 2000, 30000):
        (checkpoints / f"model_{steps}_steps.zip").write_bytes(b"")
    for steps in (100, 2000):  # the 30000 one has no .json: it was cut short
        (checkpoints / f"model_{steps}_steps.json").write_text("{}")
    assert resolve_resume(str(tmp_path)) == checkpoints / "model_2000_steps.zip"


def test_kill_9_mid_run_then_resume_from_the_last_checkpoint(tmp_path: Path) -> None:
    proc = start_endless_training(
        tmp_path / "a", tmp_path, "callbacks.evaluation.enabled=false", "callbacks.checkpoint.save_freq=1000"
    )
    try:
        deadline = time.monotonic() + 120
        done: list[Path] = []
        while time.monotonic() < deadline and len(done) < 3 and proc.poll() is None:
            time.sleep(0.05)
            done = list(tmp_path.glob("a/ball_eq/*/checkpoints/model_*_steps.json"))
        assert len(done) >= 3, proc.stderr.read() if proc.poll() is not None else "no checkpoints"  # type: ignore[union-attr]
        proc.kill()  # SIGKILL: no handler runs, nothing is saved on the way out
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    (run_dir,) = run_dirs(tmp_path / "a")
    assert json.loads((run_dir / "status.json").read_text())["status"] == "running"  # it never finished
    assert not (run_dir / "model.zip").exists()
    complete = sorted(
        (p.with_suffix(".zip") for p in (run_dir / "checkpoints").glob("model_*_steps.json")),
        key=lambda p: int(p.stem.split("_")[1]),
    )
    at = json.loads(complete[-1].with_suffix(".json").read_text())
    steps = at["timesteps"] + 3000
    resumed = run_cli(
        "eqsb3.train",
        ["--resume", str(run_dir), "--log-dir", str(tmp_path / "b"), *sets(f"budget.n_timesteps={steps}")],
        tmp_path,
    )
    assert resumed.returncode == 0, resumed.stderr
    (again,) = run_dirs(tmp_path / "b")
    status = json.loads((again / "status.json").read_text())
    assert status["status"] == "completed" and status["timesteps"] == steps
    from eqsb3.config import resolve_resume

    assert resolve_resume(str(run_dir)) == complete[-1]  # the newest complete checkpoint
    progress = (again / "progress.csv").read_text().splitlines()
    column = progress[0].split(",").index("time/total_timesteps")
    first = int(float(progress[1].split(",")[column]))
    assert at["timesteps"] < first <= at["timesteps"] + 1000  # counting on from the checkpoint
    assert status["trials"] >= at["trials"]


def test_ctrl_c_to_the_process_group_with_subprocess_envs(tmp_path: Path) -> None:
    """A terminal's Ctrl-C reaches the workers too: they ignore it, the trainer stops cleanly."""
    import os

    proc = start_endless_training(
        tmp_path,
        tmp_path,
        "env.vec_env=subproc",
        "env.n_envs=2",
        "callbacks.evaluation.enabled=false",
        "callbacks.checkpoint.enabled=false",
        new_session=True,
    )
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()  # printed just before learn() starts
        assert "training eq" in line, line + proc.stderr.read()  # type: ignore[union-attr]
        (run_dir,) = run_dirs(tmp_path)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (run_dir / "progress.csv").stat().st_size:
            time.sleep(0.1)  # wait until training has logged something
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=120)
        assert "interrupted" in out
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    status = json.loads((run_dir / "status.json").read_text())
    assert status["status"] == "interrupted" and status["timesteps"] > 0
    model = resolve_algorithm("eq").load(run_dir / "model.zip")
    assert model.num_timesteps == status["timesteps"]


# ----------------------------------------------------------------------------- VecNormalize (env.normalize)
NORMALIZED = (  # RL Zoo's PPO on MountainCar (normalize: true), 4 rollouts of 16 x 16 steps
    "budget.n_timesteps=1024",
    "callbacks.checkpoint.save_freq=512",
    "callbacks.evaluation.every_steps=null",  # only the final evaluation
    "callbacks.evaluation.n_episodes=2",
    "callbacks.evaluation.n_envs=1",
    "logging.progress_bar=false",
    "logging.tensorboard=false",
)


def spy_on_predict(monkeypatch: pytest.MonkeyPatch) -> list[tuple[np.ndarray, np.ndarray]]:
    """Record (observation, action) of every ``PPO.predict`` call (evaluation's only: PPO's
    rollouts call the policy itself)."""
    from stable_baselines3 import PPO

    calls: list[tuple[np.ndarray, np.ndarray]] = []
    predict = PPO.predict

    def spy(self, observation, *args, **kwargs):  # type: ignore[no-untyped-def]
        action, state = predict(self, observation, *args, **kwargs)
        calls.append((np.array(observation), np.array(action)))
        return action, state

    monkeypatch.setattr(PPO, "predict", spy)
    return calls


def replay_normalized(calls: list[tuple[np.ndarray, np.ndarray]], seed: int, stats_path: Path) -> np.ndarray:
    """The observations a frozen VecNormalize with the saved statistics should show along the
    recorded actions, by hand: ``clip((obs - mean) / sqrt(var + eps), -10, 10)`` of MountainCar's
    own observations (reset with ``seed``, then unseeded resets as a VecEnv's)."""
    import pickle

    import gymnasium as gym

    with stats_path.open("rb") as fh:
        stats = pickle.load(fh)
    env = gym.make("MountainCar-v0")
    raw, _ = env.reset(seed=seed)
    expected = []
    for _, action in calls:
        expected.append(raw)
        raw, _, terminated, truncated, _ = env.step(int(action[0]))
        if terminated or truncated:
            raw, _ = env.reset()
    normalized = (np.array(expected) - stats.obs_rms.mean) / np.sqrt(stats.obs_rms.var + 1e-8)
    return np.clip(normalized, -10.0, 10.0)


def test_vecnormalize_is_saved_evaluated_with_resumed_and_enjoyed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import pickle

    from eqsb3 import enjoy, train

    calls = spy_on_predict(monkeypatch)
    assert (
        train.main(["--config", "mountaincar_ppo", "--log-dir", str(tmp_path / "a"), *sets(*NORMALIZED)]) == 0
    )
    (run_dir,) = run_dirs(tmp_path / "a")
    status = json.loads((run_dir / "status.json").read_text())

    def count(path: Path) -> float:
        with path.open("rb") as fh:
            return float(pickle.load(fh).obs_rms.count)

    # the training statistics: every observation of 16 envs (first reset + one per step) and SB3's 1e-4
    assert count(run_dir / "vecnormalize.pkl") == pytest.approx(1e-4 + 16 + 1024)
    checkpoints = sorted((run_dir / "checkpoints").glob("model_*_steps.zip"))
    assert [c.name for c in checkpoints] == ["model_512_steps.zip"]  # the next is due at a rollout start
    assert count(run_dir / "checkpoints" / "model_vecnormalize_512_steps.pkl") == pytest.approx(
        1e-4 + 16 + 512
    )

    # the final evaluation saw the observations normalized with those statistics, frozen
    expected = replay_normalized(calls, 50000, run_dir / "vecnormalize.pkl")
    np.testing.assert_allclose(np.concatenate([obs for obs, _ in calls]), expected, rtol=1e-5, atol=1e-5)
    assert status["final_evaluation"]["greedy"]["mean_reward"] == -len(calls) / 2  # raw rewards: -1 a step
    assert "mean return after" in capsys.readouterr().out  # MountainCar has no is_success

    # resume: the checkpoint's statistics continue (a fresh VecNormalize would count 16 + 512 + 1e-4)
    calls.clear()
    resume = [
        "--resume",
        str(run_dir / "checkpoints" / "model_512_steps.zip"),
        "--log-dir",
        str(tmp_path / "b"),
    ]
    assert train.main([*resume, *sets("budget.n_timesteps=1024")]) == 0
    (resumed,) = run_dirs(tmp_path / "b")
    assert count(resumed / "vecnormalize.pkl") == pytest.approx(1e-4 + 16 + 512 + 16 + 512)

    # enjoy: the statistics beside the model file (here a checkpoint's), frozen
    calls.clear()
    model = str(run_dir / "checkpoints" / "model_512_steps.zip")
    assert enjoy.main(["--run", str(run_dir), "--model", model, "--episodes", "1", "--seed", "7"]) == 0
    expected = replay_normalized(calls, 7, run_dir / "checkpoints" / "model_vecnormalize_512_steps.pkl")
    np.testing.assert_allclose(np.concatenate([obs for obs, _ in calls]), expected, rtol=1e-5, atol=1e-5)
    (run_dir / "checkpoints" / "model_vecnormalize_512_steps.pkl").unlink()
    assert enjoy.main(["--run", str(run_dir), "--model", model]) == 2
    assert "--model: expected the VecNormalize statistics" in capsys.readouterr().err
    assert train.main(["--resume", model, "--log-dir", str(tmp_path / "c")]) == 2
    assert "resume: expected the VecNormalize statistics of the checkpoint" in capsys.readouterr().err
    assert run_dirs(tmp_path / "c") == []

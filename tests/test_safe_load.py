"""``EQ.load`` never runs code from the file; damaged model files give one line, exit 2."""

from __future__ import annotations

import base64
import io
import json
import shutil
import struct
import zipfile
from pathlib import Path

import cloudpickle
import numpy as np
import pytest
import torch as th
from conftest import run_cli
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.utils import LinearSchedule
from toy_envs import make_walk

from eqsb3 import EQ
from eqsb3.serialization import ModelFileError


class Payload:
    """Unpickling this writes a marker file: the trace that code from the file ran."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple:
        return (exec, (f"open({str(self.marker)!r}, 'w').write('ran')",))


def saved_model(tmp_path: Path, **kwargs: object) -> tuple[EQ, Path]:
    env = make_vec_env(lambda: make_walk(goal=0.6), n_envs=2, seed=0)
    model = EQ("RBFPolicy", env, policy_kwargs=dict(grid=(3, 3), normalize_output=True), seed=0, **kwargs)  # type: ignore[arg-type]
    model.learn(600)
    path = tmp_path / "eq.zip"
    model.save(path)
    return model, path


def rewrite(path: Path, out: Path, data: dict | None = None, members: dict[str, bytes] | None = None) -> Path:
    """A copy of a model zip with its ``data`` and/or other members replaced."""
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(out, "w") as dst:
        for name in src.namelist():
            content = src.read(name)
            if name == "data" and data is not None:
                content = json.dumps(data).encode()
            if members and name in members:
                content = members[name]
            dst.writestr(name, content)
    return out


def read_data(path: Path) -> dict:
    with zipfile.ZipFile(path) as archive:
        return json.loads(archive.read("data"))


def pickled(obj: object) -> dict:
    """A field as SB3's save writes a non-JSON object: a cloudpickle payload."""
    return {":type:": str(type(obj)), ":serialized:": base64.b64encode(cloudpickle.dumps(obj)).decode()}


def same_policy(a: EQ, b: EQ) -> None:
    obs = np.random.default_rng(0).uniform(0, 1, size=(50, 2))
    np.testing.assert_array_equal(a.policy.q_values(obs), b.policy.q_values(obs))
    np.testing.assert_array_equal(a.policy.action_probabilities(obs), b.policy.action_probabilities(obs))


def test_the_saved_zip_holds_no_pickle_and_loads_without_unpickling(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    model, path = saved_model(tmp_path, learning_rate=LinearSchedule(0.5, 0.1, 0.5))
    data = read_data(path)
    assert not [key for key, value in data.items() if isinstance(value, dict) and ":serialized:" in value]
    assert data["observation_space"]["low"] == [0.0, 0.0] and data["action_space"]["n"] == 5
    assert data["policy_class"]["name"] == "RBFPolicy" and "lr_schedule" not in data

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("something was unpickled")

    monkeypatch.setattr(cloudpickle, "loads", refuse)
    loaded = EQ.load(path)
    same_policy(model, loaded)
    assert loaded.observation_space == model.observation_space and loaded.action_space == model.action_space
    assert isinstance(loaded.learning_rate, LinearSchedule)
    for progress in (1.0, 0.8, 0.5, 0.0):
        assert loaded.lr_schedule(progress) == model.lr_schedule(progress)


def test_a_temperature_schedule_is_saved_as_json_and_loads_where_training_left_it(tmp_path: Path) -> None:
    model, path = saved_model(tmp_path, temperature=LinearSchedule(1.0, 0.2, 1.0))
    data = read_data(path)  # 600 of 600 steps done: progress remaining 0, T at its end
    assert data["temperature"] == {":eqsb3:": "LinearSchedule", "start": 1.0, "end": 0.2, "end_fraction": 1.0}
    loaded = EQ.load(path)  # no allow_pickle: nothing to unpickle
    assert isinstance(loaded.temperature, LinearSchedule)
    assert loaded.policy.temperature == model.policy.temperature == pytest.approx(0.2, rel=1e-12)
    same_policy(model, loaded)  # the Boltzmann rule (eq. 27) at that T, as the saved model's
    # a fresh model of the same schedule starts at 1.0; saved after 150 of 600 steps: 1 - 0.8 x 0.25
    env = make_vec_env(lambda: make_walk(goal=0.6), n_envs=2, seed=0)
    early = EQ("RBFPolicy", env, temperature=LinearSchedule(1.0, 0.2, 1.0), seed=0)
    assert early.policy.temperature == 1.0
    early.learn(600, callback=lambda locals_, _: locals_["self"].num_timesteps < 150)
    assert early.policy.temperature == pytest.approx(0.8, rel=1e-12)
    early.save(tmp_path / "early.zip")
    assert EQ.load(tmp_path / "early.zip").policy.temperature == pytest.approx(0.8, rel=1e-12)


@pytest.mark.parametrize(
    "field",
    ["policy_class", "observation_space", "action_space", "lr_schedule", "learning_rate", "gamma", "extra"],
)
def test_a_payload_planted_in_a_field_never_runs(field: str, tmp_path: Path) -> None:
    _, path = saved_model(tmp_path)
    marker = tmp_path / "payload-ran"
    data = read_data(path)
    data[field] = pickled(Payload(marker))
    planted = rewrite(path, tmp_path / "planted.zip", data=data)
    assert b"exec" in base64.b64decode(data[field][":serialized:"])  # the payload is really there
    if field == "lr_schedule":
        # an older file's schedule is never read: it is rebuilt from learning_rate
        EQ.load(planted)
    else:
        with pytest.raises(ModelFileError) as info:
            EQ.load(planted)
        message = str(info.value)
        assert "\n" not in message and message.startswith(str(planted)) and repr(field) in message
        assert "allow_pickle=True" in message
    assert not marker.exists()


def test_a_payload_planted_in_the_tensor_file_never_runs(tmp_path: Path) -> None:
    _, path = saved_model(tmp_path)
    marker = tmp_path / "payload-ran"
    buffer = io.BytesIO()
    th.save({"weights": Payload(marker)}, buffer)
    planted = rewrite(path, tmp_path / "planted.zip", members={"policy.pth": buffer.getvalue()})
    with pytest.raises(ModelFileError, match=r"policy\.pth is not a plain tensor file") as info:
        EQ.load(planted)
    assert "\n" not in str(info.value)
    assert not marker.exists()


def test_a_model_in_sb3_format_loads_only_when_allowed(tmp_path: Path) -> None:
    model, _ = saved_model(tmp_path)
    sb3_file = tmp_path / "sb3.zip"
    BaseAlgorithm.save(model, sb3_file)  # SB3's own save: spaces, schedule, class pickled
    assert ":serialized:" in read_data(sb3_file)["observation_space"]
    with pytest.raises(ModelFileError, match="is a pickle"):
        EQ.load(sb3_file)
    same_policy(model, EQ.load(sb3_file, allow_pickle=True))
    # custom_objects stand in for the pickled fields without unpickling them
    env = make_walk()
    custom = {
        "policy_class": model.policy_class,
        "observation_space": env.observation_space,
        "action_space": env.action_space,
    }
    same_policy(model, EQ.load(sb3_file, custom_objects=custom))


def test_a_custom_learning_rate_callable_is_pickled_with_a_warning(tmp_path: Path) -> None:
    with pytest.warns(UserWarning, match="custom callable"):
        _, path = saved_model(tmp_path, learning_rate=lambda progress: 0.1 * progress)
    with pytest.raises(ModelFileError, match="'learning_rate' is a pickle"):
        EQ.load(path)
    assert EQ.load(path, allow_pickle=True).lr_schedule(0.5) == pytest.approx(0.05)


def test_a_policy_class_outside_the_imported_modules_is_refused(tmp_path: Path) -> None:
    _, path = saved_model(tmp_path)
    data = read_data(path)
    data["policy_class"]["name"] = "os:system"
    with pytest.raises(ModelFileError, match="'policy_class' has a bad description"):
        EQ.load(rewrite(path, tmp_path / "bad.zip", data=data))


def damaged_copies(path: Path, folder: Path) -> dict[str, Path]:
    raw = path.read_bytes()
    truncated = folder / "truncated.zip"
    truncated.write_bytes(raw[: len(raw) // 2])
    corrupted = folder / "corrupted.zip"
    flipped = bytearray(raw)
    with zipfile.ZipFile(path) as archive:
        info = archive.getinfo("policy.pth")
    name_len, extra_len = struct.unpack("<HH", raw[info.header_offset + 26 : info.header_offset + 30])
    offset = info.header_offset + 30 + name_len + extra_len + info.compress_size // 2  # in its bytes
    flipped[offset] ^= 0xFF
    corrupted.write_bytes(bytes(flipped))
    garbage = folder / "garbage.zip"
    garbage.write_text("not a zip")
    return {"truncated": truncated, "corrupted": corrupted, "garbage": garbage}


def test_damaged_files_give_one_line_naming_the_file(tmp_path: Path) -> None:
    _, path = saved_model(tmp_path)
    for kind, damaged in damaged_copies(path, tmp_path).items():
        with pytest.raises(ModelFileError) as info:
            EQ.load(damaged)
        message = str(info.value)
        assert message.startswith(str(damaged)) and "\n" not in message, (kind, message)


def test_damaged_model_through_enjoy_and_resume_exit_2(eq_run: Path, tmp_path: Path) -> None:
    model = eq_run / "model.zip"
    for kind, damaged in damaged_copies(model, tmp_path).items():
        proc = run_cli(
            "eqsb3.enjoy", ["--run", str(eq_run), "--model", str(damaged), "--episodes", "1"], tmp_path
        )
        assert proc.returncode == 2, (kind, proc.stderr)
        (line,) = proc.stderr.strip().splitlines()
        assert line.startswith("eqsb3.enjoy: error:") and str(damaged) in line
    # a damaged checkpoint (and its sidecars), through --resume
    checkpoint = sorted((eq_run / "checkpoints").glob("model_*_steps.zip"))[0]
    for name, content in [
        (checkpoint.name, checkpoint.read_bytes()[:100]),
        (checkpoint.with_suffix(".json").name, b'{"trials": '),
        (checkpoint.name.replace("model_", "model_unification_").replace(".zip", ".npz"), b"PK\x03\x04 junk"),
    ]:
        run_copy = tmp_path / f"run_{len(name)}_{name[:12]}"
        if not run_copy.exists():
            shutil.copytree(eq_run, run_copy)
        target = run_copy / "checkpoints" / name
        target.write_bytes(content)
        resume_from = run_copy / "checkpoints" / checkpoint.name
        proc = run_cli(
            "eqsb3.train", ["--resume", str(resume_from), "--log-dir", str(tmp_path / "out")], tmp_path
        )
        assert proc.returncode == 2, (name, proc.stderr)
        (line,) = proc.stderr.strip().splitlines()
        assert line.startswith("eqsb3.train: error: resume:") and str(target) in line, line
    assert not (tmp_path / "out").exists() or not list((tmp_path / "out").glob("*/*"))


def test_a_policy_file_loads_without_unpickling(tmp_path: Path) -> None:
    model, _ = saved_model(tmp_path)
    model.policy.save(str(tmp_path / "policy.pth"))
    th.load(tmp_path / "policy.pth", weights_only=True)  # plain tensors, numbers and strings
    loaded = type(model.policy).load(str(tmp_path / "policy.pth"))
    obs = np.random.default_rng(0).uniform(0, 1, size=(50, 2))
    np.testing.assert_array_equal(loaded.q_values(obs), model.policy.q_values(obs))
    # SB3's own policy file pickles the spaces: refused, and the payload never runs
    marker = tmp_path / "payload-ran"
    th.save(
        {"state_dict": model.policy.state_dict(), "data": {"observation_space": Payload(marker)}},
        tmp_path / "evil.pth",
    )
    with pytest.raises(ModelFileError, match=r"evil\.pth: not a readable RBFPolicy file"):
        type(model.policy).load(str(tmp_path / "evil.pth"))
    assert not marker.exists()

"""The config schema: shipped configs, --set overrides, and every validation error path."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import pytest
import yaml
from conftest import REPO, run_cli, run_dirs, sets

from eqsb3.config import (
    Config,
    ConfigError,
    algo_kwargs,
    apply_overrides,
    check_config,
    dump_config,
    find_config,
    from_dict,
    load_config,
    packaged_configs,
    resolve_algorithm,
    vec_normalize_kwargs,
)

SHIPPED = (
    "ball_eq",
    "ball_eq_paper",
    "ball_qlearning",
    "ball_dqn",
    "goalie_eq",
    "goalie_eq_paper",
    "goalie_qlearning",
    "goalie_dqn",
    *(
        f"{task}_{algo}"
        for task in ("mountaincar", "cartpole", "acrobot")
        for algo in ("eq", "dqn", "qrdqn", "ppo")
    ),
)


def error_of(fn, *args, **kwargs) -> str:
    """The one-line message of the ConfigError ``fn`` raises."""
    with pytest.raises(ConfigError) as info:
        fn(*args, **kwargs)
    text = str(info.value)
    assert "\n" not in text
    return text


# ----------------------------------------------------------------------------- shipped configs
def test_shipped_configs_are_packaged_and_linked_from_configs() -> None:
    packaged = packaged_configs()
    assert set(SHIPPED) <= set(packaged)
    for name in SHIPPED:
        top = REPO / "configs" / f"{name}.yaml"
        assert top.read_bytes() == packaged[name].read_bytes(), (
            f"configs/{name}.yaml differs from the package's"
        )


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_configs_pass_every_check(name: str) -> None:
    config = check_config(load_config(name))
    assert config.name == name
    assert config.algo.policy is not None


def test_default_config_is_ball_eq_with_the_papers_parameters() -> None:
    config = load_config(None)
    assert config.name == "ball_eq"
    assert config.env.id == "eqsb3/BallChase-v0"
    assert config.algo.name == "eq"
    # the paper's gamma; alpha and T chosen by the self-organization screen (README, "Self-organization")
    # alpha decays linearly to 0 over the 15k-step budget (screen_ball15-16), RL Zoo's lin_<x> string
    assert config.algo.kwargs == {"learning_rate": "lin_1.25", "gamma": 0.99, "temperature": 0.01}
    assert config.algo.policy_kwargs["basis"] == "gaussian"
    assert config.algo.policy_kwargs["grid"] == [5, 2]  # a coarse start (the grid screen, README)
    uni = config.callbacks.unification
    assert (uni.enabled, uni.b, uni.beta, uni.threshold) == (True, 0.5, 0.05, 0.2)
    # the size is the criterion's: no floor; scale-free similarity and counter; growth
    assert uni.min_basis == 1 and uni.gap_temperature is not None and uni.count_on == "episode"
    assert config.callbacks.growth.enabled is True
    assert config.algo.policy_kwargs["normalize_output"] is True
    assert config.algo.policy_kwargs["initial_value"] == 1.0
    assert (config.budget.n_episodes, config.budget.n_timesteps) == (400, 15_000)


def test_qlearning_is_eq_with_a_rectangular_basis_and_no_unification() -> None:
    config = load_config("ball_qlearning")
    assert config.algo.name == "eq"
    assert config.algo.policy_kwargs["basis"] == "rectangular"
    assert config.callbacks.unification.enabled is False


def test_config_by_path_takes_the_file_stem_as_name(tmp_path: Path) -> None:
    path = tmp_path / "my_run.yaml"
    path.write_text("algo: {name: dqn}\n")
    config = load_config(str(path))
    assert config.name == "my_run"
    assert config.algo.name == "dqn"


def test_dump_reads_back_equal() -> None:
    for name in SHIPPED:
        config = check_config(load_config(name))
        assert from_dict(yaml.safe_load(dump_config(config, header="a\nb"))) == config


def test_empty_file_takes_the_defaults(tmp_path: Path) -> None:
    path = tmp_path / "empty.yaml"
    path.write_text("")
    assert load_config(str(path)) == Config(name="empty")


# ----------------------------------------------------------------------------- --set
def test_set_nested_keys_with_yaml_types() -> None:
    config = load_config(
        "ball_eq",
        overrides=[
            "env.n_envs=3",
            "algo.kwargs.learning_rate=0.5",
            "algo.policy_kwargs.grid=[2, 3]",
            "callbacks.unification.enabled=false",
            "callbacks.evaluation.at_trials=null",
            "budget.n_timesteps=1000",
            "logging.progress_bar=off",
            "env.kwargs.fov_deg=120",
            "name=other",
        ],
    )
    assert config.env.n_envs == 3
    assert config.algo.kwargs["learning_rate"] == 0.5
    assert config.algo.kwargs["gamma"] == 0.99  # the rest of the mapping stays
    assert config.algo.policy_kwargs["grid"] == [2, 3]
    assert config.callbacks.unification.enabled is False
    assert config.callbacks.evaluation.at_trials is None
    assert config.budget.n_timesteps == 1000
    assert config.logging.progress_bar is False  # YAML: off is false
    assert config.env.kwargs == {"fov_deg": 120}
    assert config.name == "other"


def test_set_int_for_float_and_later_wins() -> None:
    config = load_config("ball_eq", overrides=["callbacks.unification.a=2", "callbacks.unification.a=3.5"])
    assert config.callbacks.unification.a == 3.5
    config = load_config("ball_eq", overrides=["callbacks.unification.a=2"])
    assert isinstance(config.callbacks.unification.a, float)


def test_set_replaces_a_whole_mapping() -> None:
    config = load_config("ball_eq", overrides=["algo.kwargs={gamma: 0.9}"])
    assert config.algo.kwargs == {"gamma": 0.9}


def test_set_does_not_modify_its_input() -> None:
    data = {"algo": {"name": "eq"}}
    apply_overrides(data, ["algo.name=dqn"])
    assert data == {"algo": {"name": "eq"}}


def test_seed_and_resume_arguments() -> None:
    config = load_config("ball_eq", seeds=[3, 4])
    assert config.seeds == [3, 4]


# ----------------------------------------------------------------------------- structural errors
def test_unknown_key_suggests_the_closest() -> None:
    text = error_of(load_config, "ball_eq", overrides=["algo.nme=dqn"])
    assert text.startswith("algo.nme: unknown key (did you mean 'name'?)")
    text = error_of(from_dict, {"callbacks": {"evaluaton": {}}})
    assert text.startswith("callbacks.evaluaton: unknown key (did you mean 'evaluation'?)")


def test_wrong_types_name_the_key_and_what_was_expected() -> None:
    assert error_of(load_config, "ball_eq", overrides=["env.n_envs=two"]) == (
        "env.n_envs: expected a positive integer, found 'two' (string)"
    )
    assert error_of(load_config, "ball_eq", overrides=["budget.n_episodes=1.5"]) == (
        "budget.n_episodes: expected a positive integer or null, found 1.5 (number)"
    )
    assert error_of(load_config, "ball_eq", overrides=["callbacks.evaluation.at_trials=[10, x]"]).startswith(
        "callbacks.evaluation.at_trials[1]: expected a positive integer"
    )
    assert error_of(load_config, "ball_eq", overrides=["seeds=0"]).startswith("seeds: expected a list")
    assert error_of(load_config, "ball_eq", overrides=["callbacks.evaluation.seed=-1"]) == (
        "callbacks.evaluation.seed: expected an integer >= 0, found -1 (integer)"
    )
    assert from_dict({"callbacks": {"evaluation": {"seed": 0}}}).callbacks.evaluation.seed == 0
    assert error_of(load_config, "ball_eq", overrides=["algo.kwargs=3"]).startswith(
        "algo.kwargs: expected a mapping"
    )
    assert error_of(load_config, "ball_eq", overrides=["callbacks.unification.enabled=maybe"]).startswith(
        "callbacks.unification.enabled: expected true/false"
    )
    assert error_of(from_dict, {"env": None}).startswith("env: expected a mapping, found null")


def test_choices_suggest_the_closest() -> None:
    text = error_of(load_config, "ball_eq", overrides=["env.vec_env=subprc"])
    assert (
        text == "env.vec_env: expected one of 'dummy', 'subproc' (did you mean 'subproc'?), "
        "found 'subprc' (string)"
    )
    assert "did you mean 'stochastic'" in error_of(
        load_config, "ball_eq", overrides=["callbacks.evaluation.rules=[stochastc]"]
    )


def test_ranges() -> None:
    assert error_of(load_config, "ball_eq", overrides=["env.n_envs=0"]).startswith(
        "env.n_envs: expected a positive"
    )
    no_budget = ["budget.n_episodes=null", "budget.n_timesteps=null"]
    assert error_of(load_config, "ball_eq", overrides=no_budget).startswith(
        "budget: expected n_timesteps or n_episodes"
    )
    assert error_of(load_config, "ball_eq", overrides=["seeds=[]"]).startswith("seeds: expected a non-empty")
    assert error_of(
        load_config, "ball_eq", overrides=["callbacks.evaluation.rules=[greedy, greedy]"]
    ).startswith("callbacks.evaluation.rules")
    assert error_of(load_config, "ball_eq", overrides=["name=a/b"]).startswith("name: expected a folder name")


def test_bad_set_syntax() -> None:
    assert error_of(load_config, "ball_eq", overrides=["algo.name"]).startswith("--set: expected KEY=VALUE")
    assert error_of(load_config, "ball_eq", overrides=["=dqn"]).startswith("--set: expected KEY=VALUE")
    assert error_of(load_config, "ball_eq", overrides=["algo..name=dqn"]).startswith(
        "--set: expected KEY=VALUE"
    )
    assert error_of(load_config, "ball_eq", overrides=["algo.name=[dqn"]).startswith(
        "algo.name: expected a YAML value"
    )
    assert error_of(load_config, "ball_eq", overrides=["seeds.first=1"]).startswith(
        "seeds: expected a mapping to set 'first' in"
    )


def test_missing_and_malformed_files(tmp_path: Path) -> None:
    text = error_of(find_config, str(tmp_path / "nope.yaml"))
    assert text.startswith("--config: expected a YAML file or a shipped config name")
    assert error_of(find_config, "ball_qlerning").count("did you mean 'ball_qlearning'") == 1
    bad = tmp_path / "bad.yaml"
    bad.write_text("env: [unclosed\n")
    assert error_of(load_config, str(bad)).startswith("--config: expected valid YAML")
    scalar = tmp_path / "scalar.yaml"
    scalar.write_text("3\n")
    assert error_of(load_config, str(scalar)).startswith("--config: expected a YAML mapping")


# ----------------------------------------------------------------------------- semantic errors
def test_unknown_env_id_suggests_a_registered_one() -> None:
    text = error_of(check_config, load_config("ball_eq", overrides=["env.id=eqsb3/BallChase-v1"]))
    assert text.startswith(
        "env.id: expected a registered Gymnasium env id (did you mean 'eqsb3/BallChase-v0'?)"
    )


def test_bad_env_kwargs() -> None:
    text = error_of(check_config, load_config("ball_eq", overrides=["env.kwargs.no_such_option=1"]))
    assert text.startswith("env.kwargs: expected arguments eqsb3/BallChase-v0 accepts")


def test_unknown_algorithm() -> None:
    text = error_of(check_config, load_config("ball_eq", overrides=["algo.name=dqm"]))
    assert text.startswith(
        "algo.name: expected one of eq, dqn, ppo, a2c, qrdqn or module:Class (did you mean 'dqn'?)"
    )
    text = error_of(resolve_algorithm, "collections:OrderedDict")
    assert (
        text
        == "algo.name: expected an SB3 algorithm class (a BaseAlgorithm), found 'collections:OrderedDict'"
    )
    assert error_of(resolve_algorithm, "no_such_module:X").startswith(
        "algo.name: expected an importable module"
    )
    assert error_of(resolve_algorithm, "stable_baselines3:NoSuch").startswith("algo.name: expected a class")


def test_module_class_and_contrib_algorithms() -> None:
    from stable_baselines3 import A2C

    assert resolve_algorithm("stable_baselines3:A2C") is A2C
    pytest.importorskip("sb3_contrib")
    assert resolve_algorithm("qrdqn").__name__ == "QRDQN"


def test_missing_contrib_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "sb3_contrib", None)  # import fails as if not installed
    text = error_of(resolve_algorithm, "qrdqn")
    assert (
        text == "algo.name: expected sb3_contrib to be installed for 'sb3_contrib:QRDQN': "
        "pip install 'eqsb3[contrib]'"
    )


def test_algorithm_and_policy_kwargs_are_checked_against_signatures() -> None:
    text = error_of(check_config, load_config("ball_eq", overrides=["algo.kwargs.learnin_rate=0.1"]))
    assert (
        text == "algo.kwargs.learnin_rate: expected an argument of EQ (did you mean 'learning_rate'?), "
        "found an unknown one"
    )
    text = error_of(check_config, load_config("ball_eq", overrides=["algo.policy_kwargs.bassis=gaussian"]))
    assert text.startswith(
        "algo.policy_kwargs.bassis: expected an argument of RBFPolicy (did you mean 'basis'?)"
    )
    text = error_of(check_config, load_config("ball_dqn", overrides=["algo.policy_kwargs.net_arc=[8]"]))
    assert "did you mean 'net_arch'" in text
    text = error_of(check_config, load_config("ball_eq", overrides=["algo.kwargs.seed=1"]))
    assert text.startswith("algo.kwargs.seed: expected it in seeds")
    text = error_of(check_config, load_config("ball_eq", overrides=["algo.policy=MlpPolicy"]))
    assert text.startswith("algo.policy: expected one of RBFPolicy or module:Class")


def test_default_policy_is_filled_in() -> None:
    assert check_config(load_config("ball_eq", overrides=["algo.policy=null"])).algo.policy == "RBFPolicy"
    assert check_config(load_config("ball_dqn", overrides=["algo.policy=null"])).algo.policy == "MlpPolicy"


def test_unification_needs_eq_with_gaussians() -> None:
    text = error_of(check_config, load_config("ball_dqn", overrides=["callbacks.unification.enabled=true"]))
    assert (
        text
        == "callbacks.unification.enabled: expected false for algo 'dqn' (unification needs EQ), found true"
    )
    text = error_of(
        check_config, load_config("ball_qlearning", overrides=["callbacks.unification.enabled=true"])
    )
    assert text.startswith(
        "callbacks.unification.enabled: expected false with algo.policy_kwargs.basis 'rectangular'"
    )


def test_zoo_normalize_and_schedules() -> None:
    config = check_config(load_config("mountaincar_ppo"))
    assert vec_normalize_kwargs(config) == {"gamma": 0.99}  # VecNormalize's defaults, the algorithm's gamma
    config = load_config(
        "mountaincar_ppo", overrides=["env.normalize={norm_reward: false}", "algo.kwargs={}"]
    )
    assert vec_normalize_kwargs(config) == {"norm_reward": False}
    assert vec_normalize_kwargs(load_config("cartpole_ppo")) is None
    text = error_of(load_config, "mountaincar_ppo", overrides=["env.normalize=always"])
    assert text.startswith("env.normalize: expected true/false or a mapping, found 'always'")
    conditions = "callbacks.evaluation.conditions={heavy: {goal_velocity: 0.1}}"
    text = error_of(check_config, load_config("mountaincar_ppo", overrides=[conditions]))
    assert text.startswith("callbacks.evaluation.conditions: expected none with env.normalize")
    for value, message in (
        ("gamma=abc", "gamma: expected a number"),
        ("norm_obs=maybe", "norm_obs: expected true"),
    ):
        text = error_of(check_config, load_config("cartpole_ppo", overrides=[f"env.normalize.{value}"]))
        assert text.startswith(f"env.normalize.{message}")
    text = error_of(check_config, load_config("mountaincar_eq", overrides=["env.normalize=true"]))
    assert text.startswith("env.normalize: expected false or {norm_obs: false} with EQ")
    check_config(load_config("mountaincar_eq", overrides=["env.normalize={norm_obs: false}"]))
    kwargs = algo_kwargs(load_config("cartpole_ppo"))  # the Zoo's lin_0.001: 0.001 x progress remaining
    assert [kwargs["learning_rate"](p) for p in (1.0, 0.25, 0.0)] == pytest.approx([0.001, 0.00025, 0.0])
    assert kwargs["clip_range"](0.5) == pytest.approx(0.1)
    assert (
        load_config("cartpole_ppo").algo.kwargs["learning_rate"] == "lin_0.001"
    )  # the config keeps the text
    # lin_<start>_<end>_<fraction>: 0.5 down to 0.02 over the first 30% of the budget, then 0.02
    config = load_config("mountaincar_eq", overrides=["algo.kwargs.learning_rate=lin_0.5_0.02_0.3"])
    rate = algo_kwargs(config)["learning_rate"]
    by_hand = [0.5, 0.5 - 0.48 * 0.15 / 0.3, 0.02, 0.02, 0.02]  # at 0, 15, 30, 31 and 100% of the budget
    assert [rate(p) for p in (1.0, 0.85, 0.7, 0.69, 0.0)] == pytest.approx(by_hand)
    # EQ's temperature (T of eq. 27) takes the same strings: 1 down to 0.1 over the first 10%
    config = load_config("mountaincar_eq", overrides=["algo.kwargs.temperature=lin_1.0_0.1_0.1"])
    temperature = algo_kwargs(check_config(config))["temperature"]
    assert [temperature(p) for p in (1.0, 0.95, 0.9, 0.0)] == pytest.approx([1.0, 0.55, 0.1, 0.1])


def test_resume_path_must_exist(tmp_path: Path) -> None:
    text = error_of(check_config, load_config("ball_eq", resume=str(tmp_path / "none.zip")))
    assert text.startswith("resume: expected a model .zip or a run folder")


# ----------------------------------------------------------------------------- the CLI's error paths
CLI_ERRORS = {
    "unknown key": (
        ["--config", "ball_eq", *sets("algo.learning_rate=0.1")],
        "algo.learning_rate: unknown key",
    ),
    "unknown key in file": (
        ["--config", "{bad_file}"],
        "callbacks.unifcation: unknown key (did you mean 'unification'?)",
    ),
    "wrong type": (
        ["--config", "ball_eq", *sets("budget.n_episodes=many")],
        "budget.n_episodes: expected a positive integer or null",
    ),
    "missing file": (["--config", "no/such/file.yaml"], "--config: expected a YAML file"),
    "unknown env id": (
        ["--config", "ball_eq", *sets("env.id=NoSuchEnv-v0")],
        "env.id: expected a registered",
    ),
    "unknown algorithm": (["--config", "ball_eq", *sets("algo.name=sac2")], "algo.name: expected one of"),
    "bad --set": (["--config", "ball_eq", "--set", "budget.n_episodes"], "--set: expected KEY=VALUE"),
    "rejected by the constructor": (
        ["--config", "ball_eq", *sets("algo.kwargs.temperature=-1")],
        "algo: expected values EQ accepts, found an error: temperature must be > 0",
    ),
    "typo in env.normalize": (
        ["--config", "mountaincar_ppo", *sets("env.normalize={norm_ob: false}")],
        "env.normalize.norm_ob: expected an argument of VecNormalize (did you mean 'norm_obs'?)",
    ),
    "not a schedule": (
        ["--config", "cartpole_ppo", *sets("algo.kwargs.clip_range=lin_fast")],
        "algo.kwargs.clip_range: expected lin_<number> or lin_<start>_<end>_<fraction> (0 < fraction <= 1), "
        "found 'lin_fast'",
    ),
    "a schedule with two numbers": (
        ["--config", "mountaincar_eq", *sets("algo.kwargs.learning_rate=lin_0.5_0.02")],
        "algo.kwargs.learning_rate: expected lin_<number> or lin_<start>_<end>_<fraction>",
    ),
    "an infinite schedule": (
        ["--config", "mountaincar_eq", *sets("algo.kwargs.learning_rate=lin_inf")],
        "algo.kwargs.learning_rate: expected lin_<number> or lin_<start>_<end>_<fraction>",
    ),
    "a schedule ending at no fraction of the budget": (
        ["--config", "mountaincar_eq", *sets("algo.kwargs.learning_rate=lin_0.5_0.02_0")],
        "algo.kwargs.learning_rate: expected lin_<number> or lin_<start>_<end>_<fraction>",
    ),
    "a temperature schedule reaching 0": (
        ["--config", "ball_eq", *sets("algo.kwargs.temperature=lin_0.1")],
        "algo.kwargs.temperature: expected T > 0 (eq. 27) all along, found 'lin_0.1', which reaches 0",
    ),
    "a schedule where a number goes": (
        ["--config", "ball_eq", *sets("algo.kwargs.gamma=lin_0.1")],
        "algo.kwargs.gamma: expected a number, found 'lin_0.1' (string)",
    ),
    "a word where a schedule or number goes": (
        ["--config", "ball_eq", *sets("algo.kwargs.learning_rate=fast")],
        "algo.kwargs.learning_rate: expected a number, found 'fast' (string)",
    ),
    "a wrong type for a baseline's argument": (
        ["--config", "cartpole_dqn", *sets("algo.kwargs.buffer_size=1.5")],
        "algo.kwargs.buffer_size: expected an integer, found 1.5",
    ),
    "rejected by a callback": (
        ["--config", "ball_eq", *sets("callbacks.unification.temperature=-1")],
        "callbacks.unification: expected values UnificationCallback accepts, found an error:",
    ),
}


@pytest.mark.parametrize("case", list(CLI_ERRORS))
def test_cli_config_errors(case: str, tmp_path: Path) -> None:
    args, expected = CLI_ERRORS[case]
    bad_file = tmp_path / "bad.yaml"
    bad_file.write_text("callbacks:\n  unifcation: {enabled: true}\n")
    args = [a.replace("{bad_file}", str(bad_file)) for a in args]
    log_dir = tmp_path / "runs"
    proc = run_cli("eqsb3.train", [*args, "--log-dir", str(log_dir)], tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"eqsb3.train: error: {expected}"), lines[0]
    assert run_dirs(log_dir) == []
    assert proc.stdout == ""


def test_the_documented_schema_is_the_real_one() -> None:
    text = (REPO / "configs" / "README.md").read_text()
    block = text.split("## Every key and its default", 1)[1].split("```yaml\n", 1)[1].split("```", 1)[0]
    assert yaml.safe_load(block) == dataclasses.asdict(Config())

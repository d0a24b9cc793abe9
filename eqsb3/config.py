"""The trainer's config: a schema of dataclasses, YAML loading, ``--set`` overrides and validation.

Every key and its default is a field below (``configs/README.md`` lists them as YAML). Two
stages check a config before anything runs: :func:`load_config` the structure (unknown keys
with a suggestion, types, ranges), :func:`check_config` what needs imports (the env id, the
algorithm, its kwargs against the constructor's signature). Both raise :class:`ConfigError`:
one line, ``<key>: expected ..., found ...``.
"""

from __future__ import annotations

import copy
import importlib.resources
import inspect
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Literal, get_type_hints

import gymnasium as gym
from gymnasium.envs.registration import registry
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.utils import LinearSchedule
from stable_baselines3.common.vec_env import VecNormalize

from eqsb3.eq import EQ
from eqsb3.schema import (
    ConfigError,
    NonNegativeInt,
    PositiveInt,
    apply_overrides,
    build,
    check_folder_name,
    check_seeds,
    convert,
    dump_yaml,
    one_line,
    read_yaml,
    suggest,
)

# Short names of the algorithms the trainer knows; anything else is "module:Class".
ALGORITHMS: dict[str, str] = {
    "eq": "eqsb3.eq:EQ",
    "dqn": "stable_baselines3:DQN",
    "ppo": "stable_baselines3:PPO",
    "a2c": "stable_baselines3:A2C",
    "qrdqn": "sb3_contrib:QRDQN",
}
# Top-level modules that come with an optional extra of eqsb3 (pip install "eqsb3[extra]").
OPTIONAL_EXTRAS: dict[str, str] = {"sb3_contrib": "contrib"}
# Constructor arguments the trainer sets itself; they may not appear in algo.kwargs.
RESERVED_ALGO_KWARGS: dict[str, str] = {
    "policy": "algo.policy",
    "env": "env",
    "seed": "seeds",
    "verbose": "logging.verbose",
    "device": "algo.device",
    "policy_kwargs": "algo.policy_kwargs",
    "tensorboard_log": "logging.tensorboard",
    "_init_setup_model": "nothing (internal)",
}
VARIADIC = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)
DEFAULT_CONFIG = "ball_eq"
SCHEDULE_KWARGS = ("learning_rate", "clip_range", "clip_range_vf", "temperature")  # "lin_..." strings


# ----------------------------------------------------------------------------- schema
@dataclass
class EnvConfig:
    """The training env (evaluation uses the same id and kwargs, with its own seed)."""

    id: str = "eqsb3/BallChase-v0"  #: a registered Gymnasium id; ``"module:Env-v0"`` imports module first
    kwargs: dict[str, Any] = field(default_factory=dict)  #: keyword arguments of ``gymnasium.make``
    n_envs: PositiveInt = 1  #: training envs
    vec_env: Literal["dummy", "subproc"] = "dummy"  #: DummyVecEnv or SubprocVecEnv
    normalize: bool | dict[str, Any] = False  #: RL Zoo's ``normalize``: true or VecNormalize's kwargs


@dataclass
class AlgoConfig:
    """The algorithm and its policy."""

    name: str = "eq"  #: ``eq``, ``dqn``, ``ppo``, ``a2c``, ``qrdqn`` (sb3-contrib) or ``module:Class``
    policy: str | None = None  #: an alias or ``module:Class``; None: RBFPolicy for EQ, MlpPolicy otherwise
    kwargs: dict[str, Any] = field(default_factory=dict)  #: the constructor's (also RL Zoo's "lin_<x>")
    policy_kwargs: dict[str, Any] = field(default_factory=dict)  #: the policy's constructor kwargs
    device: str = "cpu"  #: torch device (the policies are tiny: cpu is the fast choice)
    #: extra text of :func:`~eqsb3.schema.build` for an unknown key (``{key}`` is the key): where it belongs
    unknown_key_hint: ClassVar[str] = " (arguments of the algorithm go under algo.kwargs.{key})"


@dataclass
class BudgetConfig:
    """How long to train: whichever limit comes first. Training stops one step after the last
    trial ends, so that its final transition is learned from."""

    n_timesteps: PositiveInt | None = None  #: env steps, summed over the training envs
    n_episodes: PositiveInt | None = 200  #: trials (episodes summed over the training envs), the paper's unit


@dataclass
class UnificationConfig:
    """EQ's unification stage (:class:`eqsb3.UnificationCallback`); None: the callback's default."""

    enabled: bool = False  #: without it EQ with the rectangular basis is Q-learning
    a: float = 1.0  #: weight of the KL term (eq. 16)
    b: float = 0.5  #: weight of the Mahalanobis term (eq. 16)
    beta: float = 0.1  #: smoothing of the S matrix (eq. 18)
    threshold: float = 0.25  #: unify a pair when S exceeds it (``th``)
    weight_rule: Literal["paper", "preserve"] | None = None  #: ``paper``: eq. 23 as printed
    count_on: Literal["reward", "step", "episode"] = "reward"  #: when S advances (paper: non-zero reward)
    min_basis: PositiveInt = 1  #: never merge below this many basis functions
    temperature: float | None = None  #: ``T`` of the K-L term (eqs. 12-14); None: the policy's
    gap_temperature: float | None = None  #: that ``T`` as a multiple of the mean action-value gap
    value_weight: float = 0.0  #: weight of the value term added to eq. 16 (0: the paper's)
    log_figure: bool = True  #: draw ``eq/basis_allocation`` to TensorBoard


@dataclass
class GrowthConfig:
    """Growth of EQ's basis (:class:`eqsb3.Growth`, run by the unification stage; beyond the paper)."""

    enabled: bool = False  #: insert Gaussians where visited states are poorly covered
    coverage: float = 0.1  #: insert at x when the largest activation there is below it
    error_factor: float = 0.0  #: also require ``|TD error| >`` this x its running RMS (0: off)
    error_beta: float = 0.01  #: smoothing rate of the running mean squared TD error
    max_basis: int | None = None  #: never grow beyond this many functions
    width: float | list[float] | None = None  #: std per axis of a first function; None: from the bounds


@dataclass
class CheckpointConfig:
    """Periodic checkpoints in ``<run>/checkpoints/``."""

    enabled: bool = True
    save_freq: PositiveInt = 10_000  #: env steps (summed over envs) between two checkpoints
    save_replay_buffer: bool = False  #: also save the replay buffer (off-policy algorithms)


@dataclass
class EvaluationConfig:
    """The paper's protocol (:mod:`eqsb3.evaluation`) into ``evaluations.csv``."""

    enabled: bool = True
    #: evaluate after these numbers of trials
    at_trials: list[PositiveInt] | None = field(default_factory=lambda: [10, 20, 30, 40, 50, 100, 150, 200])
    every_steps: PositiveInt | None = None  #: also every this many env steps
    n_episodes: PositiveInt = 100  #: random placements per evaluation (the paper: 1000)
    seed: NonNegativeInt = 12345  #: seeds the placements and the stochastic rule's draws, the same every time
    #: ``greedy`` (``deterministic=True``) and/or ``stochastic`` (for EQ the Boltzmann rule, eq. 27)
    rules: list[Literal["greedy", "stochastic"]] = field(default_factory=lambda: ["greedy", "stochastic"])
    n_envs: PositiveInt = 1  #: evaluation envs stepped together (results depend on it)
    final: bool = True  #: evaluate when training ends, unless that step was just evaluated
    conditions: dict[str, dict[str, Any]] = field(default_factory=dict)  #: robustness: name -> env kwargs


@dataclass
class CallbacksConfig:
    """The callbacks of a run."""

    unification: UnificationConfig = field(default_factory=UnificationConfig)
    growth: GrowthConfig = field(default_factory=GrowthConfig)
    checkpoint: CheckpointConfig = field(default_factory=CheckpointConfig)
    evaluation: EvaluationConfig = field(default_factory=EvaluationConfig)


@dataclass
class LoggingConfig:
    """Logging."""

    tensorboard: bool = True
    progress_bar: bool | Literal["auto"] = "auto"  #: ``auto``: on in a terminal unless ``CI`` is set
    log_interval: PositiveInt = 1  #: dump ``rollout/*`` every this many episodes (off-policy) or rollouts
    verbose: Literal[0, 1, 2] = 0  #: 0: the trainer's lines; 1: also SB3's tables; 2: debug


@dataclass
class Config:
    """A whole training config."""

    name: str | None = None  #: run-folder group under the log dir; None: the config file's stem
    env: EnvConfig = field(default_factory=EnvConfig)
    algo: AlgoConfig = field(default_factory=AlgoConfig)
    budget: BudgetConfig = field(default_factory=BudgetConfig)
    seeds: list[int] = field(default_factory=lambda: [0])  #: one run per seed, one after another
    resume: str | None = None  #: a checkpoint ``.zip`` (or a run folder: its newest) to continue from
    callbacks: CallbacksConfig = field(default_factory=CallbacksConfig)
    logging: LoggingConfig = field(default_factory=LoggingConfig)


def from_dict(data: dict[str, Any], name: str | None = None) -> Config:
    """Build a config from plain data (as ``dataclasses.asdict`` of one, which :func:`dump_config` writes)
    and check its structure and ranges (raises :class:`ConfigError` on an unknown key, a wrong type or a
    value out of range)."""
    config = build(Config, data, "")
    if config.name is None:
        config.name = name or DEFAULT_CONFIG
    # range checks that the types alone cannot express
    check_folder_name("name", config.name)
    if config.budget.n_timesteps is None and config.budget.n_episodes is None:
        raise ConfigError("budget", "expected n_timesteps or n_episodes (or both), found neither")
    check_seeds("seeds", config.seeds)
    rules = config.callbacks.evaluation.rules
    if not rules or len(set(rules)) != len(rules):
        raise ConfigError("callbacks.evaluation.rules", f"expected greedy and/or stochastic, found {rules}")
    beta = config.callbacks.unification.beta
    if not 0.0 <= beta <= 1.0:
        raise ConfigError("callbacks.unification.beta", f"expected a number in [0, 1], found {beta}")
    return config


# ----------------------------------------------------------------------------- files
def packaged_configs() -> dict[str, Path]:
    """The configs shipped inside the package (``eqsb3/configs/*.yaml``; ``configs/`` links to them)."""
    root = importlib.resources.files("eqsb3") / "configs"
    return {Path(p.name).stem: Path(str(p)) for p in root.iterdir() if p.name.endswith((".yaml", ".yml"))}


def find_config(path_or_name: str | None) -> Path:
    """Resolve ``--config``: a YAML file, or a shipped config's name (None: ``ball_eq``)
    (raises :class:`ConfigError` when there is neither)."""
    shipped = packaged_configs()
    path_or_name = DEFAULT_CONFIG if path_or_name is None else path_or_name
    path = Path(path_or_name)
    if path.is_file():
        return path
    if path_or_name in shipped:
        return shipped[path_or_name]
    names = f"({', '.join(sorted(shipped)) or 'none'}){suggest(path.stem, list(shipped))}"
    raise ConfigError(
        "--config",
        f"expected a YAML file or a shipped config name {names}, found no such file {path_or_name!r}",
    )


def load_config(
    path_or_name: str | None = None,
    overrides: Sequence[str] = (),
    seeds: Sequence[int] | None = None,
    resume: str | None = None,
) -> Config:
    """Load a config file (None: ``ball_eq``, or with ``resume`` the config.yaml of the checkpoint's
    run), apply ``--set``, ``--seed`` and ``--resume``, check its structure (raises :class:`ConfigError`)."""
    path = find_config(path_or_name) if path_or_name is not None or resume is None else run_config_of(resume)
    data = read_yaml(path)
    for key, tool in (("configs", "eqsb3.sweep"), ("space", "eqsb3.tune")):
        if key in data:
            raise ConfigError(key, f"expected a training config, found a {tool} config: run python -m {tool}")
    data = apply_overrides(data, overrides)
    if seeds is not None:
        data["seeds"] = list(seeds)
    if resume is not None:
        data["resume"] = resume
    return from_dict(data, name=path.stem)


def dump_config(config: Config, header: str = "") -> str:
    """The config as YAML text that :func:`load_config` reads back to an equal config."""
    return dump_yaml(asdict(config), header)


# ----------------------------------------------------------------------------- resume paths
def resolve_resume(path: str) -> Path:
    """The checkpoint to resume from: a ``.zip``, or a run folder's newest complete checkpoint
    (``checkpoints/*_steps.zip`` with its ``.json``), else its ``model.zip`` (or :class:`ConfigError`)."""
    p = Path(path)
    if p.is_file() and p.suffix == ".zip":
        return p
    if p.is_dir():
        complete = [c for c in (p / "checkpoints").glob("*_steps.zip") if c.with_suffix(".json").is_file()]
        if complete:
            return max(complete, key=lambda c: _steps_of(c.name))
        if (p / "model.zip").is_file():
            return p / "model.zip"
    raise ConfigError("resume", f"expected a model .zip or a run folder with one, found {path!r}")


def sidecar(checkpoint: Path, kind: str, extension: str) -> Path:
    """``<prefix>_<kind><N>_steps.<ext>`` beside a ``<prefix>_<N>_steps.zip`` checkpoint (SB3's
    names), or ``<kind>.<ext>`` beside a run's ``model.zip``."""
    stem = checkpoint.stem
    if stem.endswith("_steps") and "_" in stem[: -len("_steps")]:
        prefix, steps = stem[: -len("_steps")].rsplit("_", 1)
        return checkpoint.with_name(f"{prefix}_{kind}{steps}_steps.{extension}")
    return checkpoint.with_name(f"{kind.rstrip('_')}.{extension}")


def _steps_of(name: str) -> int:
    """The step count in a checkpoint name ``<prefix>_<N>_steps.zip`` (-1 if none)."""
    try:
        return int(name.rsplit("_steps", 1)[0].rsplit("_", 1)[1])
    except (IndexError, ValueError):
        return -1


def run_config_of(resume: str) -> Path:
    """The config.yaml of the run a checkpoint (or run folder) belongs to
    (raises :class:`ConfigError` when it cannot be found)."""
    zip_path = resolve_resume(resume)
    for folder in (zip_path.parent, zip_path.parent.parent):
        if (folder / "config.yaml").is_file():
            return folder / "config.yaml"
    expected = "expected a config.yaml beside the checkpoint or its run folder"
    raise ConfigError("--resume", f"{expected}; pass --config ({resume!r})")


# ----------------------------------------------------------------------------- semantics
def resolve_algorithm(name: str) -> type[BaseAlgorithm]:
    """The algorithm class of ``algo.name``
    (raises :class:`ConfigError` when it is unknown, not installed or not an SB3 algorithm)."""
    if name not in ALGORITHMS and ":" not in name:
        hint = suggest(name.lower(), list(ALGORITHMS))
        raise ConfigError(
            "algo.name", f"expected one of {', '.join(ALGORITHMS)} or module:Class{hint}, found {name!r}"
        )
    target = ALGORITHMS.get(name, name)
    cls = import_object(target, "algo.name")
    if not (isinstance(cls, type) and issubclass(cls, BaseAlgorithm)):
        raise ConfigError("algo.name", f"expected an SB3 algorithm class (a BaseAlgorithm), found {target!r}")
    return cls


def import_object(target: str, key: str) -> Any:
    """Import ``module:attribute``, turning failures into one-line :class:`ConfigError`."""
    module_name, _, attr = target.partition(":")
    if not module_name or not attr:
        raise ConfigError(key, f"expected module:Class, found {target!r}")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        top = (exc.name or module_name).split(".")[0]
        if top in OPTIONAL_EXTRAS:
            install = f"pip install 'eqsb3[{OPTIONAL_EXTRAS[top]}]'"
            raise ConfigError(key, f"expected {top} to be installed for {target!r}: {install}") from None
        raise ConfigError(key, f"expected an importable module, found {module_name!r} ({exc})") from None
    try:
        return getattr(module, attr)
    except AttributeError:
        raise ConfigError(key, f"expected a class in {module_name}, found no {attr!r}") from None


def resolve_policy(algo_cls: type[BaseAlgorithm], name: str) -> type:
    """The policy class of ``algo.policy``: an alias of the algorithm or ``module:Class``."""
    aliases = getattr(algo_cls, "policy_aliases", {})
    if name in aliases:
        return aliases[name]
    if ":" in name:
        return import_object(name, "algo.policy")
    hint = suggest(name, list(aliases))
    expected = f"expected one of {', '.join(aliases) or 'no aliases'} or module:Class{hint}"
    raise ConfigError("algo.policy", f"{expected}, found {name!r}")


def vec_normalize_kwargs(config: Config) -> dict[str, Any] | None:
    """The training VecNormalize's kwargs of ``env.normalize`` (None: off), with RL Zoo's gamma."""
    normalize = config.env.normalize
    if normalize is False:
        return None
    gamma = {"gamma": config.algo.kwargs["gamma"]} if "gamma" in config.algo.kwargs else {}
    return gamma | (normalize if isinstance(normalize, dict) else {})


def algo_kwargs(config: Config) -> dict[str, Any]:
    """A copy of ``algo.kwargs`` with ``lin_`` strings as SB3's ``LinearSchedule``: RL Zoo's ``lin_<x>``
    (x down to 0 over the budget) or ``lin_<start>_<end>_<fraction>`` (start to end over that fraction
    of the budget, then end); another ``lin_``, or one with a non-finite number, is a :class:`ConfigError`."""
    kwargs = copy.deepcopy(config.algo.kwargs)
    for key in SCHEDULE_KWARGS:
        if isinstance(text := kwargs.get(key), str) and text.startswith("lin_"):
            numbers = text[4:].split("_")
            try:  # lin_<x> is lin_<x>_0_1; any count but 1 or 3 fails to unpack
                start, end, fraction = map(float, [*numbers, "0", "1"] if len(numbers) == 1 else numbers)
            except ValueError:
                start = end = fraction = float("nan")
            if not (0.0 < fraction <= 1.0 and abs(start) + abs(end) < float("inf")):  # finite, not NaN
                expected = "expected lin_<number> or lin_<start>_<end>_<fraction> (0 < fraction <= 1)"
                raise ConfigError(f"algo.kwargs.{key}", f"{expected}, found {text!r}")
            kwargs[key] = LinearSchedule(start, end, fraction)
    return kwargs


def _check_kwargs(key: str, cls: type, kwargs: dict[str, Any], skip: Sequence[str]) -> None:
    """Check keyword names against a class's constructor, following ``**kwargs`` up its bases
    (raises :class:`ConfigError` on a name the constructor does not take)."""
    names: list[str] = []
    for init in [c.__init__ for c in cls.__mro__ if "__init__" in vars(c)]:  # type: ignore[misc]
        params = inspect.signature(init).parameters
        names += [n for n, p in params.items() if n not in ("self", *skip) and p.kind not in VARIADIC]
        if not any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
            break
    else:
        return  # **kwargs all the way up: anything goes
    for name in kwargs:
        if name not in names:
            expected = f"expected an argument of {cls.__name__}{suggest(name, names)}"
            raise ConfigError(f"{key}.{name}", f"{expected}, found an unknown one")


#: constructor annotations (evaluated, or strings under ``from __future__ import annotations``)
#: whose values :func:`check_config` checks with :func:`~eqsb3.schema.convert`
SCALAR_TYPES: dict[Any, type] = {k: t for t in (int, float, bool, str) for k in (t, t.__name__)}
SCALAR_TYPES["float | Schedule"] = float  # EQ's learning_rate and temperature: a number unless lin_


def check_config(config: Config) -> Config:
    """Check what needs imports, and fill in ``algo.policy`` when it is null.

    The env id against ``gymnasium.registry``, the env made once with its kwargs (and each
    robustness condition), the algorithm and its policy, their kwargs against the constructors'
    signatures, unification and growth with EQ's Gaussians only. Returns the same config.
    """
    env_id = config.env.id
    module_name, sep, bare_id = env_id.rpartition(":")
    if sep:
        try:
            importlib.import_module(module_name)
        except ImportError as exc:
            found = f"found {module_name!r} ({exc})"
            raise ConfigError("env.id", f"expected an importable module before ':', {found}") from None
    if bare_id not in registry:
        expected = f"expected a registered Gymnasium env id{suggest(bare_id, list(registry))}"
        raise ConfigError("env.id", f"{expected}, found {env_id!r}")
    conditions = config.callbacks.evaluation.conditions
    checks = {"env.kwargs": {}, **{f"callbacks.evaluation.conditions.{n}": k for n, k in conditions.items()}}
    for key, kwargs in checks.items():  # the training env, then each robustness condition
        try:
            env = gym.make(env_id, **{**config.env.kwargs, **kwargs})
        except Exception as exc:
            found = f"found an error: {one_line(exc)}"
            raise ConfigError(key, f"expected arguments {env_id} accepts, {found}") from None
        if key == "env.kwargs":
            time_limit = env.spec.max_episode_steps if env.spec is not None else None
        env.close()
    if config.budget.n_timesteps is None and time_limit is None:
        expected = f"expected an integer ({env_id} has no time limit: n_episodes alone bounds nothing)"
        raise ConfigError("budget.n_timesteps", f"{expected}, found null")

    algo_cls = resolve_algorithm(config.algo.name)
    for name in config.algo.kwargs:
        if name in RESERVED_ALGO_KWARGS:
            expected = f"expected it in {RESERVED_ALGO_KWARGS[name]} (the trainer sets it)"
            raise ConfigError(f"algo.kwargs.{name}", f"{expected}, found it here")
    kwargs = algo_kwargs(config)
    _check_kwargs("algo.kwargs", algo_cls, kwargs, skip=())
    if isinstance(t := kwargs.get("temperature"), LinearSchedule) and not min(t.start, t.end) > 0:
        found = f"found {config.algo.kwargs['temperature']!r}, which reaches {min(t.start, t.end):g}"
        raise ConfigError("algo.kwargs.temperature", f"expected T > 0 (eq. 27) all along, {found}")
    params = inspect.signature(algo_cls.__init__).parameters  # annotations as written, not evaluated
    for name, value in kwargs.items():  # plain numbers, flags, names (lin_ strings: above): checked here
        tp = SCALAR_TYPES.get(params[name].annotation if name in params else None)
        if tp is not None and not isinstance(value, LinearSchedule):
            convert(value, tp, f"algo.kwargs.{name}")
    if (normalize := vec_normalize_kwargs(config)) is not None:
        _check_kwargs("env.normalize", VecNormalize, normalize, skip=("venv",))
        hints = get_type_hints(VecNormalize.__init__)
        normalize = {k: convert(v, hints.get(k, Any), f"env.normalize.{k}") for k, v in normalize.items()}
        if issubclass(algo_cls, EQ) and normalize.get("norm_obs", True):
            found = "found norm_obs (EQ's basis covers the raw observation space)"
            raise ConfigError("env.normalize", f"expected false or {{norm_obs: false}} with EQ, {found}")
        if conditions:
            found = "found robustness conditions (they evaluate without the statistics)"
            raise ConfigError("callbacks.evaluation.conditions", f"expected none with env.normalize, {found}")
    if config.algo.policy is None:  # RBFPolicy if the algorithm has it
        config.algo.policy = "RBFPolicy" if "RBFPolicy" in algo_cls.policy_aliases else "MlpPolicy"
    policy_cls = resolve_policy(algo_cls, config.algo.policy)
    skip = ("observation_space", "action_space", "lr_schedule")
    _check_kwargs("algo.policy_kwargs", policy_cls, config.algo.policy_kwargs, skip=skip)
    for stage, verb in (("unification", "merge"), ("growth", "grow")):
        key, enabled = f"callbacks.{stage}.enabled", getattr(config.callbacks, stage).enabled
        if enabled and not issubclass(algo_cls, EQ):
            expected = f"expected false for algo {config.algo.name!r} ({stage} needs EQ)"
            raise ConfigError(key, f"{expected}, found true")
        if enabled and config.algo.policy_kwargs.get("basis") == "rectangular":
            basis = "algo.policy_kwargs.basis 'rectangular'"
            raise ConfigError(key, f"expected false with {basis} (only Gaussians {verb}), found true")
    if config.resume is not None:
        resolve_resume(config.resume)
    return config

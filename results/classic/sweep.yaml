# The sweep as run; repeat (or resume) it with
# python -m eqsb3.sweep --config /work/bench/runs/compare_classic/sweep.yaml --log-dir /work/bench/runs
name: compare_classic
configs:
- config: mountaincar_eq
  label: null
  set: {}
  grid: {}
- config: mountaincar_eq
  label: mountaincar_qlearning
  set:
    algo.policy_kwargs.basis: rectangular
    callbacks.growth.enabled: false
    callbacks.unification.enabled: false
  grid: {}
- config: mountaincar_eq
  label: mountaincar_fixed_gaussian
  set:
    algo.kwargs.learning_rate: 0.5
    callbacks.growth.enabled: false
    callbacks.unification.enabled: false
  grid: {}
- config: mountaincar_eq
  label: mountaincar_growth_merge
  set:
    algo.kwargs.learning_rate: 0.5
    callbacks.growth.enabled: true
    callbacks.growth.coverage: 0.1
    callbacks.unification.enabled: true
    callbacks.unification.a: 50.0
    callbacks.unification.b: 0.5
    callbacks.unification.beta: 0.05
    callbacks.unification.threshold: 0.2
    callbacks.unification.gap_temperature: 0.5
    callbacks.unification.count_on: episode
  grid: {}
- config: mountaincar_eq
  label: mountaincar_growth_merge_value
  set:
    algo.kwargs.learning_rate: 0.5
    callbacks.growth.enabled: true
    callbacks.growth.coverage: 0.1
    callbacks.unification.enabled: true
    callbacks.unification.a: 50.0
    callbacks.unification.b: 1.0
    callbacks.unification.beta: 0.05
    callbacks.unification.threshold: 0.2
    callbacks.unification.gap_temperature: 0.5
    callbacks.unification.count_on: episode
    callbacks.unification.value_weight: 10.0
  grid: {}
- config: mountaincar_dqn
  label: null
  set: {}
  grid: {}
- config: mountaincar_qrdqn
  label: null
  set: {}
  grid: {}
- config: mountaincar_ppo
  label: null
  set: {}
  grid: {}
- config: cartpole_eq
  label: null
  set: {}
  grid: {}
- config: cartpole_eq
  label: cartpole_qlearning
  set:
    algo.policy_kwargs.basis: rectangular
    callbacks.growth.enabled: false
    callbacks.unification.enabled: false
    algo.policy_kwargs.grid: [3, 3, 6, 6]
    algo.policy_kwargs.grid_bounds:
    - [-2.4, -3.0, -0.21, -3.5]
    - [2.4, 3.0, 0.21, 3.5]
  grid: {}
- config: cartpole_dqn
  label: null
  set: {}
  grid: {}
- config: cartpole_qrdqn
  label: null
  set: {}
  grid: {}
- config: cartpole_ppo
  label: null
  set: {}
  grid: {}
- config: acrobot_eq
  label: null
  set: {}
  grid: {}
- config: acrobot_eq
  label: acrobot_qlearning
  set:
    algo.policy_kwargs.basis: rectangular
    callbacks.growth.enabled: false
    callbacks.unification.enabled: false
    algo.policy_kwargs.centers: null
    algo.policy_kwargs.grid: [3, 3, 3, 3, 4, 4]
  grid: {}
- config: acrobot_dqn
  label: null
  set:
    budget.n_timesteps: 50000
  grid: {}
- config: acrobot_qrdqn
  label: null
  set:
    budget.n_timesteps: 50000
  grid: {}
- config: acrobot_ppo
  label: null
  set: {}
  grid: {}
seeds: [0, 1, 2, 3, 4]
envs: null
set: {}
grid: {}
overrides: []
plot: true
report:
  thresholds:
    MountainCar-v0: -110.0
    CartPole-v1: 475.0
    Acrobot-v1: -100.0
  labels: {}
  colors: {}
  paper: null
  out: null

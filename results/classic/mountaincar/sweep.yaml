# The sweep as run; repeat (or resume) it with
# python -m eqsb3.sweep --config /work/bench/mcb/runs/compare_mountaincar/sweep.yaml --log-dir /work/bench/mcb/runs
name: compare_mountaincar
configs:
- config: mountaincar_eq
  label: null
  set: {}
  grid: {}
- config: mountaincar_eq
  label: mountaincar_eq_before
  set:
    algo.kwargs.learning_rate: lin_0.5
    algo.kwargs.gamma: 1.0
    algo.kwargs.temperature: 0.1
    algo.policy_kwargs.width_scale: 1.15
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
seeds: [0, 1, 2, 3, 4]
envs: null
set: {}
grid: {}
overrides: []
plot: true
report:
  thresholds:
    MountainCar-v0: -110.0
  labels: {}
  colors: {}
  paper: null
  out: null

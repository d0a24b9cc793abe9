# The sweep as run; repeat (or resume) it with
# python -m eqsb3.sweep --config /work/bench/acb2/runs/compare_acrobot/sweep.yaml --log-dir /work/bench/acb2/runs
name: compare_acrobot
configs:
- config: acrobot_eq
  label: null
  set: {}
  grid: {}
- config: acrobot_eq
  label: acrobot_eq_before
  set:
    algo.kwargs.temperature: 3.0
    algo.policy_kwargs.normalize_output: true
  grid: {}
- config: acrobot_dqn
  label: null
  set:
    budget.n_timesteps: 50000
  grid: {}
seeds: [0, 1, 2, 3, 4]
envs: null
set: {}
grid: {}
overrides: []
plot: true
report:
  thresholds:
    Acrobot-v1: -100.0
  labels: {}
  colors: {}
  paper: null
  out: null

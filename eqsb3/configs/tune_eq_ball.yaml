# Tune EQ's unification constants on the ball task with Ray Tune + Optuna's TPE sampler
# (python -m eqsb3.tune). The objective is the paper's metric: mean steps to the ball after
# 50 trials by the greedy rule (the rule ball_eq, the greedy-safe config, is meant to act by),
# over the evaluation's 100 fixed placements, averaged over 3 training seeds; lower is better. The best trial's full training config is
# written to <log-dir>/tune_eq_ball/best.yaml, ready for python -m eqsb3.train --config.
name: tune_eq_ball
config: ball_eq                 # the training config to tune (a shipped name or a path)
seeds: [0, 1, 2]                # every trial trains these seeds; the objective is their mean
set:                            # overrides of every trial run (dotted keys, as --set)
  budget.n_episodes: 50         # trials per run
  callbacks.evaluation.at_trials: [10, 20, 30, 40, 50]   # the curve in TensorBoard; 50 is the objective
  callbacks.checkpoint.enabled: false   # trial runs are short: no checkpoints
  callbacks.unification.log_figure: false
objective:
  after_trials: 50              # mean steps to the ball after this many trials
  rule: greedy                  # ball_eq's rule: the argmax (stochastic: the Boltzmann rule, eq. 27)
space:                          # EQ's constants (paper: a, b, beta, th, T), dotted key -> distribution
  callbacks.unification.a: {type: float, low: 0.1, high: 10.0, log: true}          # K-L weight (eq. 16)
  callbacks.unification.b: {type: float, low: 0.05, high: 5.0, log: true}          # Mahalanobis weight (eq. 16)
  callbacks.unification.beta: {type: float, low: 0.01, high: 0.5, log: true}       # S smoothing (eq. 18)
  callbacks.unification.threshold: {type: float, low: 0.02, high: 1.0, log: true}  # th: merge when S > th
  callbacks.unification.temperature: {type: float, low: 0.02, high: 1.0, log: true}  # T of the K-L term
n_trials: 40                    # --n-trials replaces it
sampler:
  seed: 0                       # TPE's seed: the same proposals on a re-run
  n_startup_trials: 10          # random trials before TPE models the results

# The screen behind the self-organization readings (README, "Self-organization"): variants of
# the shipped ball_eq and goalie_eq, each the shipped config plus `set:` overrides, 5 seeds,
# evaluated after the last trial (ball_eq's 400, or its last evaluation when its 15k steps end
# first; goalie_eq's 300: an evaluation changes nothing
# in training) on 100 fixed placements (evaluation seed 12345) by both rules. A screen, not a
# confirmation: results/paper/ has the shipped configs' 10 seeds. It replaces
# scripts/screen_self_org.py (results/self_org/screening.md, written by it at 31ab788):
#   python -m eqsb3.sweep --config screen_self_org     # the report: final_metrics.md
name: screen_self_org
configs:
  - config: ball_eq                     # 16 fixed Gaussians
    label: ball_no_unification
    set: {callbacks.unification.enabled: false, callbacks.growth.enabled: false}
  - config: ball_eq
    label: ball_no_unification_T0.1
    set: {callbacks.unification.enabled: false, callbacks.growth.enabled: false,
          algo.kwargs.temperature: 0.1}
  - config: ball_eq                     # the paper's similarity and counter
    label: ball_paper_similarity_counter
    set: {callbacks.unification.a: 1, callbacks.unification.gap_temperature: null,
          callbacks.unification.count_on: reward}
  - config: ball_eq                     # the previous shipped settings
    label: ball_previous_alpha0.25_beta0.1_th0.25
    set: {algo.kwargs.learning_rate: 0.25, callbacks.unification.beta: 0.1,
          callbacks.unification.threshold: 0.25}
  - {config: ball_eq, label: ball_alpha0.25, set: {algo.kwargs.learning_rate: 0.25}}
  - {config: ball_eq, label: ball_alpha0.5, set: {algo.kwargs.learning_rate: 0.5}}
  - config: ball_eq                     # the goalie's beta and th
    label: ball_beta0.1_th0.25
    set: {callbacks.unification.beta: 0.1, callbacks.unification.threshold: 0.25}
  - {config: ball_eq, label: ball_th0.25, set: {callbacks.unification.threshold: 0.25}}
  - {config: ball_eq, label: ball_grid5x4, set: {algo.policy_kwargs.grid: [5, 4]}}
  - {config: ball_eq, label: ball_T0.005, set: {algo.kwargs.temperature: 0.005}}
  - {config: ball_eq, label: ball_gamma0.95, set: {algo.kwargs.gamma: 0.95}}
  - {config: ball_eq, label: ball_shipped}
  - config: goalie_eq                   # the paper's similarity and counter, no growth
    label: goalie_paper_similarity_counter
    set: {callbacks.unification.a: 1, callbacks.unification.gap_temperature: null,
          callbacks.unification.count_on: reward, callbacks.growth.enabled: false}
  - config: goalie_eq                   # the ball's beta and th
    label: goalie_beta0.05_th0.2
    set: {callbacks.unification.beta: 0.05, callbacks.unification.threshold: 0.2}
  - {config: goalie_eq, label: goalie_shipped}
seeds: [0, 1, 2, 3, 4]
set:
  callbacks.evaluation.at_trials: [300, 400]
  callbacks.checkpoint.enabled: false
  logging.tensorboard: false
plot: true

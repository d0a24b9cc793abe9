name: screen_ball6
configs:
- config: ball_eq
  label: empty_w0.3_c0.1
  set:
    algo.policy_kwargs.centers: []
    callbacks.growth.width: 0.3
    callbacks.growth.coverage: 0.1
- config: ball_eq
  label: empty_w0.3_c0.3
  set:
    algo.policy_kwargs.centers: []
    callbacks.growth.width: 0.3
    callbacks.growth.coverage: 0.3
- config: ball_eq
  label: empty_w0.5_c0.1
  set:
    algo.policy_kwargs.centers: []
    callbacks.growth.width: 0.5
    callbacks.growth.coverage: 0.1
- config: ball_eq
  label: empty_w0.5_c0.3
  set:
    algo.policy_kwargs.centers: []
    callbacks.growth.width: 0.5
    callbacks.growth.coverage: 0.3
seeds:
- 100
- 101
- 102
- 103
- 104
- 105
- 106
- 107
- 108
- 109
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
  callbacks.evaluation.at_trials:
  - 400
  callbacks.evaluation.n_episodes: 200
plot: true

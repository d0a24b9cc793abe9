name: screen_ball16
configs:
  - {config: ball_eq, label: lin125, set: {budget.n_timesteps: 15000, algo.kwargs.learning_rate: lin_1.25}}
  - {config: ball_eq, label: lin2, set: {budget.n_timesteps: 15000, algo.kwargs.learning_rate: lin_2.0}}
  - {config: ball_eq, label: lin15s12k, set: {budget.n_timesteps: 12000, algo.kwargs.learning_rate: lin_1.5}}
  - {config: ball_eq, label: lin15s20k, set: {budget.n_timesteps: 20000, algo.kwargs.learning_rate: lin_1.5}}
seeds: [100, 101, 102, 103, 104, 105, 106, 107, 108, 109, 110, 111, 112, 113, 114, 115, 116, 117, 118, 119]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
  callbacks.evaluation.at_trials: [100, 200, 400]
  callbacks.evaluation.n_episodes: 200
plot: true

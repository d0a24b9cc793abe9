# Compare EQ-learning with tabular Q-learning and DQN on the ball task (python -m eqsb3.sweep):
# 3 algorithms x 5 seeds, each cell an ordinary trainer run with the shipped config's
# budget (ball_eq: 400 trials or 15k steps, the others 200 trials) and evaluation (the
# paper's points, 100 fixed placements, greedy and Boltzmann rules). Output: runs/compare_ball/
# (tensorboard --logdir runs/compare_ball), sweep_summary.csv, learning_curves.png and
# final_metrics.md.
name: compare_ball
configs:                        # shipped names or paths; {config: ..., label: ..., set: ..., grid: ...}
  - ball_eq                     # EQ: a 5 x 2 Gaussian start + unification
  - ball_qlearning              # tabular Q-learning: EQ with a rectangular basis
  - ball_dqn                    # SB3's DQN
seeds: [0, 1, 2, 3, 4]          # every cell runs once per seed
set:                            # overrides of every cell (dotted keys, as the trainer's --set)
  callbacks.checkpoint.save_freq: 50000   # fewer checkpoints: the final model.zip is kept anyway
grid: {}                        # e.g. {env.kwargs.sensor_noise: [0.0, 0.05]} doubles the cells
plot: true                      # learning curves and the final-metrics table at the end

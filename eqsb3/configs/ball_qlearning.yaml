# Tabular Q-learning on the ball task: EQ with a 4 x 4 rectangular basis and no unification,
# the paper's baseline ("first set of experiments"). Same trainer, same code path as ball_eq.
env:
  id: eqsb3/BallChase-v0        # the paper's ball task
  n_envs: 1                     # one robot
algo:
  name: eq                      # Q-learning is EQ with a rectangular basis
  policy: RBFPolicy
  kwargs:
    learning_rate: 0.25         # alpha
    gamma: 0.99                 # discount
    temperature: 0.1            # T of the Boltzmann rule (eq. 27)
  policy_kwargs:
    basis: rectangular          # eq. 4: exactly one active cell, i.e. a Q-table
    grid: [4, 4]                # 16 cells
budget:
  n_episodes: 200               # trials
seeds: [0]
callbacks:
  unification:
    enabled: false              # no merging: a fixed quantization of the sensor space
  checkpoint:
    save_freq: 10000            # env steps between checkpoints
  evaluation:
    at_trials: [10, 20, 30, 40, 50, 100, 150, 200]  # the paper's evaluation points
    n_episodes: 100             # random ball placements per point
    seed: 12345                 # the same placements as ball_eq: paired comparisons
    rules: [greedy, stochastic] # argmax, and the Boltzmann draw of eq. 27
    n_envs: 10                  # placements played side by side
logging:
  tensorboard: true
  progress_bar: auto
  log_interval: 1               # episodes between two rollout/* points

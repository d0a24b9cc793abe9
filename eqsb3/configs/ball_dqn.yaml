# DQN (Stable-Baselines3) on the ball task: a neural-network baseline with the same budget
# and evaluation as ball_eq.
env:
  id: eqsb3/BallChase-v0        # the paper's ball task
  n_envs: 1
algo:
  name: dqn                     # stable_baselines3.DQN
  policy: MlpPolicy
  kwargs:
    learning_rate: 0.001        # Adam step size
    gamma: 0.99                 # discount, as for EQ
    buffer_size: 50000          # replay buffer (the whole run fits)
    learning_starts: 500        # random steps before learning
    batch_size: 64
    train_freq: 1               # a gradient step every env step
    target_update_interval: 500 # steps between target-network syncs
    exploration_fraction: 0.2   # epsilon decays over this fraction of the step budget
    exploration_final_eps: 0.05
  policy_kwargs:
    net_arch: [64, 64]          # two hidden layers
budget:
  n_episodes: 200               # trials, as for EQ
seeds: [0]
callbacks:
  checkpoint:
    save_freq: 10000            # env steps between checkpoints
  evaluation:
    at_trials: [10, 20, 30, 40, 50, 100, 150, 200]  # the paper's evaluation points
    n_episodes: 100             # random ball placements per point
    seed: 12345                 # the same placements as ball_eq
    rules: [greedy, stochastic] # argmax, and epsilon-greedy (DQN's own stochastic rule)
    n_envs: 10
logging:
  tensorboard: true
  progress_bar: auto
  log_interval: 1               # episodes between two rollout/* points

# EQ-learning on the goalie task (paper, section 4): 1-D angle sensor, 8 Gaussians over the
# angles a shot produces, with the same coherent EQ as ball_eq.yaml: the normalized output,
# the scale-free similarity (the K-L term at a temperature tied to the value gaps, counted
# per episode, so the goalie's frequent rewards do not speed up merging), growth where
# states are poorly covered, no floor. The paper ends with four functions (left fast, left
# slow, right slow, right fast, Fig. 7). goalie_eq_paper.yaml has the paper's readings.
env:
  id: eqsb3/Goalie-v0           # the goalie: angle between ball and goal, 5 lateral actions
  kwargs: {}                    # e.g. {sensor_noise: 5.0, fast_speed: 0.05}
  n_envs: 1
algo:
  name: eq
  policy: RBFPolicy
  kwargs:
    learning_rate: 0.25         # alpha
    gamma: 0.99                 # discount
    temperature: 0.1            # T of the Boltzmann rule (eq. 27): the goalie's values are large
                                # (a reward on most steps), its action gaps far above 0.1
  policy_kwargs:
    basis: gaussian             # eq. 5
    grid: [8]                   # 8 initial basis functions (Fig. 5), 22.5 degrees apart
    grid_bounds: [[90], [270]]  # where the angle lives: outside, the ball is in the goal (eq. 31)
    normalize_output: true      # U = sum W B / sum B (as ball_eq)
    initial_value: 0.0          # rewards come on most steps: no optimism needed
budget:
  n_episodes: 300               # trials (shots)
seeds: [0]
callbacks:
  unification:
    enabled: true
    a: 50.0                     # weight of the K-L term (eq. 16), at the gap temperature below (as ball_eq)
    b: 0.5                      # eq. 33
    beta: 0.1
    threshold: 0.25
    gap_temperature: 0.5        # the K-L term's T = 0.5 x the mean action-value gap (scale-free)
    count_on: episode           # S advances once per shot, however often the goalie is rewarded
  growth:
    enabled: true               # insert a Gaussian where the largest activation is below coverage
    coverage: 0.1
  checkpoint:
    save_freq: 10000            # env steps between checkpoints
  evaluation:
    at_trials: [10, 20, 50, 100, 200, 300]  # evaluation points (trials)
    n_episodes: 100             # random shots per point
    seed: 12345                 # the same shots at every point, for every run
    rules: [greedy, stochastic] # argmax, and the Boltzmann draw of eq. 27
    n_envs: 10
logging:
  tensorboard: true
  progress_bar: auto
  log_interval: 1               # episodes between two rollout/* points

# EQ-learning on the goalie task (paper, section 4) exactly as the paper has it: 1-D angle
# sensor, 8 Gaussians plus unification with the paper's parameters (eq. 33), the
# unnormalized output of eq. 3 and zero initial weights. The paper ends with four functions
# (left fast, left slow, right slow, right fast). The paper report shows it as
# "EQ (paper)"; goalie_eq.yaml is the shipped default, which may differ. The paper's Fig. 5
# (the first allocation) is lost: the grid covers the angles a shot can produce, as goalie_eq.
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
    temperature: 0.1            # T of the Boltzmann rule (eq. 27)
  policy_kwargs:
    basis: gaussian             # eq. 5
    grid: [8]                   # 8 initial basis functions (Fig. 5), 22.5 degrees apart (as goalie_eq)
    grid_bounds: [[90], [270]]  # where the angle lives: outside, the ball is in the goal (eq. 31)
    normalize_output: false     # U = sum_m W_m B_m (eq. 3), unnormalized, as printed
    initial_value: 0.0          # W_m(a) = 0 at the start (the paper)
budget:
  n_episodes: 300               # trials (shots)
seeds: [0]
callbacks:
  unification:
    enabled: true
    a: 1.0                      # eq. 33
    b: 0.5
    beta: 0.1
    threshold: 0.25
    count_on: reward            # S advances on rewarded steps (the goalie is rewarded often)
    weight_rule: paper          # eq. 23 as printed (see ball_eq_paper.yaml)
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

# EQ-learning on the ball-chasing task (paper, section 3), the project's one coherent EQ:
# the paper's gamma and b and eq. 23 read as value-preserving, with what makes its greedy
# policy and its Boltzmann rule work and its size found by the criterion, not a floor: the
# normalized output, optimistic initial values, T = 0.01 (the scale of the normalized values'
# action gaps), alpha decaying linearly from 1.25 to 0 over a 15k-step budget (fast learning
# first, then values that settle: the greedy policy stops zigzagging), a scale-free similarity (the
# K-L term at a temperature tied to the value gaps, counted per episode, summed at beta = 0.05
# and merged above th = 0.2) and growth where states are poorly covered.
# No hand-placed centres: it starts from a coarse 5 x 2 grid (5 along the ball's image
# position, so that a function sits at the centre, where "forward" is right; 2 along the
# distance cue, which the criterion merges away), and the criterion finds the size (4-5
# functions; screen: results/self_org/grid_screen/). On a space of another shape, drop the
# grid: --set env.id=CartPole-v1 --set algo.policy_kwargs.grid=null starts with no basis
# function on CartPole's infinite bounds and grows it.
# The paper-faithful variant is ball_eq_paper.yaml. README: "Self-organization".
# The default of `python -m eqsb3.train`.
env:
  id: eqsb3/BallChase-v0        # the paper's ball task: 2-D camera view of the ball, 5 actions
  kwargs: {}                    # gymnasium.make kwargs, e.g. {sensor_noise: 0.05, fov_deg: 120}
  n_envs: 1                     # one robot, as in the paper
algo:
  name: eq                      # eq | dqn | ppo | a2c | qrdqn | module:Class
  policy: RBFPolicy             # EQ's radial-basis-function network (eq. 3)
  kwargs:
    learning_rate: lin_1.25     # alpha (eq. 10), 1.25 -> 0 over budget.n_timesteps (RL Zoo's lin_<x>;
                                # normalized LMS is stable below 2); constant 0.75 leaves greedy
                                # policies that zigzag (results/self_org/grid_screen/, screen_ball15-16).
                                # A shorter trial budget needs a shorter n_timesteps with it
    gamma: 0.99                 # discount (eq. 9)
    temperature: 0.01           # T of the Boltzmann rule (eq. 27), on the normalized values' scale
  policy_kwargs:
    basis: gaussian             # eq. 5 (rectangular, eq. 4, is Q-learning)
    grid: [5, 2]                # cells per axis: image position, distance cue (the paper: 4 x 4)
    normalize_output: true      # U = sum W B / sum B: no inflated values, a greedy policy that works
    initial_value: 1.0          # optimistic: the largest return a reward of 1 allows
budget:
  n_timesteps: 15000            # env steps: the span of the alpha schedule (400 trials take ~15k)
  n_episodes: 400               # trials, the paper's unit (its Fig. 2 stops at 200); whichever comes first
seeds: [0]                      # one run per seed; override with --seed 0 1 2
callbacks:
  unification:
    enabled: true               # merge similar basis functions (eqs. 12-23)
    a: 50.0                     # weight of the K-L term (eq. 16), at the gap temperature below
    b: 0.5                      # weight of the Mahalanobis term (eq. 16)
    beta: 0.05                  # summation rate of S (eq. 18), per episode: merges wait for learned values
    threshold: 0.2              # th: merge a pair when S_nm > th (with beta 0.05: 6-10 functions, screen)
    gap_temperature: 0.5        # the K-L term's T = 0.5 x the mean action-value gap (scale-free)
    count_on: episode           # S advances once per episode, however often the task rewards
  growth:
    enabled: true               # insert a Gaussian where the largest activation is below coverage
    coverage: 0.1               # 2.15 standard deviations from every centre
  checkpoint:
    save_freq: 10000            # env steps between checkpoints (checkpoints/)
  evaluation:
    at_trials: [10, 20, 30, 40, 50, 100, 150, 200, 300, 400]  # the paper's points, then on
    n_episodes: 100             # random ball placements per point (the paper: 1000)
    seed: 12345                 # the same placements at every point, for every run
    rules: [greedy, stochastic] # argmax, and the Boltzmann draw of eq. 27 (the paper's rule)
    n_envs: 10                  # placements played side by side (faster; same protocol)
logging:
  tensorboard: true             # event files in the run folder
  progress_bar: auto            # auto: on in a terminal, off under CI or when piped
  log_interval: 1               # episodes between two rollout/* points

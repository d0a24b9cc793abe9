# EQ-learning on the ball-chasing task (paper, section 3) exactly as the paper has it: 4 x 4
# Gaussian basis functions plus unification with the paper's parameters, the unnormalized
# output of eq. 3 and zero initial weights. Its greedy policy (predict(deterministic=True))
# can spin in place: the paper acts by the Boltzmann rule (eq. 27), and so should its
# evaluation (rule "stochastic"). The paper report shows it as "EQ (paper)";
# ball_eq.yaml is the project's coherent EQ (scale-free unification, growth).
env:
  id: eqsb3/BallChase-v0        # the paper's ball task: 2-D camera view of the ball, 5 actions
  kwargs: {}                    # gymnasium.make kwargs, e.g. {sensor_noise: 0.05, fov_deg: 120}
  n_envs: 1                     # one robot, as in the paper
algo:
  name: eq
  policy: RBFPolicy             # EQ's radial-basis-function network (eq. 3)
  kwargs:
    learning_rate: 0.25         # alpha (eq. 10)
    gamma: 0.99                 # discount (eq. 9)
    temperature: 0.1            # T of the Boltzmann rule (eq. 27)
  policy_kwargs:
    basis: gaussian             # eq. 5
    grid: [4, 4]                # 16 initial basis functions
    normalize_output: false     # U = sum_m W_m B_m (eq. 3), unnormalized, as printed
    initial_value: 0.0          # W_m(a) = 0 at the start (the paper)
budget:
  n_episodes: 200               # trials, the paper's unit (the x axis of its Fig. 2)
seeds: [0]                      # one run per seed; override with --seed 0 1 2
callbacks:
  unification:
    enabled: true               # merge similar basis functions (eqs. 12-23)
    a: 1.0                      # weight of the K-L term (eq. 16)
    b: 0.5                      # weight of the Mahalanobis term (eq. 16)
    beta: 0.1                   # summation rate of S (eq. 18)
    threshold: 0.25             # th: merge a pair when S_nm > th
    count_on: reward            # S advances on rewarded steps (the paper)
    weight_rule: paper          # eq. 23 as printed (W_n + W_m); the default `preserve` was
                                # chosen by scripts/measure_weight_rules.py
  checkpoint:
    save_freq: 10000            # env steps between checkpoints (checkpoints/)
  evaluation:
    at_trials: [10, 20, 30, 40, 50, 100, 150, 200]  # the paper's evaluation points
    n_episodes: 100             # random ball placements per point (the paper: 1000)
    seed: 12345                 # the same placements at every point, for every run
    rules: [greedy, stochastic] # argmax, and the Boltzmann draw of eq. 27 (the paper's rule)
    n_envs: 10                  # placements played side by side (faster; same protocol)
logging:
  tensorboard: true             # event files in the run folder
  progress_bar: auto            # auto: on in a terminal, off under CI or when piped
  log_interval: 1               # episodes between two rollout/* points

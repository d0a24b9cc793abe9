# The paper's ball experiment (section 3), reproduced with python -m eqsb3.sweep and reported by
# python -m eqsb3.report --paper (python -m eqsb3.sweep --config paper_ball paper_goalie runs
# both sweeps, then that report into report.out): tabular Q-learning, EQ as the paper has it,
# EQ with the shipped settings (ball_eq) and SB3's DQN, 10 seeds each, the mean steps to get the
# ball after 10 ... 200 trials over 200 fixed random placements by both action rules, and the
# final models in five robustness conditions.
name: paper_ball
configs:                        # label: the group's folder and its name in the report
  - {config: ball_qlearning, label: qlearning}   # EQ with a 4 x 4 rectangular basis: Q-learning
  - {config: ball_eq_paper, label: eq_paper}     # the paper's readings
  - config: ball_eq                              # the shipped main job, run out to its own budget
    label: eq
    set:
      budget.n_episodes: 400
      budget.n_timesteps: 15000                  # its own budget (the span of its alpha schedule)
      callbacks.evaluation.at_trials: [10, 20, 30, 40, 50, 100, 150, 200, 300, 400]
  - {config: ball_dqn, label: dqn}
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
set:                            # every cell: the paper's protocol
  budget.n_episodes: 200
  budget.n_timesteps: null
  callbacks.evaluation.enabled: true
  callbacks.evaluation.at_trials: [10, 20, 30, 40, 50, 100, 150, 200]
  callbacks.evaluation.every_steps: null
  callbacks.evaluation.n_episodes: 200     # random placements per point and rule (the paper: 1000)
  callbacks.evaluation.rules: [greedy, stochastic]
  callbacks.evaluation.conditions:         # robustness: the final model in other envs
    noise_0.05: {sensor_noise: 0.05}
    noise_0.1: {sensor_noise: 0.1}
    fov_120: {fov_deg: 120.0}              # trained at 90 degrees
    speed_0.15: {linear_speed: 0.15}       # trained at 0.1
  callbacks.checkpoint.save_freq: 1000000  # the final model.zip is enough
  logging.log_interval: 1                  # eq/n_basis after every trial (progress.csv)
plot: true
report:                         # what python -m eqsb3.report --paper shows of this sweep
  out: results/paper            # where python -m eqsb3.sweep writes it (from the cwd; --report-out)
  labels: {qlearning: Q-learning, eq_paper: EQ (paper), eq: EQ (shipped config), dqn: DQN}
  colors: {qlearning: "tab:orange", eq_paper: "tab:blue", eq: "tab:green", dqn: "tab:purple"}
  paper:
    name: ball
    title: Ball task (section 3)
    scripted: "eqsb3_envs.scripted:ball_scripted_policy"    # the reference policy
    axis_labels: ["ball's image position obs[0]", "distance cue obs[1]"]
    metrics:                    # [column, label, display scale], the headline first
      - [steps, mean steps to get the ball, 1.0]
      - [success_rate, success rate (%), 100.0]
    basis_points: [0, 50, 100, 200]
    basis_paper: [[0, 16.0], [50, 4.2], [100, 2.8], [200, 2.5]]   # [trials, count]: the paper's Fig. 2

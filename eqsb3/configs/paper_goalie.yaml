# The paper's goalie experiment (section 4), reproduced with python -m eqsb3.sweep and reported
# by python -m eqsb3.report --paper (python -m eqsb3.sweep --config paper_ball paper_goalie runs
# both sweeps, then that report into report.out): tabular Q-learning, EQ as the paper has it,
# EQ with the shipped settings (goalie_eq) and SB3's DQN, 10 seeds each, the save rate after
# 10 ... 300 shots over 200 fixed random shots by both action rules, the final allocations, and
# the final models in four robustness conditions.
name: paper_goalie
configs:                        # label: the group's folder and its name in the report
  - {config: goalie_qlearning, label: qlearning}   # 8 rectangular cells: Q-learning
  - {config: goalie_eq_paper, label: eq_paper}     # the paper's readings
  - {config: goalie_eq, label: eq}                 # the shipped settings
  - {config: goalie_dqn, label: dqn}
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
set:                            # every cell: the paper's protocol
  budget.n_episodes: 300
  budget.n_timesteps: null
  callbacks.evaluation.enabled: true
  callbacks.evaluation.at_trials: [10, 20, 30, 40, 50, 100, 150, 200, 300]
  callbacks.evaluation.every_steps: null
  callbacks.evaluation.n_episodes: 200     # random shots per point and rule
  callbacks.evaluation.rules: [greedy, stochastic]
  callbacks.evaluation.conditions:         # robustness: the final model in other envs
    noise_5: {sensor_noise: 5.0}
    noise_10: {sensor_noise: 10.0}
    slow_goalie: {slow_speed: 0.01, fast_speed: 0.03}         # trained at 0.015 / 0.04
    fast_shots: {shot_speed_range: [0.07, 0.15]}              # trained at 0.05-0.12
  callbacks.checkpoint.save_freq: 1000000  # the final model.zip is enough
  logging.log_interval: 1                  # eq/n_basis after every trial (progress.csv)
plot: true
report:                         # what python -m eqsb3.report --paper shows of this sweep
  out: results/paper            # where python -m eqsb3.sweep writes it (from the cwd; --report-out)
  labels: {qlearning: Q-learning, eq_paper: EQ (paper), eq: EQ (shipped config), dqn: DQN}
  colors: {qlearning: "tab:orange", eq_paper: "tab:blue", eq: "tab:green", dqn: "tab:purple"}
  paper:
    name: goalie
    title: Goalie task (section 4)
    scripted: "eqsb3_envs.scripted:goalie_scripted_policy"  # the reference policy
    axis_labels: [ball-goal angle x (degrees)]
    metrics:                    # [column, label, display scale], the headline first
      - [save_rate, save rate (%), 100.0]
      - [between_fraction, time between ball and goal (% of steps), 100.0]
      - [saved_length, length of saved shots (steps), 1.0]
    basis_points: [0, 50, 100, 200, 300]
    basis_refs: [[4.0, "paper, section 4.2: 4 functions at the end"]]
    pattern: [left fast, left slow, right slow, right fast]   # the paper's final allocation, by angle
    sides: {left fast: -1, left slow: -1, stop: 0, right slow: 1, right fast: 1}   # Fig. 7: left to right,
    sides_counts: [3, 5]        # with 4 +- 1 functions (the greedy actions by angle)
    every_seed: eq              # goalie_allocation_seeds.png: the shipped config's allocation, seed by seed
    marks: [160, 200]           # the reward band of eq. 32 and where the ball is in the goal (eq. 31)
    xlim: [60, 300]
    headline: success_rate      # picks the representative seed of the allocation figure

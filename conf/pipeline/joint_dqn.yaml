# The paper's reference: one joint-action PERDQN over all robots (5**n joint actions), with the
# agent preset's settings and early stopping. Its budget is timesteps_per_robot x n robots.
_target_: dcte_sb3.baselines.joint_dqn.JointDQNPipeline
name: joint_dqn
timesteps_per_robot: 30000
max_joint_actions: 3125    # 5 robots; beyond that use pipeline=dcte
max_event_replans: 5
# Also stop the training once its greedy plan costs the whole problem's optimum, which CBS finds
# before training (an assist, stop_at_search_optimum, labelled joint_dqn+search): the stop rule
# of search-assisted DCTE, for a like-for-like pair where the whole problem's search is feasible.
stop_at_optimum: false
optimum_time_limit_s: 10   # CBS's time for that optimum; a problem it does not solve is refused
# with stop_at_optimum, the patience (checks without a better plan) for plans above the optimum,
# as stage 3's patience_above_lowest (null: the agent's patience)
patience_above_optimum: 4

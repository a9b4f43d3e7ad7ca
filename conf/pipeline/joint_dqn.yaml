# The paper's reference: one joint-action PERDQN over all robots (5**n joint actions), with the
# agent preset's settings and early stopping. Its budget is timesteps_per_robot x n robots.
_target_: dcte_sb3.baselines.joint_dqn.JointDQNPipeline
name: joint_dqn
timesteps_per_robot: 30000
max_joint_actions: 3125    # 5 robots; beyond that use pipeline=dcte
max_event_replans: 5

# Transfer to the small MILP instances (12 tasks, 4 UAVs, 35 kJ) of SAC trained at |Tk| = 110,
# with the features scaled by the run's maxima (the default) and by fixed constants: run once as
# it is (--run-id transfer-configured) and once with --set rl.feature_scale=physical
# (--run-id transfer-physical); gaps.csv's transfer rows compare them.
name: transfer-scaling
train_episodes: 400
eval_episodes: 50
seeds: 3
gap_instances: 10
gap_train_episodes: 0
units:
  - {method: sac, scale: 110}

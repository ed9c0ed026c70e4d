# SAC with the defaults on the held-out scenarios (base seed 1), three training seeds: the
# reference of the CoUAV-Pro / SAC ratio for the settings chosen in tuning-learners-110, run by
# the same binary (its seeds also checked against section0-110's SAC, value for value).
name: couav-pro-tuned-110-sac
train_episodes: 400
eval_episodes: 50
seeds: 3
gap_instances: 0
units:
  - {method: sac, scale: 110}

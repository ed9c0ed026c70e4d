# SAC with the defaults on the held-out scenarios (base seed 1): run for its seed 1 only (then
# stopped), to check that the binary of couav-pro-tuned-110 gives section0-110's SAC seed 1
# (3.9059 against 3.906), so that section0-110's SAC and CoUAV-Pro seeds pair with its units.
name: couav-pro-tuned-110-sac
train_episodes: 400
eval_episodes: 50
seeds: 3
gap_instances: 0
units:
  - {method: sac, scale: 110}

# MASAC with the settings of the SAC study (rl.candidates = 24, rl.target_entropy_ratio = 0.8),
# run after learners-tuned-110 on the same held-out scenarios (base seed 1) and seeds, so that
# CoUAV-Pro with these settings can be paired with MASAC with them.
name: masac-tuned-110
train_episodes: 400
eval_episodes: 50
seeds: 3
gap_instances: 0
units:
  - {method: masac, scale: 110, variant: tuned, set: [rl.candidates=24, rl.target_entropy_ratio=0.8]}

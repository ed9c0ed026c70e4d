# The settings chosen by the SAC study (docs/results/tuning-sac-110: rl.candidates = 24 and
# rl.target_entropy_ratio = 0.8, picked on validation scenarios of base seed 2) reported on the
# held-out scenarios of base seed 1, the learners-110 experiment's, over 3 training seeds: SAC and
# SAC tuned paired seed by seed, DQN and CoUAV-Pro with the same candidate cap (DQN has no
# entropy target), and the reward-optimising ALNS as the reference.
name: learners-tuned-110
train_episodes: 400
eval_episodes: 50
seeds: 3
gap_instances: 0
units:
  - {method: sac, scale: 110}
  - {method: sac, scale: 110, variant: tuned, set: [rl.candidates=24, rl.target_entropy_ratio=0.8]}
  - {method: dqn, scale: 110, variant: candidates24, set: [rl.candidates=24]}
  - {method: couav-pro, scale: 110, variant: tuned, set: [rl.candidates=24, rl.target_entropy_ratio=0.8]}
  - {method: alns-reward, scale: 110}

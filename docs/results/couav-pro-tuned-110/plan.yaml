# CoUAV-Pro with the settings chosen on validation scenarios (tuning-learners-110 and its stage
# 2: claim avoidance 0.5, 24 candidates, 2 updates per decision) on the held-out scenarios
# (base seed 1, those of section0-110 and learners-tuned-110), three training seeds; SAC's
# reference beside it in plan-sac.yaml.
name: couav-pro-tuned-110
train_episodes: 400
eval_episodes: 50
seeds: 3
gap_instances: 0
units:
  - {method: couav-pro, scale: 110, variant: avoid0.5-candidates24-updates2, set: [sharing.claim_avoid_belief=0.5, rl.candidates=24, rl.updates_per_decision=2]}

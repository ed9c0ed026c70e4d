# CoUAV-Pro avoiding tasks another station probably holds (sharing.claim_avoid_belief = 0.5: a
# candidate whose claim by another station the station believes at 0.5 or more, i.e. heard at
# most 11 steps ago, is offered only when nothing else is feasible), on the section0-110 code,
# seeds and held-out scenarios: what it does to duplicate visits and to the reward.
name: section0-110-claim-avoid
train_episodes: 400
eval_episodes: 50
seeds: 3
gap_instances: 0
units:
  - {method: couav-pro, scale: 110, variant: claim-avoid, set: [sharing.claim_avoid_belief=0.5]}

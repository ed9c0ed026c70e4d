# The learners at |Tk| = 110 over 3 training seeds: the paper-quick preset's units, the
# reward-optimising ALNS, the learners trained on the small instances (in-distribution MILP
# gaps), and SAC and CoUAV-Pro with the shared slot scorer (rl.network = slots).
name: learners-110
train_episodes: 400
eval_episodes: 50
seeds: 3
gap_instances: 10
gap_train_episodes: 400
units:
  - {method: couav-pro, scale: 110}
  - {method: sac, scale: 110}
  - {method: masac, scale: 110}
  - {method: dqn, scale: 110}
  - {method: ga, scale: 110}
  - {method: rnd, scale: 110}
  - {method: alns, scale: 110}
  - {method: alns-reward, scale: 110}
  - {method: couav-pro, scale: 110, variant: slots, set: [rl.network=slots]}
  - {method: sac, scale: 110, variant: slots, set: [rl.network=slots]}

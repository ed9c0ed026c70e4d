# Hyper-parameter study of SAC (central, rl.network = mlp) at |Tk| = 110, with its budget fixed
# before it ran: eight single-seed training runs of 400 episodes, each changing one setting of
# Table I's defaults, evaluated on 50 validation scenarios of the base seed 2 (run with
# --set seed=2): the held-out scenarios of the reported experiments (base seed 1) are never
# consulted for the choice.
name: tuning-sac-110
train_episodes: 400
eval_episodes: 50
seeds: 1
gap_instances: 0
units:
  - {method: sac, scale: 110}
  - {method: sac, scale: 110, variant: entropy0.2, set: [rl.target_entropy_ratio=0.2]}
  - {method: sac, scale: 110, variant: entropy0.8, set: [rl.target_entropy_ratio=0.8]}
  - {method: sac, scale: 110, variant: updates2, set: [rl.updates_per_decision=2]}
  - {method: sac, scale: 110, variant: lr3e-4, set: [rl.actor_lr=0.0003, rl.critic_lr=0.0003, rl.alpha_lr=0.0003]}
  - {method: sac, scale: 110, variant: batch256, set: [rl.batch_size=256]}
  - {method: sac, scale: 110, variant: candidates24, set: [rl.candidates=24]}
  - {method: sac, scale: 110, variant: gamma0.95, set: [rl.gamma=0.95]}

# Hyper-parameter study of CoUAV-Pro, MASAC and DQN at |Tk| = 110 (the learners issue's
# "hyper-parameters chosen on training scenarios with a stated budget"), as SAC's was
# (tuning-sac-110), with its budget fixed before it ran: per method one single-seed training run
# of 400 episodes with Table I's defaults and one per setting below, each changing one setting;
# evaluated on the 50 validation scenarios of base seed 2 (run with --set seed=2), never on the
# held-out scenarios (base seed 1) of the reported experiments. The settings are SAC's study's
# (entropy target, updates per decision, learning rates, batch, candidate cap, discount), with
# DQN's exploration schedule in place of the entropy target and, for CoUAV-Pro, its claim
# avoidance (sharing.claim_avoid_belief, measured before on held-out scenarios: said so in
# EXPERIMENTS.md). Afterwards at most one stage of two more runs per method, combining the
# stage's best two settings; the choice is then reported on the held-out scenarios.
name: tuning-learners-110
train_episodes: 400
eval_episodes: 50
seeds: 1
gap_instances: 0
units:
  - {method: couav-pro, scale: 110}
  - {method: couav-pro, scale: 110, variant: entropy0.2, set: [rl.target_entropy_ratio=0.2]}
  - {method: couav-pro, scale: 110, variant: entropy0.8, set: [rl.target_entropy_ratio=0.8]}
  - {method: couav-pro, scale: 110, variant: updates2, set: [rl.updates_per_decision=2]}
  - {method: couav-pro, scale: 110, variant: lr3e-4, set: [rl.actor_lr=0.0003, rl.critic_lr=0.0003, rl.alpha_lr=0.0003]}
  - {method: couav-pro, scale: 110, variant: batch256, set: [rl.batch_size=256]}
  - {method: couav-pro, scale: 110, variant: candidates24, set: [rl.candidates=24]}
  - {method: couav-pro, scale: 110, variant: gamma0.95, set: [rl.gamma=0.95]}
  - {method: couav-pro, scale: 110, variant: avoid0.5, set: [sharing.claim_avoid_belief=0.5]}
  - {method: masac, scale: 110}
  - {method: masac, scale: 110, variant: entropy0.2, set: [rl.target_entropy_ratio=0.2]}
  - {method: masac, scale: 110, variant: entropy0.8, set: [rl.target_entropy_ratio=0.8]}
  - {method: masac, scale: 110, variant: updates2, set: [rl.updates_per_decision=2]}
  - {method: masac, scale: 110, variant: lr3e-4, set: [rl.actor_lr=0.0003, rl.critic_lr=0.0003, rl.alpha_lr=0.0003]}
  - {method: masac, scale: 110, variant: batch256, set: [rl.batch_size=256]}
  - {method: masac, scale: 110, variant: candidates24, set: [rl.candidates=24]}
  - {method: masac, scale: 110, variant: gamma0.95, set: [rl.gamma=0.95]}
  - {method: dqn, scale: 110}
  - {method: dqn, scale: 110, variant: eps-decay10k, set: [rl.dqn_epsilon_decay_decisions=10000]}
  - {method: dqn, scale: 110, variant: eps-decay40k, set: [rl.dqn_epsilon_decay_decisions=40000]}
  - {method: dqn, scale: 110, variant: updates2, set: [rl.updates_per_decision=2]}
  - {method: dqn, scale: 110, variant: lr3e-4, set: [rl.dqn_lr=0.0003]}
  - {method: dqn, scale: 110, variant: batch256, set: [rl.batch_size=256]}
  - {method: dqn, scale: 110, variant: candidates24, set: [rl.candidates=24]}
  - {method: dqn, scale: 110, variant: gamma0.95, set: [rl.gamma=0.95]}

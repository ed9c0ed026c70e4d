# Stage 2 of the study (plan.yaml), fixed after stage 1's results: per method its two best
# settings of stage 1 together (CoUAV-Pro also with its third best, two updates per decision,
# as its two best moved it most). Same 50 validation scenarios (run with --set seed=2); paired
# with stage 1's default units (docs/EXPERIMENTS.md).
name: tuning-learners-110-stage2
train_episodes: 400
eval_episodes: 50
seeds: 1
gap_instances: 0
units:
  - {method: couav-pro, scale: 110, variant: avoid0.5-candidates24, set: [sharing.claim_avoid_belief=0.5, rl.candidates=24]}
  - {method: couav-pro, scale: 110, variant: avoid0.5-candidates24-updates2, set: [sharing.claim_avoid_belief=0.5, rl.candidates=24, rl.updates_per_decision=2]}
  - {method: masac, scale: 110, variant: lr3e-4-gamma0.95, set: [rl.actor_lr=0.0003, rl.critic_lr=0.0003, rl.alpha_lr=0.0003, rl.gamma=0.95]}
  - {method: dqn, scale: 110, variant: lr3e-4-updates2, set: [rl.dqn_lr=0.0003, rl.updates_per_decision=2]}

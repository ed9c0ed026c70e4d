# Stage 2 of the SAC study (plan.yaml): four more single-seed runs, fixed after stage 1's
# results, on the same 50 validation scenarios (run with --set seed=2): the candidate cap, which
# bound most in stage 1, raised further, alone and with stage 1's better entropy target. Paired
# with stage 1's default unit (the same training seed and scenarios give the same rounds).
name: tuning-sac-110-stage2
train_episodes: 400
eval_episodes: 50
seeds: 1
gap_instances: 0
units:
  - {method: sac, scale: 110, variant: candidates48, set: [rl.candidates=48]}
  - {method: sac, scale: 110, variant: candidates96, set: [rl.candidates=96]}
  - {method: sac, scale: 110, variant: candidates24-entropy0.8, set: [rl.candidates=24, rl.target_entropy_ratio=0.8]}
  - {method: sac, scale: 110, variant: candidates48-entropy0.8, set: [rl.candidates=48, rl.target_entropy_ratio=0.8]}

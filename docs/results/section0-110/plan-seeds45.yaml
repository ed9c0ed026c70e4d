# The paper's algorithm as section 0 of the learners' issue has it: the centralised SAC sees
# every UAV's state (as last heard over the satellite, every step in global mode), the news
# carries the UAV states it is billed for, and CoUAV-Pro's critic takes what its station heard
# of the other stations' UAVs (trusted with Algorithm 1's belief), which its actor does not see.
# Training seeds 4 and 5 of the section0-110 plan (the same units and held-out scenarios).
# The ablation: CoUAV-Pro with that critic input off (sharing.critic_extras = 0). Same seeds and
# held-out scenarios as learners-110 and learners-tuned-110 (base seed 1, 3 training seeds), so
# the units pair with theirs scenario by scenario.
name: section0-110-seeds45
train_episodes: 400
eval_episodes: 50
seeds: [4, 5]
gap_instances: 0
units:
  - {method: sac, scale: 110}
  - {method: couav-pro, scale: 110}
  - {method: couav-pro, scale: 110, variant: no-critic-extras, set: [sharing.critic_extras=0]}
  - {method: masac, scale: 110}
  - {method: alns-reward, scale: 110}

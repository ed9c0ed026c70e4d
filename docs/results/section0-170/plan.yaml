# Section 0 of the learners' issue (the paper's algorithm, faithfully: SAC sees every UAV's
# state as last heard over the satellite; CoUAV-Pro's critic takes what its station heard of the
# other stations' UAVs) at |Tk| = 170, with 5 training seeds and 50 held-out scenarios (base
# seed 1, as section0-110). The same code and defaults as section0-150 (the binary of
# 270a927+changes, committed as a0edc1a).
name: section0-170
train_episodes: 400
eval_episodes: 50
seeds: 5
gap_instances: 0
units:
  - {method: sac, scale: 170}
  - {method: couav-pro, scale: 170}
  - {method: masac, scale: 170}
  - {method: alns-reward, scale: 170}

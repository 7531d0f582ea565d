# The paper's experiments (Figs. 5-10) and the grid of the heave map. Each is a load case plus
# a sweep: the load and sweep options are referenced through the defaults list
# (`/<group>@<target>: <option>`, as for the top-level load and sweep), and each experiment
# changes only what differs from them (the map's grid is written inline).
# ship=..., solver.* and runner.* apply to all.
defaults:
  - /load@experiments.time_histories.load: paper_case
  - /sweep@experiments.time_histories.sweep: none
  - /load@experiments.speed_sweep.load: paper_case
  - /sweep@experiments.speed_sweep.sweep: speed
  - /load@experiments.mass_ratio_sweep.load: paper_case
  - /sweep@experiments.mass_ratio_sweep.sweep: speed_mass_ratio
  - /load@experiments.contact_force_histories.load: paper_case
  - _self_

name: paper
description: >-
  Heave and pitch of the Example 9-1 hull under a moving mass and a moving force
  (the case study of the paper, eqs. 22-23).
experiments:
  time_histories:            # Figs. 5-7: heave, pitch and contact force against t/t1
    timeseries: true
  speed_sweep:               # Fig. 8: maxima against v0/sqrt(L g0), m = 10 slug
    load: {v0: null}         # the sweep sets the speed
  mass_ratio_sweep:          # Fig. 9: the same speeds for m/M = 0.03, 0.06, 0.1
    load: {label: mass_ratios, m: null, v0: null}
  contact_force_histories:   # Fig. 10: contact force against t/t1 for the three ratios at 20 ft/s
    load: {label: mass_ratios_20fps, model: mass, m: null}
    sweep: {label: mass_ratio, mass_ratio: [0.03, 0.06, 0.1]}
    timeseries: true
  speed_mass_ratio_map:      # the map of the comparisons: a real grid, 40 mass ratios x 400 speeds
    load: {label: mass_ratio_grid, model: mass, x0: 0.0}
    sweep:
      label: speed_mass_ratio_map
      v0_norm: {start: 0.01, stop: 4.0, num: 400}            # step 0.01 [-]
      mass_ratio: {start: 0.0025, stop: 0.1, num: 40}       # step 0.0025: holds 0.03, 0.06, 0.1 [-]

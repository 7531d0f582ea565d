# Frequency-dependent radiation (issue #22; not in the paper): the paper's speed sweep and the
# time histories near the critical speed on the Table 1 hull, whose coefficients strip theory
# computes, with the paper's constant coefficients and with the Cummins equation (the memory
# term fitted to the hull's strip-theory damping and added mass over frequency), both load
# models. The sweep axis `radiation` runs every case with each model.
defaults:
  - /load@experiments.speed_sweep.load: paper_case
  - /sweep@experiments.speed_sweep.sweep: speed
  - /load@experiments.time_histories.load: paper_case
  - override /ship@_global_.ship: table1_hull
  - _self_

name: cummins
description: >-
  Constant against frequency-dependent radiation (the Cummins equation) for a moving mass and
  a moving force on the Table 1 hull by strip theory: peak heave, pitch and contact force over
  the speed sweep, and the time histories near the critical speed.
experiments:
  speed_sweep:               # maxima against v0/sqrt(L g0), m = 10 slug, both models
    load: {v0: null}
    sweep:
      label: speed_radiation
      v0_norm: {start: 0.02, stop: 4.0, num: 400}
      radiation: [constant, cummins]
  time_histories:            # heave, pitch and contact force against t/t1 at v0/sqrt(L g0) = 0.5
    load: {v0: null, v0_norm: 0.5}
    sweep: {label: critical, radiation: [constant, cummins]}
    timeseries: true

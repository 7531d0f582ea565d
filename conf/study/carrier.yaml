# Aircraft on the deck of the paper's hull (not in the paper): a catapult launch, an arrested
# landing and a launch sequence, with their time histories, and the peak response against the
# catapult acceleration, the aircraft's mass and the launch interval. The load cases and the
# sweeps are options of the load and sweep groups (conf/load/*.yaml, conf/sweep/*.yaml),
# referenced through the defaults list.
defaults:
  - /load@experiments.launch_histories.load: carrier_launch
  - /load@experiments.landing_histories.load: arrested_landing
  - /load@experiments.sequence_histories.load: launch_sequence
  - /load@experiments.launch_acceleration.load: carrier_launch
  - /sweep@experiments.launch_acceleration.sweep: acceleration
  - /load@experiments.launch_mass.load: carrier_launch
  - /sweep@experiments.launch_mass.sweep: load_mass
  - /load@experiments.sequence_interval.load: launch_sequence
  - /sweep@experiments.sequence_interval.sweep: launch_interval
  - /load@experiments.touchdown_histories.load: carrier_landing
  - /load@experiments.touchdown_map.load: carrier_landing
  - /sweep@experiments.touchdown_map.sweep: landing_map
  - _self_

name: carrier
description: >-
  Catapult launches, arrested landings and launch sequences of aircraft on the Example 9-1
  hull: several loads, accelerating and decelerating, with the deck's tangential push; and
  landings on a gear, touching down with a sink rate (sprung loads).
experiments:
  launch_histories:           # heave, pitch and contact force of one launch against t/t1
    sweep: {label: single}
    timeseries: true
  landing_histories:          # the same for an arrested landing that parks
    sweep: {label: single}
    timeseries: true
  sequence_histories:         # three launches, 1.5 s apart
    sweep: {label: single}
    timeseries: true
  launch_acceleration: {}     # peaks against the catapult acceleration (sweep/acceleration)
  launch_mass: {}             # peaks against the aircraft's mass (sweep/load_mass)
  sequence_interval: {}       # peaks against the launch interval (sweep/launch_interval)
  touchdown_histories:        # an aircraft touching down on its gear and arrested (sprung)
    sweep: {label: single}
    timeseries: true
  touchdown_map: {}           # peaks against sink rate x gear stiffness (sweep/landing_map)

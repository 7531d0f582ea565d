# The map of a carrier landing's peaks (load=carrier_landing, issue #24) over the sink rate and
# the gear stiffness for the design aircraft (10 slug): 7 x 5 = 35 cases, the planes of
# sweep/landing at m = 10 slug.
# - sink rate 0 to 1.5 times the design 3.3 ft/s (25 ft/s at full scale) [ft/s];
# - gear stiffness a quarter to four times the design 2.0e4 lbf/ft [lbf/ft] (the damper stays
#   360 lbf s/ft: damping ratio 0.80 to 0.20).
label: landing_map
gear:
  k: [5.0e+3, 1.0e+4, 2.0e+4, 4.0e+4, 8.0e+4]
touchdown:
  sink_rate: {start: 0.0, stop: 4.95, num: 7}

# Peaks of a carrier landing (load=carrier_landing, issue #24) against the sink rate, the gear
# stiffness and the aircraft's mass: 7 x 5 x 3 = 105 cases.
# - sink rate 0 to 1.5 times the design 3.3 ft/s (25 ft/s at full scale) [ft/s];
# - gear stiffness a quarter to four times the design 2.0e4 lbf/ft [lbf/ft] (the damper stays
#   360 lbf s/ft: damping ratio 0.80 to 0.20 for 10 slug);
# - aircraft mass 5 to 20 slug (m/M = 0.03 to 0.12) [slug].
label: landing
m: [5.0, 10.0, 20.0]
gear:
  k: [5.0e+3, 1.0e+4, 2.0e+4, 4.0e+4, 8.0e+4]
touchdown:
  sink_rate: {start: 0.0, stop: 4.95, num: 7}

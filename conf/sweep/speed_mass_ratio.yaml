# The speed sweep of Fig. 9 times the mass ratios m/M = 0.03, 0.06, 0.1 [-].
label: speed_mass_ratio
v0_norm: {start: 0.02, stop: 4.0, num: 2000}
mass_ratio: [0.03, 0.06, 0.1]

# The load's mass ratio m/M from 0.01 to 0.3 [-] at the load case's speed.
label: mass_ratio
mass_ratio: {start: 0.01, stop: 0.3, num: 59}

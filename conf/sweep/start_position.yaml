# Where the load starts, x0 from the stern to 0.8 L [ft] (paper ship: L = 19.2 ft).
label: start_position
x0: {start: 0.0, stop: 15.36, num: 33}

# The delay between successive launches, from nearly simultaneous to well apart [s] (the
# paper's hull: slowest period 1.67 s, a launch run 1.31 s).
label: launch_interval
interval: {start: 0.1, stop: 3.0, num: 30}

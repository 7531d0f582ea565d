# Three aircraft launched in turn from one catapult (not in the paper): each waits at the
# catapult start, 2 ft from the stern, and is pushed at 20 ft/s^2 to the bow; the first starts
# at 0.5 s and each next one `interval` later. The waiting aircraft stand at the catapult
# start (point loads). 10 slug each, m/M = 0.06 each and 0.18 together.
label: launch_sequence
model: mass
m: 10.0          # each aircraft [slug]
x0: 2.0          # catapult start, from the stern [ft]
v0: 0.0          # at rest until launched [ft/s]
a: 20.0          # catapult acceleration [ft/s^2]
t_start: 0.5     # the first launch [s]
interval: 1.5    # between launches [s]
h: 1.0           # deck height above G [ft]
driven: true
loads:
  - {label: first}
  - {label: second}
  - {label: third}

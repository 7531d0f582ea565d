# A catapult take-off on the paper's hull (not in the paper; docs/model.md, "Several
# loads"): a 10 slug aircraft (m/M = 0.06) parked at the catapult, 2 ft from the stern, for
# 0.5 s, then pushed along the deck at 20 ft/s^2 until it leaves over the bow (after 1.31 s,
# at 26.2 ft/s). The catapult is part of the deck: its push m a acts on the deck, h = 1 ft
# above G, and pitches the hull stern-down. Run as a moving mass and as a moving force.
label: carrier_launch
model: [mass, force]
m: 10.0          # aircraft mass [slug]
x0: 2.0          # catapult start, from the stern [ft]
v0: 0.0          # at rest until t_start [ft/s]
a: 20.0          # catapult acceleration [ft/s^2]
t_start: 0.5     # parked until then [s]
h: 1.0           # deck height above G [ft]
driven: true     # the deck pushes the aircraft
loads:
  - {label: aircraft}

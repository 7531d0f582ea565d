# An arrested landing (not in the paper): a 10 slug aircraft touches down 0.5 ft from the
# stern at 25 ft/s and an arresting wire anchored in the deck stops it at 30 ft/s^2; it
# parks 10.9 ft from the stern after 0.83 s and stays there. The wire's pull m |a| acts on
# the deck, h = 1 ft above G. Run as a moving mass and as a moving force.
label: arrested_landing
model: [mass, force]
m: 10.0          # aircraft mass [slug]
x0: 0.5          # touch-down point, from the stern [ft]
v0: 25.0         # touch-down speed [ft/s]
a: -30.0         # arresting deceleration [ft/s^2]
h: 1.0           # deck height above G [ft]
driven: true     # the wire pulls on the deck
loads:
  - {label: aircraft}

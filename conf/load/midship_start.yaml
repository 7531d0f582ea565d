# The paper's load starting at G (midship) rather than at the stern.
label: midship_start
model: [mass, force]
m: 10.0        # [slug]
x0: 9.6        # [ft]
v0: 20.0       # [ft/s]

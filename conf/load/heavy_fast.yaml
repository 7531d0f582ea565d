# A heavy, fast load (an aircraft-like mass at m/M = 0.3 and v0/sqrt(L g0) = 3): the contact
# force falls to zero and the load leaves the deck before the bow (loss of contact).
label: heavy_fast
model: [mass, force]
mass_ratio: 0.3   # m/M [-]
x0: 0.0           # [ft]
v0_norm: 3.0      # v0/sqrt(L g0) [-]

# The paper's load as a moving mass only (eqs. 18-19).
label: moving_mass
model: mass
m: 10.0        # [slug]
x0: 0.0        # [ft]
v0: 20.0       # [ft/s]

# The paper's load as a constant moving force m g0 only (eqs. 1-2).
label: moving_force
model: force
m: 10.0        # [slug]; the force is m g0 [lbf]
x0: 0.0        # [ft]
v0: 20.0       # [ft/s]

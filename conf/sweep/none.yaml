# No sweep: the load case as it is (its time series are kept).
label: single
model: null
v0: null
v0_norm: null
m: null
mass_ratio: null
x0: null

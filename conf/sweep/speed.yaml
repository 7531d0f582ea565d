# The speed sweep of the paper's Fig. 8: v0/sqrt(L g0) from 0.02 to 4 [-].
label: speed
v0_norm: {start: 0.02, stop: 4.0, num: 2000}

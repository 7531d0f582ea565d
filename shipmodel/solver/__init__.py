"""The solver stack of eqs. (1)-(2), (16)-(19) and several loads (docs/model.md, "Numerical
methods"): kernels shared by the one-load and several-loads drivers."""

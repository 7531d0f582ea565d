# The paper's Table 1 hull given by its dimensions, its coefficients computed by strip theory
# (eq. 3) instead of taken from eq. (22): 19.2 ft x 2.592 ft x 1.114 ft, Cb 0.8, displacement
# 2837.76 lb in sea water (rho_w g0 = 64 lbf/ft^3), in the parametric family of hulls. US units.
# Reading of Table 1's "LCG, LCB 0.48 ft" (origin and direction not stated): G at midship
# (Lg = 9.6 ft, eq. 23), above the centre of buoyancy (LCB = 9.6 ft from the stern); the 0.48 ft
# is the waterplane centroid aft of G, as eq. (22) shows (g/c = -0.480 ft). Table 1 gives no
# waterplane: Cwp = c/(rho_w g0 L B) and LCF = 9.6 ft + g/c are taken from eq. (22)'s c and g,
# so that c, g, G agree with eq. (22) by construction and the other nine are predictions.
# k_yy = 0.25 L = 4.8 ft: not given by the paper; the usual estimate for a ship's pitch radius
# of gyration (0.24 L to 0.26 L).
label: table1_hull
units: US
hull:
  form: parametric
  L: 19.2                   # length [ft]
  beam: 2.592               # maximum waterline beam [ft]
  draft: 1.114              # draft [ft]
  Cb: 0.8                   # block coefficient [-]
  Cwp: 0.8127031993473509   # waterplane coefficient [-]: 2588.5 / (64 * 19.2 * 2.592)
  LCB: 9.6                  # centre of buoyancy from the stern [ft]
  LCF: 9.11999227351748     # centre of the waterplane from the stern [ft]: 9.6 - 1242.5/2588.5
  n: 41                     # stations
  Lg: 9.6                   # G from the stern [ft]
  k_yy: 4.8                 # pitch radius of gyration about G [ft]
  rho_w: 1.9875776397515525 # sea water [slug/ft^3]: 64 / 32.2
  g0: 32.2                  # gravity [ft/s^2]
  frequency: natural        # each row of eqs. (1)-(2) at its own natural frequency

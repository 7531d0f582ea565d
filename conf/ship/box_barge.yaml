# A box barge of the paper's hull's length and beam at a shallower draft: rectangular sections
# (sigma = 1; the strip theory's Lewis forms round their corners, the hydrostatics keep the
# rectangle). US units, sea water. Coefficients by strip theory (eq. 3); G at midship.
label: box_barge
units: US
hull:
  form: box
  L: 19.2                   # length [ft]
  beam: 2.592               # beam [ft]
  draft: 0.6                # draft [ft]
  n: 21                     # stations
  k_yy: 5.542562584220407   # pitch radius of gyration about G [ft]: L / sqrt(12), a uniform box
  rho_w: 1.9875776397515525 # sea water [slug/ft^3]: 64 / 32.2
  g0: 32.2                  # gravity [ft/s^2]
  frequency: natural

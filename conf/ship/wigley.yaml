# The Wigley hull, the standard benchmark of ship hydrodynamics, y = (B/2) (1 - (2x'/L)^2)
# (1 - (z/T)^2), in its usual proportions L : B : T = 1 : 0.1 : 0.0625 (L/B = 10, B/T = 1.6),
# at the length of the paper's hull; Cb = 4/9, Cwp = 2/3, sections sigma = 2/3. US units,
# sea water. Coefficients by strip theory (eq. 3); G at the centre of buoyancy (midship).
label: wigley
units: US
hull:
  form: wigley
  L: 19.2                   # length [ft]
  beam: 1.92                # maximum waterline beam [ft]
  draft: 1.2                # draft [ft]
  n: 41                     # stations
  k_yy: 4.8                 # pitch radius of gyration about G [ft]: 0.25 L
  rho_w: 1.9875776397515525 # sea water [slug/ft^3]: 64 / 32.2
  g0: 32.2                  # gravity [ft/s^2]
  frequency: natural

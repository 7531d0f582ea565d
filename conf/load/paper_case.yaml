# The paper's load case, eq. (23): a 10 slug load from the stern at 20 ft/s, run both as a
# moving mass and as a constant moving force m g0, for comparison.
label: paper_case
model: [mass, force]
m: 10.0        # load mass [slug]; m/M = 0.061 with M = a
x0: 0.0        # start, measured from the stern [ft]
v0: 20.0       # speed along the deck [ft/s]; v0/sqrt(L g0) = 0.80

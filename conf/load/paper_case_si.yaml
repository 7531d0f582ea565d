# The paper's load case in SI units, for ship=bhattacharyya_9_1_si.
label: paper_case_si
model: [mass, force]
m: 145.93902937206367   # load mass [kg] (10 slug)
x0: 0.0                 # start, measured from the stern [m]
v0: 6.096               # speed along the deck [m/s] (20 ft/s)

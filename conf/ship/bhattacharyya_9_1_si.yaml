# bhattacharyya_9_1 in SI units (m, kg, N, s), converted exactly from the US file
# (1 ft = 0.3048 m, 1 lbf = 4.4482216152605 N, 1 slug = 1 lbf s^2/ft).
label: bhattacharyya_9_1_si
units: SI
a: 2399.237642876726  # heave inertia with added mass [kg]
b: 1557.169443399919  # heave damping [N s/m]
c: 37776.31775295867  # heave stiffness [N/m]
d: -63.476122449767324  # heave-pitch inertia coupling [kg m]
e: -501.4480226883161  # heave-pitch damping coupling [N s]
g: -5526.91535696117  # heave-pitch stiffness coupling [N/rad]
A: 4269.063973911079  # pitch inertia with added inertia [kg m^2]
B: 2855.217017391096  # pitch damping [N s m]
C: 65494.46720840422  # pitch stiffness [N m/rad]
D: -63.476122449767324  # pitch-heave inertia coupling [kg m]
E: -501.4480226883161  # pitch-heave damping coupling [N s]
G: -5526.91535696117  # pitch-heave stiffness coupling [N]
L: 5.8521600000000005  # length [m]
Lg: 2.9260800000000002  # G from the stern [m]
g0: 9.814560000000002  # gravity [m/s^2]
displacement: 12622.985370921637  # displacement weight [N]

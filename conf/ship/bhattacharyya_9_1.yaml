# The hull of the paper's case study: Example 9-1 of Bhattacharyya (its ref. [7]), eq. (22),
# Table 1 and eq. (23). US customary units; units follow from eqs. (1)-(2) (several labels
# printed with eq. 22 are garbled, see docs/model.md). Signs kept as printed.
label: bhattacharyya_9_1
units: US
a: 164.4          # heave inertia with added mass [slug = lbf s^2/ft]
b: 106.7          # heave damping [lbf s/ft]
c: 2588.5         # heave stiffness [lbf/ft]
d: -14.27         # heave-pitch inertia coupling [slug ft]
e: -112.73        # heave-pitch damping coupling [lbf s]
g: -1242.5        # heave-pitch stiffness coupling [lbf/rad]
A: 3148.7         # pitch inertia with added inertia [slug ft^2]
B: 2105.9         # pitch damping [lbf s ft]
C: 48306.24       # pitch stiffness [lbf ft/rad]
D: -14.27         # pitch-heave inertia coupling [slug ft]
E: -112.73        # pitch-heave damping coupling [lbf s]
G: -1242.5        # pitch-heave stiffness coupling [lbf]
L: 19.2           # length [ft] (eq. 23, Table 1)
Lg: 9.6           # G from the stern [ft] (eq. 23; Table 1's LCG 0.48 ft is from another origin)
g0: 32.2          # gravity [ft/s^2]
displacement: 2837.76  # displacement weight [lbf] (Table 1), for mass_reference=displacement

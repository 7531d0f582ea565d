# An aircraft touching down on the paper's hull on its landing gear (issue #24; not in the
# paper; docs/model.md, "Sprung loads"): the arrested landing of conf/load/arrested_landing.yaml
# (10 slug, 0.5 ft from the stern at 25 ft/s, stopped by a wire anchored in the deck at
# 30 ft/s^2, h = 1 ft), but arriving from the air on a gear instead of standing on the deck.
# Its rigid counterpart, for comparisons, is load=arrested_landing with model=mass.
#
# Scaled from a carrier aircraft of the F/A-18 class to the 19.2 ft hull by Froude similarity,
# with the scale of a 1,092 ft carrier deck: lambda = 1092 / 19.2 = 56.9 (the hull's heave
# period, 1.58 s, is then 11.9 s at full scale, that of a large carrier). Froude scaling keeps
# g0, so lengths scale as lambda, speeds and times as sqrt(lambda) (7.54), and a gear keeps its
# load factor P_max / W, its damping ratio and its stroke in ship lengths when its natural
# frequency scales as 1 / sqrt(lambda). The aircraft's mass is the paper's 10 slug
# (m/M = 0.06), not lambda^-3 of the real one: the gear is sized for that mass.
#
# - sink rate: carrier aircraft are designed for a sink speed at touch-down of about 25 ft/s
#   (7.6 m/s; the US Navy's ground loads are specified in MIL-A-8863), against 10 ft/s for
#   airliners (FAR 25.473): 25 / sqrt(56.9) = 3.3 ft/s here.
# - approach speed: about 110 kt relative to the ship (135 kt less the wind over the deck):
#   186 ft/s / 7.54 = 24.6 ft/s, the 25 ft/s of the arrested landing.
# - gear: a linear spring and damper (the model's gear) sized by the rule of N. S. Currey,
#   "Aircraft Landing Gear Design: Principles and Practices" (AIAA, 1988), ch. 5: a landing
#   load factor N = P_max / W of 3 to 5 for fighters; N = 4 here, reached at the design sink
#   rate with the wing carrying the weight (lift = 1, the design condition). A linear gear
#   absorbs most with the damping ratio zeta = 0.4 (efficiency 0.96: P_max = 0.8635
#   Vs sqrt(k m), stroke 0.603 Vs / wg, the damped oscillator dropped at Vs), so
#   k = m (N g0 / (0.8635 Vs))^2 = 10 (4 * 32.2 / (0.8635 * 3.315))^2 = 2.02e4 lbf/ft,
#   c = 2 zeta sqrt(k m) = 360 lbf s/ft. Checks: wg = 45 rad/s is 0.95 Hz at full scale
#   (aircraft gears: about 1 Hz), the stroke used is 0.044 ft, 30 in at full scale (carrier
#   main gears have long strokes: Currey, ch. 5).
# - unsprung mass 0: the model's wheel is rigid (no tyre), so a wheel mass would strike the
#   deck as an impulse, which a real tyre spreads over some 10 ms; it is lumped into the
#   sprung mass.
# - lift 0: the model holds the lift constant, while an arrested aircraft's falls with its
#   speed squared (to a third of the weight on average over the arrest, to none once stopped);
#   lift = 0 puts the whole weight on the deck from the touch-down, as on the parked aircraft,
#   so that the hull's heave and pitch compare with the rigid landing's. lift = 1 (the gear's
#   design condition) gives the impact alone.
label: carrier_landing
model: mass
m: 10.0            # aircraft mass [slug]
x0: 0.5            # touch-down point, from the stern [ft]
v0: 25.0           # touch-down speed along the deck [ft/s]
a: -30.0           # arresting deceleration [ft/s^2]
h: 1.0             # deck height above G [ft]
driven: true       # the wire pulls on the deck
gear:
  k: 2.0e+4        # gear stiffness [lbf/ft]
  c: 360.0         # gear damping [lbf s/ft] (damping ratio 0.40)
  m_unsprung: 0.0  # wheel mass [slug]
  lift: 0.0        # share of the sprung weight carried by the wing [-]
touchdown:
  t: 0.0           # touch-down time [s]
  sink_rate: 3.3   # sink rate relative to the deck [ft/s] (25 ft/s at full scale)
loads:
  - {label: aircraft}

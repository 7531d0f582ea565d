# Batch solver (shipmodel.solve_batch).
rtol: 1.0e-8          # accuracy target, relative to the static response [-]
free_periods: 3.0     # free-vibration window after contact, in periods of the slowest mode [-]
min_steps: 8          # fewest contact-phase steps per case [-]
max_entries: 60000    # (case, step) pairs integrated at once: bounds memory (~2 kB each)
max_steps: 2000000    # a case needing more steps (a crawling load) is recorded as failed [-]
# Time-series sampling in normalised time tau = t / t1 [-], both ends included.
tau_start: 0.0
tau_stop: 2.0
tau_num: 401

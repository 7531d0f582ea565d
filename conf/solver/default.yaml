# Batch solver (shipmodel.solve_batch) and the time-series sampling: the schema's defaults
# (pipeline/schema.py, SolverConf), which this option does not repeat. Keys: rtol,
# free_periods, min_steps, max_entries, max_steps, tau_start, tau_stop, tau_num, theta_term;
# change any on the command line, e.g. `solver.rtol=1.0e-9 solver.tau_num=201`.

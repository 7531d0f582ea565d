# Solve on this machine with joblib's process pool: the schema's defaults (pipeline/schema.py,
# RunnerConf), which this option does not repeat. Keys: backend (loky, threading,
# multiprocessing, dask), n_jobs, chunk_size, cache, progress, max_cases, address; change any
# on the command line, e.g. `runner.n_jobs=4`.

# Solve on this machine with joblib's process pool.
backend: loky        # loky (processes), threading, or dask (see runner/dask.yaml)
n_jobs: 2            # parallel workers
chunk_size: 2048     # cases per task; each worker runs the batch solver on a chunk
cache: true          # reuse solved cases (keyed by case inputs, solver settings, version)
progress: true       # progress bar on stderr (only when it is a terminal)
max_cases: 1000000   # refuse larger grids unless raised
address: null        # unused by loky

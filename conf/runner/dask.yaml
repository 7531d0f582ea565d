# Solve on a Dask cluster through joblib's Dask backend.
backend: dask
n_jobs: 2            # workers of the local cluster started when address is null
chunk_size: 2048
cache: true
progress: true
max_cases: 1000000
address: null        # null: start a local cluster; else a scheduler, e.g. tcp://host:8786

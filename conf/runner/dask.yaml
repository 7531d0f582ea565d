# Solve on a Dask cluster through joblib's Dask backend: runner.n_jobs workers of a local
# cluster when runner.address is null, else an existing scheduler (e.g. tcp://host:8786).
# The other keys keep the schema's defaults (pipeline/schema.py, RunnerConf).
backend: dask

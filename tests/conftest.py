"""Suite-wide test settings.

Under CI (``CI`` set, as the CI runner does), Hypothesis draws its examples from a fixed seed
(``derandomize``), so that a run of ``make test`` on a fresh clone is reproducible: a failure
there is a failure of the code, not of the draw. Locally the draws stay random, which keeps
finding new examples.

One BLAS/OpenMP thread per test process (``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS``,
``MKL_NUM_THREADS`` = 1 unless already set), set here before numpy is first imported and
inherited by every process a test starts (the command line, ``make``, the joblib workers):
``make test`` runs two workers on two cores, and OpenBLAS's own threads on the small batched
matrices of strip theory oversubscribe them (measured on the Table 1 hull's natural
frequencies, loaded machine: 3.1 CPU-s and 9.9 s with OpenBLAS's default threads, 0.4 CPU-s and
1.3 s with one).

``make test`` runs the files on two workers, a file at a time (``--dist loadfile``), in the
order :func:`pytest_collection_modifyitems` gives them with ``--no-loadscope-reorder``: the
most expensive first (:data:`HEAVY_FIRST`, measured), then the rest in their usual order, so
that the workers end together rather than one waiting for the other's last long file
(xdist's own order, by the number of tests in a file, put the few-test expensive files -- the
wheel, ``make bench``, the panel code's convergence -- last).
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from hypothesis import settings  # noqa: E402 (after the thread counts, before numpy)

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


#: Test files in the order of their cost (CPU-s, and wall time where they wait on worker
#: processes), most expensive first, measured on 2026-12-18 (session 5: each file of
#: tests/pipeline and the top-level tests run alone, CPU-s of its process tree; the shipmodel
#: files as their engineer measured them: the stored oracles made the loads batch and the
#: mixtures cheap, the panel code's convergence solves in the test process, ~19 CPU-s). A new
#: expensive file belongs here; a file not listed runs after these.
HEAVY_FIRST = (
    "tests/pipeline/test_reliability.py",
    "tests/pipeline/test_results_folders.py",
    "tests/shipmodel/test_bem_convergence.py",
    "tests/pipeline/test_hull_config.py",
    "tests/pipeline/test_several_loads.py",
    "tests/test_install.py",
    "tests/pipeline/test_report.py",
    "tests/pipeline/test_hull_bem.py",
    "tests/pipeline/test_config.py",
    "tests/test_bench.py",
    "tests/pipeline/test_ship_sweep.py",
    "tests/pipeline/test_cummins_pipeline.py",
    "tests/pipeline/test_memory.py",
    "tests/pipeline/test_runner.py",
    "tests/shipmodel/test_kernels.py",
    "tests/shipmodel/test_step_rule_mixtures.py",
    "tests/pipeline/test_sprung_pipeline.py",
    "tests/pipeline/test_cache_cli.py",
    "tests/pipeline/test_streaming.py",
    "tests/shipmodel/test_shallow_loss_of_contact.py",
    "tests/pipeline/test_cummins_bem_wiring.py",
    "tests/pipeline/test_cache_store.py",
    "tests/pipeline/test_dask_runs.py",
)


def pytest_collection_modifyitems(config, items):
    """The files of :data:`HEAVY_FIRST` first, in its order; the order within a file and of
    the other files is kept."""
    rank = {name: i for i, name in enumerate(HEAVY_FIRST)}
    root = config.rootpath

    def key(item):
        name = item.path.relative_to(root).as_posix() if item.path.is_relative_to(root) else ""
        return rank.get(name, len(rank))

    items.sort(key=key)  # stable: the collection order within equal keys

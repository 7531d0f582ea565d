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
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from hypothesis import settings  # noqa: E402 (after the thread counts, before numpy)

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

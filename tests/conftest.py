"""Suite-wide test settings.

Under CI (``CI`` set, as the CI runner does), Hypothesis draws its examples from a fixed seed
(``derandomize``), so that a run of ``make test`` on a fresh clone is reproducible: a failure
there is a failure of the code, not of the draw. Locally the draws stay random, which keeps
finding new examples.
"""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

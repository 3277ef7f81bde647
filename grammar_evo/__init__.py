"""grammar_evo: evolutionary multi-objective design of quad-mesh pattern topologies."""

import os as _os

# The evaluators factorise many small banded systems, which run about 15 times faster on one
# BLAS thread than on several fighting for two cores; parallelism comes from worker processes.
# This only takes effect when numpy is first imported after grammar_evo; set the variables
# yourself to choose otherwise.
for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_name, "1")

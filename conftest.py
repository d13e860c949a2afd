import os

os.environ.setdefault("MPLBACKEND", "Agg")
# Small dense problems run several times slower with OpenBLAS threads contending on a small machine;
# this takes effect when numpy has not been imported yet (it normally has not, at this point).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

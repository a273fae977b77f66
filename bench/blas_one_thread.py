"""Imported by the benchmarks before numpy: OpenBLAS on one thread in a benchmark process.

After every matrix product OpenBLAS's idle worker thread spins (busy-waits) for about
0.13 s of CPU: measured here, a (1000, 6) @ (6, 2000) product followed by a 0.3 s sleep
costs the process 0.13 s of CPU time (none with one BLAS thread). A benchmark that makes
its input with numpy's matrix product (the stress of bench_fatigue, every 1,000 rows), or
times a peer that uses one, would have that spin take the second core from the threads it
times: issue 17's rainflow bench measured 2 threads at 0.77x one thread, with the spin
running through every push. The products in the benchmarks are inputs or single-core
peers, so one BLAS thread costs them nothing that is compared.
"""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

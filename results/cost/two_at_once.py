"""How much of a second core this machine gives: the wide matcher on aces (one thread) timed alone, then as two
processes started together (run `python results/cost/two_at_once.py` for the three pairs of runs; each child
warms up, then waits for a common start time).

python results/cost/two_at_once.py [--child START]
"""

import subprocess
import sys
import time

if len(sys.argv) > 2 and sys.argv[1] == "--child":
    from baselines.methods import csm_coarse_to_fine
    from gridodom.cli import load_sequences
    from gridodom.evaluation import evaluate

    seqs = load_sequences(["data/carmen/aces"], "test")
    wide = csm_coarse_to_fine(preset="wide")
    evaluate(wide, seqs, progress=False, threads=1)  # warm up: numba's kernels from the cache
    start = float(sys.argv[2])
    while time.time() < start:
        time.sleep(0.01)
    t = time.perf_counter()
    steps = sum(evaluate(wide, seqs, progress=False, threads=1).summary["steps"] for _ in range(3))
    print(f"{1e3 * (time.perf_counter() - t) / steps:.2f} ms a pair", flush=True)
else:
    for _ in range(3):
        for n in (1, 2):
            start = str(time.time() + 25.0)
            kids = [subprocess.Popen([sys.executable, __file__, "--child", start], stdout=subprocess.PIPE, text=True)
                    for _ in range(n)]
            print("alone" if n == 1 else "two at once", [k.communicate()[0].strip() for k in kids], flush=True)

"""The user's view of #26: `mmp.train(ds, algo="subgradient", iterations=60, client=client)`
on a 3-worker LocalCluster (processes, 1 thread each), 4 maps of 64², with two worker
processes SIGKILLed from the *training callback* at rounds 10 and 30; six runs with the
dataset in memory and five with it as a manifest on (local) shared storage. Prints, per run,
whether the model equals the one-machine model bit for bit, and the count.

    python bench/distributed_kills.py          # ~25 s on 2 cores

Before the repairing driver this gave 7/11 (four `FuturesCancelledError … lost
dependencies` in memory); since, 11/11.
"""

import os
import signal
import sys
import tempfile
import time

import distributed

import mmp


def main() -> int:
    train, _ = mmp.generate_nav(size=64, maps=4, paths=2, test_maps=1, seed=5)
    d = tempfile.mkdtemp()
    train.save(f"{d}/manifest.json")
    local = mmp.train(train, algo="subgradient", iterations=60, lam=0.01)
    same_count, runs = 0, 0
    with distributed.LocalCluster(n_workers=3, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster, \
            distributed.Client(cluster) as client:
        for source in ["memory"] * 6 + ["file"] * 5:
            client.wait_for_workers(3, timeout=60)
            while len(client.scheduler_info()["workers"]) != 3:
                time.sleep(0.05)
            killed = []

            def kill_two(record):
                if record["iteration"] in (10, 30):
                    live = sorted(client.scheduler_info()["workers"])
                    victim = [w for w in live if w not in killed][0]
                    os.kill(client.run(os.getpid, workers=[victim])[victim], signal.SIGKILL)
                    killed.append(victim)

            data = train if source == "memory" else f"{d}/manifest.json"
            t0 = time.perf_counter()
            try:
                m = mmp.train(data, algo="subgradient", iterations=60, lam=0.01,
                              client=client, callback=kill_two)
                same = (m.weights.tobytes() == local.weights.tobytes()
                        and m.objective == local.objective)
                same_count += same
                print(f"{source}: {'same model' if same else 'DIFFERENT model'}, "
                      f"{time.perf_counter() - t0:.2f} s, {len(killed)} workers killed")
            except Exception as e:  # what a user would have seen
                print(f"{source}: FAILED {type(e).__name__}: {e}")
            runs += 1
    print(f"{same_count}/{runs} runs gave the one-machine model")
    return 0 if same_count == runs else 1


if __name__ == "__main__":
    sys.exit(main())

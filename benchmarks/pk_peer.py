"""pytorch-kinematics timed in its own process, on the problems ``benchmarks/floors.py`` sends.

Run by ``floors.py`` with the Python of a separate environment that has torch (CPU) and
pytorch-kinematics (``--peer-python``); it never imports kinechain. It reads one JSON request
per line on stdin and answers one JSON line on stdout, so that ``floors.py`` can alternate its
own timings with this process's (A B A B) on the same machine load:

* ``{"op": "load", "key": k, "urdf": path, "end": link or null}``: build the chain (a serial
  chain to ``end`` for Jacobians, else the whole tree), float64, CPU; answers its joint names;
* ``{"op": "time", "key": k, "what": "fk" | "jacobian", "q": path.npy, "reps": r}``: the best
  wall time [s] of ``r`` calls on the (N, dof) joint values in ``q`` (columns in the chain's
  joint order): ``forward_kinematics`` with every link's matrix read out
  (``get_matrix()``), or ``jacobian``; the result of the last call is saved beside ``q``
  (``<q>.out.npy``: the (N, 6, dof) Jacobians, or the (N, 4, 4) pose of ``end``) so that
  ``floors.py`` checks the peer computed the same thing;
* ``{"op": "quit"}``.

torch uses its default intra-op threads (every core, as kinechain's kernels do).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np


def main() -> int:
    import pytorch_kinematics as pk
    import torch

    chains: dict[str, object] = {}
    ends: dict[str, str | None] = {}
    for line in sys.stdin:
        req = json.loads(line)
        if req["op"] == "quit":
            break
        if req["op"] == "load":
            text = open(req["urdf"], "rb").read()
            if req["end"] is None:
                chain = pk.build_chain_from_urdf(text)
            else:
                chain = pk.build_serial_chain_from_urdf(text, req["end"])
            chain = chain.to(dtype=torch.float64)
            chains[req["key"]], ends[req["key"]] = chain, req["end"]
            answer = {
                "joints": chain.get_joint_parameter_names(),
                "threads": torch.get_num_threads(),
            }
        else:
            chain = chains[req["key"]]
            th = torch.from_numpy(np.load(req["q"]))
            if req["what"] == "jacobian":

                def run(chain=chain, th=th):
                    return chain.jacobian(th)
            else:

                def run(chain=chain, th=th):
                    ret = chain.forward_kinematics(th)
                    return {k: t.get_matrix() for k, t in ret.items()}

            result = run()  # warm
            best = float("inf")
            for _ in range(int(req["reps"])):
                t = time.perf_counter()
                result = run()
                best = min(best, time.perf_counter() - t)
            if req["what"] == "jacobian":
                np.save(req["q"] + ".out.npy", result.numpy())
            else:
                end = req.get("frame")
                if end in result:
                    np.save(req["q"] + ".out.npy", result[end].numpy())
            answer = {
                "best_s": best,
                "torch": torch.__version__,
                "pk": pk.__version__ if hasattr(pk, "__version__") else "?",
            }
        print(json.dumps(answer), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

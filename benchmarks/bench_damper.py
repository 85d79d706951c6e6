"""IPOPT vs GA on problems/damper_tuning.toml, measured side by side in one run.

Prints IPOPT's median solve time and evaluations over 30 seeds (multi-start
points drawn from each seed), the best and median of 30 GA runs at a budget of
5000 evaluations, the relative gap between IPOPT and the best GA run, and the
time and evaluation ratios. Run: ``python benchmarks/bench_damper.py``.
"""

from __future__ import annotations

import statistics
import time

from workbench.solvers import solve
from workbench.spec import load_preset, load_spec

SEEDS = range(30)


def main() -> None:
    spec = load_spec("problems/damper_tuning.toml")
    problem = spec.build()
    ipopt, ga = load_preset("ipopt"), load_preset("ga").with_budget(5000)
    sense = problem.objectives[0].sign
    name = problem.objectives[0].name

    def runs(preset):
        out = []
        for seed in SEEDS:
            t0 = time.perf_counter()
            r = solve(problem, preset, seed)
            out.append((r, time.perf_counter() - t0))
        return out

    ip, gr = runs(ipopt), runs(ga)
    ok = lambda rs: [(r, t) for r, t in rs if r.ok]  # noqa: E731
    ip_ok, ga_ok = ok(ip), ok(gr)
    best_ga = min((r.objectives[name] * sense for r, _ in ga_ok)) * sense
    best_ip = min((r.objectives[name] * sense for r, _ in ip_ok)) * sense
    med = statistics.median
    t_ip, t_ga = med(t for _, t in ip), med(t for _, t in gr)
    e_ip, e_ga = med(r.n_evaluations for r, _ in ip), med(r.n_evaluations for r, _ in gr)
    gap = (best_ga - best_ip) / abs(best_ip) * sense
    kkt = max(r.certificate.get("kkt_residual", float("nan")) for r, _ in ip_ok)
    print(f"damper_tuning: {name} ({problem.objectives[0].sense}), 30 seeds each")
    print(f"  IPOPT : {len(ip_ok)}/30 optimal-or-feasible, best {best_ip:.10g}, "
          f"median {med(r.objectives[name] for r, _ in ip_ok):.10g}, "
          f"median time {t_ip * 1e3:.1f} ms, median evaluations {e_ip:.0f}, worst KKT residual {kkt:.2e}")
    print(f"  GA    : {len(ga_ok)}/30 feasible, best {best_ga:.10g}, "
          f"median {med(r.objectives[name] for r, _ in ga_ok):.10g}, "
          f"median time {t_ga * 1e3:.1f} ms, median evaluations {e_ga:.0f}")
    print(f"  gap of the best GA run to IPOPT's best: {gap:+.3e} (relative; positive = GA worse)")
    print(f"  ratios: GA/IPOPT time {t_ga / t_ip:.1f}x, GA/IPOPT evaluations {e_ga / e_ip:.1f}x")


if __name__ == "__main__":
    main()

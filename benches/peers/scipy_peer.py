"""What a Python user does today: SciPy's solve_ivp (RK45) with a terminal event function,
restarting in the new mode at every crossing, on the problems of benches/peer.rs at the same
tolerances (rtol = 1e-8, atol = 1e-10). Prints, per problem: the time reached, solver steps,
right-hand-side evaluations (nfev), restarts, and the best wall time of 5 runs.

Problems:
  evaporator-sliding  seed Fig. 10 parameters, Lth = 0.15, t in [0, 16] (sliding from 14.60):
                      every restart on the surface crosses back at once, so the restarts are
                      capped at 2000 and the time reached is reported;
  evaporator-crossing Lth = 0.08, t in [0, 60]: one crossing, no sliding;
  ball                bouncing ball, e = 0.8, from rest at height 1, t in [0, 3].
"""
import time

import numpy as np
import scipy
from scipy.integrate import solve_ivp

RTOL, ATOL = 1e-8, 1e-10
RB, RPIPE, INERTIA, C, FIN = 1.0, 0.5, 0.5, 15.0, 0.25


def evaporator(lth, t_end, max_restarts):
    open_mode = False
    t, x = 0.0, np.array([0.0, 0.0])
    nfev = steps = restarts = 0

    def field(_t, y):
        level, p = y
        base = -level / (RB * C) + FIN / C
        if open_mode:
            return [base - p / (INERTIA * C), -RPIPE / INERTIA * p + level]
        return [base, -RPIPE / INERTIA * p]

    while t < t_end and restarts < max_restarts:
        def surface(_t, y):
            return y[0] - lth

        surface.terminal = True
        surface.direction = -1.0 if open_mode else 1.0
        sol = solve_ivp(field, (t, t_end), x, method="RK45", rtol=RTOL, atol=ATOL,
                        events=surface)
        nfev += sol.nfev
        steps += len(sol.t) - 1
        if sol.status == 1:
            t, x = sol.t_events[0][0], sol.y_events[0][0]
            open_mode = not open_mode
            restarts += 1
        else:
            t, x = t_end, sol.y[:, -1]
    return t, x, steps, nfev, restarts


def ball(t_end, e=0.8, g=9.81):
    t, x = 0.0, np.array([1.0, 0.0])
    nfev = steps = restarts = 0

    def field(_t, y):
        return [y[1], -g]

    def floor(_t, y):
        return y[0]

    floor.terminal = True
    floor.direction = -1.0
    while t < t_end:
        sol = solve_ivp(field, (t, t_end), x, method="RK45", rtol=RTOL, atol=ATOL, events=floor)
        nfev += sol.nfev
        steps += len(sol.t) - 1
        if sol.status == 1:
            t = sol.t_events[0][0]
            h, v = sol.y_events[0][0]
            x = np.array([h, -e * v])
            restarts += 1
        else:
            t, x = t_end, sol.y[:, -1]
    return t, x, steps, nfev, restarts


def best_of(fn, runs=5):
    best, out = float("inf"), None
    for _ in range(runs):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def main():
    print(f"python {'.'.join(map(str, __import__('sys').version_info[:3]))}, "
          f"numpy {np.__version__}, scipy {scipy.__version__}")
    problems = [
        ("evaporator-sliding", lambda: evaporator(0.15, 16.0, 2000), 16.0),
        ("evaporator-crossing", lambda: evaporator(0.08, 60.0, 2000), 60.0),
        ("ball", lambda: ball(3.0), 3.0),
    ]
    print("| problem | t reached | t_end | steps | nfev | restarts | best wall |")
    print("|---|---|---|---|---|---|---|")
    for name, fn, t_end in problems:
        wall, (t, x, steps, nfev, restarts) = best_of(fn, runs=3 if "sliding" in name else 5)
        print(f"| {name} | {t:.6f} | {t_end} | {steps} | {nfev} | {restarts} | "
              f"{wall * 1e3:.2f} ms |")


if __name__ == "__main__":
    main()

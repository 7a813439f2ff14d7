"""A new ODE through the whole engine (docs/engine.md): Hopf point, cycles, fold curve, PD.

(x, y): a generalised-Hopf oscillator r' = r (mu + beta r^2 - r^4); (u, v): a pair that turns
by half the oscillator's phase, so its orbit doubles its period where k^2 r^2 = lam^2 + 1/4.
"""
import numpy as np

from continuation import (ContinuationSettings, FunctionProblem, Window,
                                        continuation)


def f(s, p):
    x, y, u, v = s
    mu, beta, lam, k = p
    r2, w2 = x * x + y * y, u * u + v * v
    g = mu + beta * r2 - r2 * r2
    return np.array([g * x - y, x + g * y,
                     lam * u + k * (x * u + y * v) - w2 * u,
                     lam * v + k * (y * u - x * v) - w2 * v])


ode = FunctionProblem(f, 4, ("mu", "beta", "lam", "k"), [-0.5, 1.0, -1.0, 1.0])
window = ContinuationSettings(p_min=-0.5, p_max=0.6, ntst=30)
eq = continuation(ode, np.zeros(4), ode.p0, "mu", settings=window)    # equilibria in mu
hopf = eq.point("H", 1)                                               # located, with l1
print(f"Hopf at mu = {hopf.param:.6f}, {hopf.criticality}, l1 = {hopf.lyapunov:.4f}")
cycles = continuation(hopf)                                           # the orbits born there
for pt in cycles.points("LPC") + cycles.points("PD"):
    print(f"{pt.type} at mu = {pt.param:.6f}, period {pt.period:.6f}")
fold = continuation(cycles.point("LPC", 1), ("mu", "beta"), direction="both",
                    settings=ContinuationSettings(window=Window(-1.0, 0.1, 0.3, 1.5)))
print(f"fold curve: {len(fold)} points, max |mu + beta^2/4| = "
      f"{np.max(np.abs(fold.a + fold.b ** 2 / 4)):.1e}")
doubled = continuation(cycles.point("PD", 1))                        # period-doubled orbits
print(f"doubled branch: period {doubled.period[-1]:.6f} at mu = {doubled.param[-1]:.3f}, "
      f"stable: {bool(doubled.stable.all())}")
doubled.to_csv("doubled.csv")                                        # or .to_dataframe()

"""audit._fig_thm2 103.

Theorem 2's figure draws each run that reaches the target as its path (y against x) in grey; the mutant drops tr.y,
so matplotlib draws x against the sample index. The selected figure test asserts the grey line's colour and label,
not its data. Draws the figure of one crafted run (savefig captured, nothing written) and prints the grey line's
x and y data: clean x [10, 1, 0] y [0, 1, 0]; mutant x [0, 1, 2] y [10, 1, 0].
"""

from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")
import matplotlib.figure  # noqa: E402
import numpy as np  # noqa: E402

from wheelbot_cas.verify import audit  # noqa: E402

figs = []
matplotlib.figure.Figure.savefig = lambda self, path, **kw: figs.append(self)
field = SimpleNamespace(chi_a=2.0, chi_b=1.0)
sc = SimpleNamespace(obstacles=[SimpleNamespace(x=4.0, y=4.0)], field=field)
run = SimpleNamespace(
    scenario=sc, trajectory=SimpleNamespace(x=np.array([10.0, 1.0, 0.0]), y=np.array([0.0, 1.0, 0.0]))
)
audit._fig_thm2(SimpleNamespace(sims={"thm2-a": run}), [{"id": "thm2_convergence", "evidence": {}}], "unused.png")
grey = figs[0].get_axes()[0].get_lines()[0]
print("x", [float(v) for v in grey.get_xdata()], "y", [float(v) for v in grey.get_ydata()])

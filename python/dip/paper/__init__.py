"""The paper reproduction, in one place: what ``dip reproduce`` writes.

``printed`` the numbers the paper prints and how to recompute them; ``experiments`` the
runs of its figures and the motor feasibility study, as data; ``figures`` draws them;
``reproduce`` puts the tables and figures together. The library (everything else in
``dip`` but the CLI) never imports this package.
"""

from dip.paper.printed import PRINTED, linear_analysis, motor_analysis

__all__ = ["PRINTED", "linear_analysis", "motor_analysis"]

"""Active suspension of the 7-DOF full car (book Sec. 3.3.4): its plants and the family.

The car's generalised, uncertain and stochastic plants with the two-track road and the wheelbase delay
(:mod:`.plant`) and the family (:mod:`.family`), on top of the generic tools of :mod:`workbench.control`,
which know no vehicle.
"""

from workbench.problems.full_car_active.family import FullCarActive

__all__ = ["FullCarActive"]

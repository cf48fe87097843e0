"""MILP formulations. Only this package and :mod:`uavmilp.solve` import Pyomo."""

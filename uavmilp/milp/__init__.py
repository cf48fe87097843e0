"""MILP formulations. Only this package and :mod:`uavmilp.solver` import Pyomo."""

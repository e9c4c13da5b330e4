"""Calibration of a grasper: reading measurements, fitting Eq. 7 and Eq. 9, building profiles.

Pure computation (no database, no rig): ``profiles.analyse_jaw`` / ``analyse_muscle`` turn
rows of measurements into a profile draft (data, fit, statistics, plots) and
``profiles.jaw_calibration`` / ``muscle_calibration`` turn a stored fit into the models of
``devices.calibration`` that the simulation and the rigs use.
"""
